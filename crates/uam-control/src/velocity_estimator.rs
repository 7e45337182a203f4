//! Velocity estimation from sampled positions (motion capture): a critically damped Q-filter
//! `1 / (eps s + 1)^2` per axis, exactly discretized with the first-order hold, whose second state is
//! the filtered velocity `s Q p` and whose exact derivative is the filtered acceleration `s^2 Q p`.
//! Used for the CoM velocity of the outer loops and the structure speed of Algorithm 1; the
//! controller never receives velocities.

use crate::q_filter::{QFilter, QFilterParams};

/// A velocity estimate for `N` axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityEstimator<const N: usize> {
    filters: [QFilter; N],
    initialized: bool,
}

impl<const N: usize> Default for VelocityEstimator<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> VelocityEstimator<N> {
    /// An estimator that starts at rest at its first sample.
    pub const fn new() -> Self {
        Self { filters: [QFilter::new(); N], initialized: false }
    }

    /// Whether a sample has been seen.
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// Feeds the position sample `p` \[m\]; returns `(velocity [m/s], acceleration [m/s^2])` estimates.
    pub fn update(&mut self, params: &QFilterParams, p: &[f64; N]) -> ([f64; N], [f64; N]) {
        if !self.initialized {
            for i in 0..N {
                self.filters[i] = QFilter::at_rest(p[i]);
            }
            self.initialized = true;
        }
        let mut v = [0.0; N];
        let mut a = [0.0; N];
        for i in 0..N {
            self.filters[i].step_interpolated(params, p[i]);
            v[i] = self.filters[i].rate();
            a[i] = params.second_derivative(&self.filters[i].state(), p[i]);
        }
        (v, a)
    }
}
