//! The Q-filter of both disturbance observers, `Q(s) = a0 / (eps^2 s^2 + a1 eps s + a0)`
//! (paper eqs. (8) and (22)), in the state form `x_dot = A x + B w` with
//! `A = [[0, 1], [-a0/eps^2, -a1/eps]]`, `B = [0; a0/eps^2]`, so that `x1 = Q w`, `x2 = s Q w` and
//! `x2_dot = s^2 Q w = -a0/eps^2 x1 - a1/eps x2 + a0/eps^2 w` (computed from the state and the
//! current input, never by numerical differentiation).
//!
//! The filter is discretized EXACTLY at its loop period `h` with the closed-form 2x2 matrix
//! exponential, so it is stable and exact at the sample instants for any `h/eps`:
//! - [`QFilter::step_held`]: zero-order hold, the input is constant over the coming period (the
//!   right model for a command the controller holds until its next tick);
//! - [`QFilter::step_interpolated`]: the input varies linearly from the previous sample to the
//!   current one over the past period (first-order hold; the right model for a sampled continuous
//!   measurement such as a position). It is exact for step inputs (previous sample equal to the step)
//!   and ramps, and reduces to the zero-order hold for a constant input.

use crate::error::{ParamError, positive};
use crate::math::{abs, cos, exp, sin, sqrt};

/// The discretized filter for one `(a0, a1, eps, h)`: read-only, built once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QFilterParams {
    a0: f64,
    a1: f64,
    eps_s: f64,
    period_s: f64,
    /// `e^{A h}`.
    ad: [[f64; 2]; 2],
    /// `int_0^h e^{A s} ds B` (zero-order-hold input vector).
    bd0: [f64; 2],
    /// `int_0^h e^{A s} (h - s) ds B / h` (multiplies the input increment over the period).
    bd1: [f64; 2],
}

impl QFilterParams {
    /// Discretizes `Q(s)` with coefficients `a0, a1`, time constant `eps_s` \[s\] at period `period_s` \[s\].
    /// Requires all four positive and finite and `a0 / a1^2 < 1/2` (Lemma 3's circle criterion).
    pub fn new(a0: f64, a1: f64, eps_s: f64, period_s: f64) -> Result<Self, ParamError> {
        positive("q_filter.a0", a0)?;
        positive("q_filter.a1", a1)?;
        positive("q_filter.eps_s", eps_s)?;
        positive("q_filter.period_s", period_s)?;
        if !(a0 / (a1 * a1) < 0.5) {
            return Err(ParamError::new(
                "q_filter.a0/a1^2",
                a0 / (a1 * a1),
                "must be < 1/2 (Lemma 3)",
            ));
        }
        let k = a0 / (eps_s * eps_s);
        let c = a1 / eps_s;
        let h = period_s;
        // e^{A h} = e^{m h} (f0 I + f1 (A - m I)), m = tr(A)/2, with f0, f1 from the discriminant.
        let m = -0.5 * c;
        let disc = m * m - k; // (a1^2 - 4 a0) / (4 eps^2)
        let x = disc * h * h;
        let (f0, f1) = if abs(x) < 1e-6 {
            // Series in x = disc h^2 around the repeated-root case (exact to ~1e-20 relative).
            (
                1.0 + x / 2.0 + x * x / 24.0 + x * x * x / 720.0,
                h * (1.0 + x / 6.0 + x * x / 120.0 + x * x * x / 5040.0),
            )
        } else if disc > 0.0 {
            let d = sqrt(disc);
            (libm::cosh(d * h), libm::sinh(d * h) / d)
        } else {
            let w = sqrt(-disc);
            (cos(w * h), sin(w * h) / w)
        };
        let e = exp(m * h);
        // A - m I = [[-m, 1], [-k, -c - m]] = [[c/2, 1], [-k, -c/2]].
        let ad = [[e * (f0 + f1 * (-m)), e * f1], [e * f1 * (-k), e * (f0 + f1 * (-c - m))]];
        // A^-1 = [[-c/k, -1/k], [1, 0]]; bd0 = A^-1 (Ad - I) B; bd1 h = A^-1 (bd0 - h B).
        let b = [0.0, k];
        let adb = [ad[0][1] * k, ad[1][1] * k - k]; // (Ad - I) B
        let bd0 = [(-c * adb[0] - adb[1]) / k, adb[0]];
        let r = [bd0[0] - h * b[0], bd0[1] - h * b[1]];
        let bd1 = [((-c * r[0] - r[1]) / k) / h, r[0] / h];
        Ok(Self { a0, a1, eps_s, period_s, ad, bd0, bd1 })
    }

