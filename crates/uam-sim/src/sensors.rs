//! Sensors (docs/MODEL.md, "Sensors and the estimator"): what the controller sees instead of the truth.
//!
//! - [`MocapChannel`]: motion capture of one rigid body (the vehicle or the structure): captures
//!   the true pose at its rate, adds position noise and a small random rotation, and delivers each
//!   sample `latency_s` after its capture, from a fixed-capacity ring buffer (no allocation per step).
//! - [`Gyro`]: body rates at its rate with white noise and a constant bias.
//! - [`Encoder`]: one joint angle with noise and quantization.
//!
//! Every sensor draws from its own [`NoiseRng`] stream (ids in [`crate::noise`]), seeded from the
//! scenario, so runs are bit-reproducible; a run's sensors are fed together by
//! [`crate::sensor_suite::SensorSuite`]. Timing: [`MocapChannel::capture_due`] and
//! [`Gyro::sample_due_in`] take each sample at its exact due time `k / rate_hz` from the truth the
//! caller interpolated inside the physics step (what the suite does, docs/ACCURACY.md);
//! [`MocapChannel::observe`] and [`Gyro::observe`], fed the truth at physics time `t_s`, take a
//! sample due at `k / rate_hz` at the first physics time at or after it (exact to one step). Times are compared with a tolerance of 1e-9 s, so
//! `t = k dt` accumulated in floating point does not miss a sample.
//!
//! Calibration (docs/MODEL.md, estimates): motion capture 120 Hz, 7 ms latency (estimated 5-10 ms),
//! 0.2 mm and 0.1 deg noise; gyro 1 kHz, 0.003 rad/s white noise per sample (a MEMS gyro's
//! 0.005 deg/s/sqrt(Hz) density over a 500 Hz band is 0.002 rad/s; rounded up for vibration) and a
//! residual bias of about 0.06 deg/s; encoders of the Dynamixel XM430: 4096 counts per turn, no
//! added noise beyond the quantization by default.

// Frame-annotated names (`p_W`, `q_WB`, `w_B`) are the house style (docs/MODEL.md, "Conventions").
#![allow(non_snake_case)]

use crate::error::{ParamError, check_range};
use crate::integrator::so3_exp;
use crate::noise::NoiseRng;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Deserialize;

/// Tolerance of time comparisons \[s\].
const TIME_EPS_S: f64 = 1.0e-9;

/// Motion-capture parameters of one tracked body (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MocapParams {
    /// Capture rate \[Hz\] (default 120, typical 100-360; accepted 10-1000).
    pub rate_hz: f64,
    /// Delay from capture to delivery \[s\] (accepted 0-0.1).
    pub latency_s: f64,
    /// Standard deviation of the position noise on each axis \[m\].
    pub position_noise_m: f64,
    /// Standard deviation of the attitude noise about each axis \[rad\] (a small random rotation).
    pub attitude_noise_rad: f64,
}

impl Default for MocapParams {
    fn default() -> Self {
        Self {
            rate_hz: 120.0,
            latency_s: 0.007,
            position_noise_m: 0.0002,
            attitude_noise_rad: 0.1_f64.to_radians(),
        }
    }
}

impl MocapParams {
    /// Check every field; the error names the field (`rate_hz`, ...) and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("rate_hz", self.rate_hz, 10.0, 1000.0, "finite, in [10, 1000] Hz")?;
        check_range("latency_s", self.latency_s, 0.0, 0.1, "finite, in [0, 0.1] s")?;
        check_range("position_noise_m", self.position_noise_m, 0.0, 0.1, "finite, in [0, 0.1] m")?;
        check_range(
            "attitude_noise_rad",
            self.attitude_noise_rad,
            0.0,
            0.2,
            "finite, in [0, 0.2] rad",
        )
    }
}

/// Gyro parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GyroParams {
    /// Sample rate \[Hz\] (accepted 10-10000).
    pub rate_hz: f64,
    /// Standard deviation of the white noise on each axis, per sample \[rad/s\].
    pub noise_rad_s: f64,
    /// Constant bias on each body axis (FLU) \[rad/s\].
    pub bias_rad_s: [f64; 3],
}

impl Default for GyroParams {
    fn default() -> Self {
        Self { rate_hz: 1000.0, noise_rad_s: 0.003, bias_rad_s: [0.001, -0.001, 0.0005] }
    }
}

impl GyroParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("rate_hz", self.rate_hz, 10.0, 10_000.0, "finite, in [10, 10000] Hz")?;
        check_range("noise_rad_s", self.noise_rad_s, 0.0, 1.0, "finite, in [0, 1] rad/s")?;
        for (field, b) in [
            ("bias_rad_s[0]", self.bias_rad_s[0]),
            ("bias_rad_s[1]", self.bias_rad_s[1]),
            ("bias_rad_s[2]", self.bias_rad_s[2]),
        ] {
            check_range(field, b, -1.0, 1.0, "finite, in [-1, 1] rad/s")?;
        }
        Ok(())
    }
}

