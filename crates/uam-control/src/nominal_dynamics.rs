//! The two pieces of vehicle dynamics the recommended DOBs add to the paper's nominal models
//! (docs/ROBUSTNESS.md, "The fix"):
//!
//! - [`RotorLag`]: the rotors' first-order thrust response `1 / (tau s + 1)` (the robot file's
//!   `time_constant_s`), through which the fully-actuated DOB's command filters see the torque and
//!   collective thrust the rotors actually deliver;
//! - [`DelayLine`]: a fixed delay of a signal sampled at the position-loop period (the nominal age of
//!   the motion-capture position), so that the position-rate DOBs compare the position with the
//!   command of the same instant.
//!
//! Both are exact in closed form (tests), `Copy`, no heap.

use crate::math::exp;

/// The discretized rotor lag at one loop period: `y' = (u - y) / tau` with `u` held over the period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorLagParams {
    /// `e^{-h / tau}` (0 without lag).
    decay: f64,
    /// The mean of `(y - u)` over the period per unit of `(y_0 - u)`: `(tau / h) (1 - e^{-h / tau})`
    /// (0 without lag).
    mean_factor: f64,
}

impl RotorLagParams {
    /// The lag with time constant `tau_s` \[s\] at period `period_s` \[s\]; `tau_s = 0` is no lag (the
    /// output follows the input at once). Both must be finite, `tau_s >= 0`, `period_s > 0`
    /// (checked by [`crate::ControllerParams::new`]).
    pub fn new(tau_s: f64, period_s: f64) -> Self {
        if tau_s > 0.0 {
            let decay = exp(-period_s / tau_s);
            Self { decay, mean_factor: tau_s / period_s * (1.0 - decay) }
        } else {
            Self::NONE
        }
    }

    /// No lag.
    pub const NONE: Self = Self { decay: 0.0, mean_factor: 0.0 };

    /// `e^{-h / tau}`.
    pub fn decay(&self) -> f64 {
        self.decay
    }
}

/// The state of one lagged signal (its value at the last sample instant).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotorLag {
    y: f64,
    initialized: bool,
}

impl RotorLag {
    /// A lag that starts at its first input (no start-up transient).
    pub const fn new() -> Self {
        Self { y: 0.0, initialized: false }
    }

    /// Holds `u` over one period: returns the mean of the lagged output over the period (what a
    /// zero-order-hold filter downstream should be fed) and advances the state to the period's end.
    #[inline]
    pub fn step(&mut self, p: &RotorLagParams, u: f64) -> f64 {
        if !self.initialized {
            self.y = u;
            self.initialized = true;
        }
        let e = self.y - u;
        let mean = u + e * p.mean_factor;
        self.y = u + e * p.decay;
        mean
    }

    /// The output at the last sample instant.
    pub fn output(&self) -> f64 {
        self.y
    }
}

/// Largest number of samples a [`DelayLine`] keeps.
pub const DELAY_SAMPLES: usize = 16;

/// A delay of `d` sample periods (fractional, linear interpolation between samples) of an
/// `N`-channel signal, `0 <= d <= DELAY_SAMPLES - 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayLine<const N: usize> {
    buf: [[f64; N]; DELAY_SAMPLES],
    /// Index of the newest sample.
    head: usize,
    initialized: bool,
}

impl<const N: usize> Default for DelayLine<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> DelayLine<N> {
    /// An empty line; the first sample fills its whole history (the signal at rest before).
    pub const fn new() -> Self {
        Self { buf: [[0.0; N]; DELAY_SAMPLES], head: 0, initialized: false }
    }

    /// Pushes the newest sample `x` and returns the signal `delay_samples` periods ago (clamped to
    /// `[0, DELAY_SAMPLES - 1]`).
    #[inline]
    pub fn push(&mut self, x: [f64; N], delay_samples: f64) -> [f64; N] {
        if !self.initialized {
            self.buf = [x; DELAY_SAMPLES];
            self.initialized = true;
        }
        self.head = (self.head + 1) % DELAY_SAMPLES;
        self.buf[self.head] = x;
        let d = delay_samples.clamp(0.0, (DELAY_SAMPLES - 1) as f64);
        let n = d as usize; // floor, d >= 0
        let f = d - n as f64;
        let a = self.buf[(self.head + DELAY_SAMPLES - n) % DELAY_SAMPLES];
        if f == 0.0 {
            return a;
        }
        let b = self.buf[(self.head + DELAY_SAMPLES - n - 1) % DELAY_SAMPLES];
        core::array::from_fn(|i| a[i] + f * (b[i] - a[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_lag_matches_the_exponential_step_response() {
        let (tau, h) = (0.03, 0.004);
        let p = RotorLagParams::new(tau, h);
        let mut lag = RotorLag::new();
        lag.step(&p, 0.0);
        for k in 1..=50 {
            let mean = lag.step(&p, 1.0);
            let t1 = k as f64 * h;
            let t0 = t1 - h;
            assert!((lag.output() - (1.0 - (-t1 / tau).exp())).abs() < 1e-14);
            // Mean of 1 - e^{-t/tau} over [t0, t1], closed form.
            let exact = 1.0 - tau / h * ((-t0 / tau).exp() - (-t1 / tau).exp());
            assert!((mean - exact).abs() < 1e-14, "{mean} {exact}");
        }
    }

    #[test]
    fn zero_time_constant_is_no_lag() {
        let p = RotorLagParams::new(0.0, 0.004);
        let mut lag = RotorLag::new();
        for u in [0.0, 3.0, -2.0] {
            assert_eq!(lag.step(&p, u), u);
            assert_eq!(lag.output(), u);
        }
    }

    #[test]
    fn delay_line_delays_a_ramp_exactly_at_fractional_delays() {
        // A ramp sampled at period 1 and delayed by d is the ramp at k - d (linear interpolation
        // is exact on a ramp); before the first sample the line holds the first sample.
        for d in [0.0, 0.5, 1.1, 3.0, 7.75, 15.0] {
            let mut line = DelayLine::<2>::new();
            for k in 0..40 {
                let x = [k as f64, -2.0 * k as f64];
                let y = line.push(x, d);
                let expect = (k as f64 - d).max(0.0);
                assert!((y[0] - expect).abs() < 1e-12, "d {d} k {k}: {} vs {expect}", y[0]);
                assert!((y[1] + 2.0 * expect).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn delay_line_clamps_its_delay() {
        let mut line = DelayLine::<1>::new();
        for k in 0..40 {
            let y = line.push([k as f64], 100.0);
            assert_eq!(y[0], (k as f64 - 15.0).max(0.0));
        }
    }
}