    /// `a0`.
    pub fn a0(&self) -> f64 {
        self.a0
    }
    /// `a1`.
    pub fn a1(&self) -> f64 {
        self.a1
    }
    /// Filter time constant `eps` \[s\].
    pub fn eps_s(&self) -> f64 {
        self.eps_s
    }
    /// Discretization period `h` \[s\].
    pub fn period_s(&self) -> f64 {
        self.period_s
    }
    /// The transition matrix `e^{A h}` (its spectral radius is below 1 for every `h > 0`).
    pub fn transition(&self) -> [[f64; 2]; 2] {
        self.ad
    }

    /// `x2_dot = s^2 Q w` from the state `x` and the current input `w` (exact, no differencing).
    #[inline]
    pub fn second_derivative(&self, x: &[f64; 2], w: f64) -> f64 {
        let k = self.a0 / (self.eps_s * self.eps_s);
        -k * x[0] - self.a1 / self.eps_s * x[1] + k * w
    }
}

/// The state of one Q-filter channel: `x = [Q w, s Q w]` and the last input sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QFilter {
    x: [f64; 2],
    w_prev: f64,
}

impl QFilter {
    /// Zero state, last input 0.
    pub const fn new() -> Self {
        Self { x: [0.0, 0.0], w_prev: 0.0 }
    }

    /// The steady state for a constant input `w`: `x = [w, 0]`, last input `w` (no start-up kick).
    pub const fn at_rest(w: f64) -> Self {
        Self { x: [w, 0.0], w_prev: w }
    }

    /// A given state and last input (for tests and warm starts).
    pub const fn with_state(x: [f64; 2], w_prev: f64) -> Self {
        Self { x, w_prev }
    }

    /// The state `[x1, x2] = [Q w, s Q w]`.
    #[inline]
    pub fn state(&self) -> [f64; 2] {
        self.x
    }

    /// `x1 = Q w`.
    #[inline]
    pub fn output(&self) -> f64 {
        self.x[0]
    }

    /// `x2 = s Q w`.
    #[inline]
    pub fn rate(&self) -> f64 {
        self.x[1]
    }

    /// Zero-order hold: advances the state by one period with `w` held constant over it.
    #[inline]
    pub fn step_held(&mut self, p: &QFilterParams, w: f64) {
        let [x1, x2] = self.x;
        self.x = [
            p.ad[0][0] * x1 + p.ad[0][1] * x2 + p.bd0[0] * w,
            p.ad[1][0] * x1 + p.ad[1][1] * x2 + p.bd0[1] * w,
        ];
        self.w_prev = w;
    }

    /// First-order hold: advances the state over the period that just ended, during which the input
    /// went linearly from the previous sample to `w` (now). Afterwards the state is the exact
    /// continuous state at the current sample instant.
    #[inline]
    pub fn step_interpolated(&mut self, p: &QFilterParams, w: f64) {
        let [x1, x2] = self.x;
        let w0 = self.w_prev;
        let dw = w - w0;
        self.x = [
            p.ad[0][0] * x1 + p.ad[0][1] * x2 + p.bd0[0] * w0 + p.bd1[0] * dw,
            p.ad[1][0] * x1 + p.ad[1][1] * x2 + p.bd0[1] * w0 + p.bd1[1] * dw,
        ];
        self.w_prev = w;
    }
}