/// Joint-encoder parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EncoderParams {
    /// Quantization step \[rad\] (0: no quantization). Default: 2 pi / 4096 (Dynamixel XM430).
    pub resolution_rad: f64,
    /// Standard deviation of the noise added before quantization \[rad\].
    pub noise_rad: f64,
}

impl Default for EncoderParams {
    fn default() -> Self {
        Self { resolution_rad: core::f64::consts::TAU / 4096.0, noise_rad: 0.0 }
    }
}

impl EncoderParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("resolution_rad", self.resolution_rad, 0.0, 0.1, "finite, in [0, 0.1] rad")?;
        check_range("noise_rad", self.noise_rad, 0.0, 0.1, "finite, in [0, 0.1] rad")
    }
}

/// All sensor parameters of a scenario (the `[sensors]` table; every sub-table optional).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Motion capture of the vehicle.
    pub mocap_vehicle: MocapParams,
    /// Motion capture of the structure.
    pub mocap_structure: MocapParams,
    /// IMU gyro.
    pub gyro: GyroParams,
    /// Arm joint encoders (all joints alike).
    pub encoder: EncoderParams,
}

impl SensorParams {
    /// Check every sensor's parameters; the error names the sensor and its field
    /// (`mocap_vehicle.rate_hz`, `gyro.bias_rad_s[1]`).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.mocap_vehicle.validate().map_err(|e| e.within("mocap_vehicle"))?;
        self.mocap_structure.validate().map_err(|e| e.within("mocap_structure"))?;
        self.gyro.validate().map_err(|e| e.within("gyro"))?;
        self.encoder.validate().map_err(|e| e.within("encoder"))
    }
}

/// One motion-capture sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMeasurement {
    /// Time the pose was captured \[s\] (it is delivered `latency_s` later).
    pub t_capture_s: f64,
    /// Measured position of the body frame's origin, world frame \[m\].
    pub p_W: Vector3<f64>,
    /// Measured attitude, body to world.
    pub q_WB: UnitQuaternion<f64>,
}

/// Sample schedule of a periodic sensor: sample `k` is due at `k / rate_hz`.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    rate_hz: f64,
    next_index: u64,
    /// `next_index as f64 / rate_hz`, kept (computed once per sample, not at every comparison).
    next_due_s: f64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Self {
        Self { rate_hz, next_index: 0, next_due_s: 0.0 / rate_hz }
    }

    /// Sets the next sample's index (and its due time).
    #[inline]
    fn set_next(&mut self, index: u64) {
        self.next_index = index;
        self.next_due_s = index as f64 / self.rate_hz;
    }

    /// Whether a sample is due at `t_s`; if so, schedules the next one after `t_s` (samples whose
    /// time passed between two calls are skipped, never bunched).
    fn due(&mut self, t_s: f64) -> bool {
        if t_s + TIME_EPS_S < self.next_due_s {
            return false;
        }
        // The first index strictly after t_s (within the tolerance); at least next_index + 1.
        let after = ((t_s + TIME_EPS_S) * self.rate_hz).floor();
        let after = if after.is_finite() && after >= 0.0 { after as u64 + 1 } else { 0 };
        self.set_next(after.max(self.next_index + 1));
        true
    }
}

/// Motion capture of one rigid body: rate, latency and noise.
#[derive(Debug, Clone)]
pub struct MocapChannel {
    latency_s: f64,
    position_noise_m: f64,
    attitude_noise_rad: f64,
    schedule: Schedule,
    rng: NoiseRng,
    /// Ring buffer of captured samples, fixed capacity.
    buffer: Vec<PoseMeasurement>,
    /// Index where the next sample goes.
    head: usize,
    /// Number of valid samples.
    len: usize,
}

impl MocapChannel {
    /// A channel with validated `params`, drawing noise from `rng` (its own stream). The ring
    /// buffer holds `ceil(latency rate) + 3` samples: every sample still in flight plus the newest
    /// delivered one, with margin.
    pub fn new(params: &MocapParams, rng: NoiseRng) -> Self {
        let in_flight = (params.latency_s * params.rate_hz).ceil();
        let capacity =
            if in_flight.is_finite() && in_flight >= 0.0 { in_flight as usize + 3 } else { 3 };
        let empty = PoseMeasurement {
            t_capture_s: 0.0,
            p_W: Vector3::zeros(),
            q_WB: UnitQuaternion::identity(),
        };
        Self {
            latency_s: params.latency_s,
            position_noise_m: params.position_noise_m,
            attitude_noise_rad: params.attitude_noise_rad,
            schedule: Schedule::new(params.rate_hz),
            rng,
            buffer: vec![empty; capacity],
            head: 0,
            len: 0,
        }
    }

