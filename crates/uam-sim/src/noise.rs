//! Seeded, reproducible noise: one independent random stream per sensor.
//!
//! [`NoiseRng`] wraps the PCG-XSL-RR 128/64 generator (`rand_pcg::Pcg64`, bit-reproducible on
//! every platform). It is built from the scenario's seed and a stream id; both are scrambled with
//! SplitMix64 into the generator's 128-bit state and increment, so neighbouring seeds and streams
//! give unrelated sequences. Each sensor owns its own stream (see the `STREAM_*` ids), so adding a
//! sensor or changing one sensor's rate never changes another sensor's noise.
//!
//! Normal deviates use the Box-Muller transform on `u1` in (0, 1] and `u2` in [0, 1), so
//! `ln(u1)` is always finite; both deviates of a pair are used.

use rand::Rng;
use rand_pcg::Pcg64;

/// Stream id of the vehicle's motion capture.
pub const STREAM_MOCAP_VEHICLE: u64 = 1;
/// Stream id of the structure's motion capture.
pub const STREAM_MOCAP_STRUCTURE: u64 = 2;
/// Stream id of the gyro.
pub const STREAM_GYRO: u64 = 3;
/// Stream id of the first joint encoder; joint `j` uses `STREAM_ENCODER_0 + j`.
pub const STREAM_ENCODER_0: u64 = 16;
/// First stream id free for other uses (disturbances, Monte Carlo draws, ...).
pub const STREAM_USER_0: u64 = 1024;

/// SplitMix64 finalizer (Steele, Lea, Flood 2014): a bijective 64-bit scrambler.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seeded random stream with uniform and standard-normal deviates.
#[derive(Debug, Clone)]
pub struct NoiseRng {
    rng: Pcg64,
    /// Second deviate of the last Box-Muller pair, not yet returned.
    spare: Option<f64>,
}

impl NoiseRng {
    /// The stream `stream` of the scenario seed `seed`. The same pair always gives the same sequence.
    pub fn new(seed: u64, stream: u64) -> Self {
        let a = splitmix64(seed);
        let b = splitmix64(a ^ splitmix64(stream));
        let c = splitmix64(b ^ 0xD1B5_4A32_D192_ED03);
        let d = splitmix64(stream ^ a.rotate_left(17));
        let state = (u128::from(b) << 64) | u128::from(c);
        let increment = (u128::from(d) << 64) | u128::from(stream);
        Self { rng: Pcg64::new(state, increment), spare: None }
    }

    /// Uniform deviate in [0, 1), 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (mean 0, standard deviation 1), Box-Muller.
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1]: ln(u1) is finite and <= 0; the radius is at most about 8.6.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = core::f64::consts::TAU * u2;
        self.spare = Some(radius * angle.sin());
        radius * angle.cos()
    }

    /// Normal deviate with mean 0 and standard deviation `std_dev` (0 gives exactly 0, and still
    /// advances the stream, so a noiseless channel stays aligned with a noisy one).
    pub fn normal(&mut self, std_dev: f64) -> f64 {
        std_dev * self.standard_normal()
    }
}
