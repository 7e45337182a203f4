//! The saturation `Pi` of both disturbance observers (docs/CONTROLLER.md, "Saturation Pi"): a globally
//! bounded C^1 function, identity on the operating set `|u| <= L`, and
//! `sign(u) (L + (U - L) tanh((|u| - L) / (U - L)))` outside it, bounded by `U`, with slope
//! `1 - tanh^2 <= 1`. Applied per component (so the Jacobian norm bound of the paper holds).

use crate::error::{ParamError, positive};
use crate::math::{abs, tanh};

/// A C^1 saturation with linear range `L` and bound `U` (`0 < L < U`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothSaturation {
    linear: f64,
    bound: f64,
}

impl SmoothSaturation {
    /// Builds `Pi` with linear range `linear` and bound `bound`; requires `0 < linear < bound`, finite.
    pub fn new(linear: f64, bound: f64) -> Result<Self, ParamError> {
        Self::named("saturation.linear", "saturation.bound", linear, bound)
    }

    /// As [`SmoothSaturation::new`], with the parameter names used in the error.
    pub(crate) fn named(
        linear_name: &'static str,
        bound_name: &'static str,
        linear: f64,
        bound: f64,
    ) -> Result<Self, ParamError> {
        positive(linear_name, linear)?;
        positive(bound_name, bound)?;
        if !(bound > linear) {
            return Err(ParamError::new(
                bound_name,
                bound,
                "must be greater than the linear range",
            ));
        }
        Ok(Self { linear, bound })
    }

    /// The linear range `L`.
    pub fn linear(&self) -> f64 {
        self.linear
    }

    /// The bound `U`.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// The same shape scaled by `s > 0` (`L s`, `U s`), e.g. by the `Lambda` of eq. (22).
    pub(crate) fn scaled(&self, s: f64) -> Self {
        Self { linear: self.linear * s, bound: self.bound * s }
    }

    /// `Pi(u)`. NaN maps to 0; infinities to `+-U`.
    #[inline]
    pub fn apply(&self, u: f64) -> f64 {
        let a = abs(u);
        if a <= self.linear {
            u
        } else if a.is_nan() {
            0.0
        } else {
            let w = self.bound - self.linear;
            let y = self.linear + w * tanh((a - self.linear) / w);
            if u < 0.0 { -y } else { y }
        }
    }

    /// `dPi/du` (in `(0, 1]`).
    #[inline]
    pub fn slope(&self, u: f64) -> f64 {
        let a = abs(u);
        if a <= self.linear {
            1.0
        } else {
            let t = tanh((a - self.linear) / (self.bound - self.linear));
            1.0 - t * t
        }
    }

    /// Whether `u` is outside the linear range (the saturation is shaping it).
    #[inline]
    pub fn is_active(&self, u: f64) -> bool {
        !(abs(u) <= self.linear)
    }
}