    /// Number of samples the ring buffer holds (fixed at construction).
    pub fn capacity(&self) -> usize {
        self.buffer.len()
    }

    /// Feed the true pose at physics time `t_s` (call every physics step, times increasing);
    /// captures a noisy sample when one is due. Returns whether a sample was captured.
    pub fn observe(&mut self, t_s: f64, p_W: &Vector3<f64>, q_WB: &UnitQuaternion<f64>) -> bool {
        self.observe_with(t_s, || (*p_W, *q_WB))
    }

    /// [`Self::observe`] with the true pose computed only when a sample is due: `pose` returns the
    /// position \[m, W\] and attitude, and is not called on the physics steps between samples.
    pub fn observe_with(
        &mut self,
        t_s: f64,
        pose: impl FnOnce() -> (Vector3<f64>, UnitQuaternion<f64>),
    ) -> bool {
        if !self.schedule.due(t_s) {
            return false;
        }
        let (p_W, q_WB) = pose();
        self.record(t_s, &p_W, &q_WB);
        true
    }

    /// Time \[s\] the next sample is due, `k / rate_hz` (exact, not quantized to a physics step).
    #[inline]
    pub fn next_due_s(&self) -> f64 {
        self.schedule.next_due_s
    }

    /// Captures the sample due at [`Self::next_due_s`] from the true pose at that instant
    /// (`p_W` \[m\], `q_WB`), which the caller computed there (e.g. interpolated inside a physics
    /// step); its capture time is the due time itself, so what the controller receives and when
    /// does not depend on the physics step (docs/ACCURACY.md). Same noise draws as
    /// [`Self::observe`].
    pub fn capture_due(&mut self, p_W: &Vector3<f64>, q_WB: &UnitQuaternion<f64>) {
        let t_s = self.next_due_s();
        self.schedule.set_next(self.schedule.next_index + 1);
        self.record(t_s, p_W, q_WB);
    }

    fn record(&mut self, t_s: f64, p_W: &Vector3<f64>, q_WB: &UnitQuaternion<f64>) {
        let dp = Vector3::new(
            self.rng.normal(self.position_noise_m),
            self.rng.normal(self.position_noise_m),
            self.rng.normal(self.position_noise_m),
        );
        let dtheta = Vector3::new(
            self.rng.normal(self.attitude_noise_rad),
            self.rng.normal(self.attitude_noise_rad),
            self.rng.normal(self.attitude_noise_rad),
        );
        self.buffer[self.head] =
            PoseMeasurement { t_capture_s: t_s, p_W: p_W + dp, q_WB: q_WB * so3_exp(&dtheta) };
        self.head = (self.head + 1) % self.buffer.len();
        self.len = (self.len + 1).min(self.buffer.len());
    }

    /// The newest sample delivered by time `t_s` (captured at or before `t_s - latency_s`), or
    /// `None` before the first delivery.
    pub fn latest(&self, t_s: f64) -> Option<PoseMeasurement> {
        // (Searched by index: only the sample found is copied out.)
        let n = self.buffer.len();
        let mut i = self.head;
        for _ in 0..self.len {
            i = if i == 0 { n - 1 } else { i - 1 };
            let m = &self.buffer[i];
            if m.t_capture_s + self.latency_s <= t_s + TIME_EPS_S {
                return Some(*m);
            }
        }
        None
    }
}

/// One gyro sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroMeasurement {
    /// Sample time \[s\].
    pub t_s: f64,
    /// Measured body angular velocity, body frame (FLU) \[rad/s\].
    pub w_B: Vector3<f64>,
}

/// A three-axis rate gyro: white noise plus constant bias, at its own rate.
#[derive(Debug, Clone)]
pub struct Gyro {
    noise_rad_s: f64,
    bias_rad_s: Vector3<f64>,
    schedule: Schedule,
    rng: NoiseRng,
    last: Option<GyroMeasurement>,
}

impl Gyro {
    /// A gyro with validated `params`, drawing noise from `rng`.
    pub fn new(params: &GyroParams, rng: NoiseRng) -> Self {
        Self {
            noise_rad_s: params.noise_rad_s,
            bias_rad_s: params.bias_rad_s.into(),
            schedule: Schedule::new(params.rate_hz),
            rng,
            last: None,
        }
    }

