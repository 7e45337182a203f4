//! Seeded, reproducible noise: one independent random stream per sensor.
//!
//! [`NoiseRng`] wraps the PCG-XSL-RR 128/64 generator (`rand_pcg::Pcg64`, bit-reproducible on
//! every platform). It is built from the scenario's seed and a stream id; both are scrambled with
//! SplitMix64 into the generator's 128-bit state and increment, so neighbouring seeds and streams
//! give unrelated sequences. Each sensor owns its own stream (see the `STREAM_*` ids), so adding a
//! sensor or changing one sensor's rate never changes another sensor's noise.
//!
//! Normal deviates use the ziggurat method (Marsaglia and Tsang 2000, "The Ziggurat Method for
//! Generating Random Variables", 256 layers; the layer index and the sign from bits of the draw
//! independent of the 53 bits of its uniform, Doornik 2005): an exact sampler of the normal
//! density, one 64-bit draw and a table look-up for 98.5 % of the deviates, `exp` for most of the
//! rest and Marsaglia's exact tail beyond `R = 3.654` (two logarithms). It replaced the
//! Box-Muller transform (a logarithm, a square root, a sine and a cosine per pair): 3.7 % fewer
//! instructions for a 10 s cart run; the deviates are as normal, not the same numbers.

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

/// The ziggurat's number of layers (a power of two: the layer index is the draw's low bits).
const ZIG_LAYERS: usize = 256;
/// The start of the ziggurat's tail (the base layer's right edge) for 256 layers.
const ZIG_R: f64 = 3.654_152_885_361_009;
/// The area of each layer (the base layer includes the tail beyond [`ZIG_R`]), for the
/// unnormalized density `exp(-x^2 / 2)`.
const ZIG_V: f64 = 4.928_673_233_99e-3;

/// The ziggurat's tables: layer `i` (0 the base, with the tail) is the box `[0, x[i]]` times
/// `[f[i], f[i + 1]]` (the base `[0, f(R)]`), `f = exp(-x^2 / 2)`, every one of area [`ZIG_V`];
/// `x` decreases from
/// `x[0] = V / f(R)` (the base layer's virtual width) through `x[1] = R` to `x[256] = 0`.
#[derive(Debug)]
struct Ziggurat {
    x: [f64; ZIG_LAYERS + 1],
    f: [f64; ZIG_LAYERS + 1],
}

impl Ziggurat {
    /// The tables from `R` and `V`: `f(x[i + 1]) = V / x[i] + f(x[i])`.
    fn build() -> Self {
        let density = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0; ZIG_LAYERS + 1];
        let mut f = [0.0; ZIG_LAYERS + 1];
        x[0] = ZIG_V / density(ZIG_R);
        x[1] = ZIG_R;
        for i in 1..ZIG_LAYERS - 1 {
            x[i + 1] = (-2.0 * (ZIG_V / x[i] + density(x[i])).ln()).sqrt();
        }
        x[ZIG_LAYERS] = 0.0;
        for i in 0..=ZIG_LAYERS {
            f[i] = density(x[i]);
        }
        Self { x, f }
    }

    /// The tables, built once per process.
    fn get() -> &'static Ziggurat {
        static TABLES: std::sync::OnceLock<Ziggurat> = std::sync::OnceLock::new();
        TABLES.get_or_init(Ziggurat::build)
    }
}