    /// Feed the true body rate `w_B` \[rad/s\] at physics time `t_s`; returns the new sample when
    /// one is due.
    pub fn observe(&mut self, t_s: f64, w_B: &Vector3<f64>) -> Option<GyroMeasurement> {
        if !self.schedule.due(t_s) {
            return None;
        }
        Some(self.measure(t_s, w_B))
    }

    /// The sample at `t_s` of the true rate `w_B`: bias plus one noise draw per axis; kept as the
    /// last sample.
    #[inline]
    fn measure(&mut self, t_s: f64, w_B: &Vector3<f64>) -> GyroMeasurement {
        let noise = Vector3::new(
            self.rng.normal(self.noise_rad_s),
            self.rng.normal(self.noise_rad_s),
            self.rng.normal(self.noise_rad_s),
        );
        let m = GyroMeasurement { t_s, w_B: w_B + self.bias_rad_s + noise };
        self.last = Some(m);
        m
    }

    /// Time \[s\] the next sample is due, `k / rate_hz` (exact, not quantized to a physics step).
    #[inline]
    pub fn next_due_s(&self) -> f64 {
        self.schedule.next_due_s
    }

    /// Takes the sample due at [`Self::next_due_s`] from the true body rate `w_B` \[rad/s\] at that
    /// instant (which the caller computed there, e.g. interpolated inside a physics step); its
    /// time is the due time itself. Same noise draws as [`Self::observe`].
    #[inline]
    pub fn sample_due(&mut self, w_B: &Vector3<f64>) -> GyroMeasurement {
        let t_s = self.next_due_s();
        self.schedule.set_next(self.schedule.next_index + 1);
        self.measure(t_s, w_B)
    }

    /// Every sample due in `(t_s, t_s + h_s]` of a physics step of `h_s` from `t_s` (and at `t_s`
    /// itself when `h_s` is 0, the first call), in time order, each taken at its exact instant
    /// from `rate_at(s)`, the true body rate at `t_s + s h_s` (`s` in \[0, 1\], snapped to 0 and 1
    /// within 1e-9 s), and handed to `sink`. The samples and their times are those of a gyro read
    /// at its own instants: they do not depend on the physics step (docs/ACCURACY.md).
    pub fn sample_due_in(
        &mut self,
        t_s: f64,
        h_s: f64,
        mut rate_at: impl FnMut(f64) -> Vector3<f64>,
        mut sink: impl FnMut(GyroMeasurement),
    ) {
        while self.next_due_s() <= t_s + h_s + TIME_EPS_S {
            let s = step_fraction(self.next_due_s(), t_s, h_s);
            let w = rate_at(s);
            sink(self.sample_due(&w));
        }
    }

    /// The newest sample, if any.
    pub fn latest(&self) -> Option<GyroMeasurement> {
        self.last
    }
}

/// Where `t_due_s` falls inside a step of `h_s` from `t_s`, as a fraction `s` in \[0, 1\]: 0 for
/// a zero step, snapped to 0 or 1 within the time tolerance (an instant on the step's ends takes
/// the end state exactly).
#[inline]
pub fn step_fraction(t_due_s: f64, t_s: f64, h_s: f64) -> f64 {
    if h_s <= 0.0 {
        return 0.0;
    }
    let s = (t_due_s - t_s) / h_s;
    if s < TIME_EPS_S / h_s {
        0.0
    } else if s > 1.0 - TIME_EPS_S / h_s {
        1.0
    } else {
        s
    }
}

/// One joint encoder: noise, then quantization to the resolution.
#[derive(Debug, Clone)]
pub struct Encoder {
    resolution_rad: f64,
    noise_rad: f64,
    rng: NoiseRng,
}

impl Encoder {
    /// An encoder with validated `params`, drawing noise from `rng`.
    pub fn new(params: &EncoderParams, rng: NoiseRng) -> Self {
        Self { resolution_rad: params.resolution_rad, noise_rad: params.noise_rad, rng }
    }

    /// The reading for the true angle `theta_rad` \[rad\]: `round((theta + n) / res) res`.
    ///
    /// A noiseless encoder (`noise_rad = 0`, the default) draws nothing: its draw would be
    /// `0 * z = +-0`, which leaves the angle unchanged (up to the sign of an exactly zero angle),
    /// and the encoder's stream is its own (no other sample is drawn from it), so skipping the
    /// draw changes no reading of any sensor.
    #[inline]
    pub fn measure(&mut self, theta_rad: f64) -> f64 {
        let noisy = if self.noise_rad == 0.0 {
            theta_rad + 0.0
        } else {
            theta_rad + self.rng.normal(self.noise_rad)
        };
        if self.resolution_rad > 0.0 {
            (noisy / self.resolution_rad).round() * self.resolution_rad
        } else {
            noisy
        }
    }
}