/// A seeded random stream with uniform and standard-normal deviates.
#[derive(Debug, Clone)]
pub struct NoiseRng {
    rng: Pcg64,
    /// The ziggurat's tables (shared by every stream).
    zig: &'static Ziggurat,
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
        Self { rng: Pcg64::new(state, increment), zig: Ziggurat::get() }
    }

    /// Uniform deviate in [0, 1), 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (mean 0, standard deviation 1), by the ziggurat (see the module
    /// docs): a uniform point under layer `i` of the ziggurat's 256, mirrored by a random sign,
    /// accepted at once inside the layer's rectangle under the density (`x < x[i + 1]`), else by
    /// the density itself, or from the exact tail for the base layer.
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        let z = self.zig;
        loop {
            let bits = self.rng.next_u64();
            // Bits 0-7 the layer, bit 8 the sign, bits 11-63 the uniform: independent bits.
            let i = (bits & (ZIG_LAYERS as u64 - 1)) as usize;
            let sign = if bits & (1 << 8) == 0 { 1.0 } else { -1.0 };
            let u = (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let x = u * z.x[i];
            if x < z.x[i + 1] {
                return sign * x;
            }
            if i == 0 {
                return sign * self.normal_tail();
            }
            // Between the rectangle inside the density and the layer's box: under the density?
            let y = z.f[i] + (z.f[i + 1] - z.f[i]) * self.uniform();
            if y < (-0.5 * x * x).exp() {
                return sign * x;
            }
        }
    }

    /// A deviate of the normal density beyond [`ZIG_R`] (Marsaglia 1964): `R + a` with
    /// `a = -ln(u1) / R`, accepted when `-2 ln(u2) > a^2`; `u1`, `u2` in (0, 1] (finite logs).
    #[cold]
    fn normal_tail(&mut self) -> f64 {
        loop {
            let a = -(1.0 - self.uniform()).ln() / ZIG_R;
            let b = -(1.0 - self.uniform()).ln();
            if 2.0 * b > a * a {
                return ZIG_R + a;
            }
        }
    }

    /// Normal deviate with mean 0 and standard deviation `std_dev` (0 gives exactly 0, and still
    /// advances the stream, so a noiseless channel stays aligned with a noisy one).
    pub fn normal(&mut self, std_dev: f64) -> f64 {
        std_dev * self.standard_normal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `P(Z < z)` of the standard normal by Simpson's rule on the density from 0 (an independent
    /// check of the sampler: no table of it is used).
    fn normal_cdf(z: f64) -> f64 {
        let n = 2000;
        let h = z / n as f64;
        let phi = |x: f64| (-0.5 * x * x).exp() / (2.0 * core::f64::consts::PI).sqrt();
        let mut s = phi(0.0) + phi(z);
        for k in 1..n {
            s += phi(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        0.5 + s * h / 3.0
    }

    /// Every layer of the ziggurat has the area `V`, the widths decrease from the base's virtual
    /// width through `R` to 0, and the heights are the density at the widths.
    #[test]
    fn ziggurat_layers_have_equal_areas() {
        let z = Ziggurat::build();
        assert_eq!(z.x[1], ZIG_R);
        assert_eq!(z.x[ZIG_LAYERS], 0.0);
        assert_eq!(z.f[ZIG_LAYERS], 1.0);
        for i in 0..ZIG_LAYERS {
            assert!(z.x[i] > z.x[i + 1], "layer {i}");
            assert_eq!(z.f[i], (-0.5 * z.x[i] * z.x[i]).exp(), "layer {i}");
            let area = if i == 0 {
                // The base: the rectangle under f(R) out to R plus the tail, as V / f(R) wide.
                z.x[0] * z.f[1]
            } else {
                z.x[i] * (z.f[i + 1] - z.f[i])
            };
            // (The top layer's height is set to the density's peak, 1, where the recursion from
            // the rounded R and V reaches 1 + 2.3e-11: its area is V to 1e-9.)
            assert!((area - ZIG_V).abs() < 2e-9 * ZIG_V, "layer {i}: {area:e}");
        }
        // The base layer's area is the rectangle to R plus the tail's integral (Simpson's rule
        // out to R + 10 on the unnormalized density).
        let tail =
            (normal_cdf(ZIG_R + 10.0) - normal_cdf(ZIG_R)) * (2.0 * core::f64::consts::PI).sqrt();
        let base = ZIG_R * (-0.5 * ZIG_R * ZIG_R).exp() + tail;
        assert!((base - ZIG_V).abs() < 1e-9 * ZIG_V, "{base:e}");
    }

    /// The deviates' distribution is the normal one: the Kolmogorov-Smirnov distance of 400 000
    /// deviates to the normal CDF (evaluated on a grid) below its 0.1 % critical value, on several
    /// seeds and streams; the share beyond the tail's start `R` (drawn by the tail sampler) and
    /// the tail's mean `E[|Z| | |Z| > R]` within 5 standard errors.
    #[test]
    fn deviates_follow_the_normal_distribution_and_tail() {
        let grid: Vec<f64> = (-60..=60).map(|k| k as f64 * 0.075).collect();
        let cdf: Vec<f64> = grid.iter().map(|&z| normal_cdf(z)).collect();
        let p_tail = 2.0 * (1.0 - normal_cdf(ZIG_R));
        for (seed, stream) in [(1, 3), (42, 1), (7, 16), (123_456, 1024)] {
            let mut rng = NoiseRng::new(seed, stream);
            let n = 400_000;
            let mut x: Vec<f64> = (0..n).map(|_| rng.standard_normal()).collect();
            x.sort_by(f64::total_cmp);
            let mut ks: f64 = 0.0;
            for (z, c) in grid.iter().zip(&cdf) {
                let below = x.partition_point(|v| v < z) as f64 / n as f64;
                ks = ks.max((below - c).abs());
            }
            assert!(ks < 1.95 / (n as f64).sqrt(), "seed {seed}: KS {ks:e}");
            // The tail: 2 (1 - Phi(R)) of the deviates, mean phi(R) / (1 - Phi(R)).
            let m = 4_000_000;
            let (mut count, mut sum) = (0usize, 0.0);
            for _ in 0..m {
                let v = rng.standard_normal().abs();
                if v > ZIG_R {
                    count += 1;
                    sum += v;
                }
            }
            let expect = p_tail * m as f64;
            assert!((count as f64 - expect).abs() < 5.0 * expect.sqrt(), "seed {seed}: {count}");
            let phi_r = (-0.5 * ZIG_R * ZIG_R).exp() / (2.0 * core::f64::consts::PI).sqrt();
            let mean = phi_r / (0.5 * p_tail);
            // The tail beyond R has a standard deviation below 1 / R.
            let se = (1.0 / ZIG_R) / (count as f64).sqrt();
            assert!((sum / count as f64 - mean).abs() < 5.0 * se, "seed {seed}");
        }
    }
}
