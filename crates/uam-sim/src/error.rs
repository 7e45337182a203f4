//! The simulator's parameter error: a value outside its allowed range, named by the simulator's own
//! field names (relative to the struct validated, e.g. `mass_kg` of a cart, `gyro.rate_hz` of the
//! sensors); the runner prefixes the section of the file it read them from.

use thiserror::Error;

/// A parameter outside its allowed range (shared by the world-side parameter structs: contact,
/// structures, sensors, ground).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value}: allowed {allowed}")]
pub struct ParamError {
    /// Dotted path of the offending field relative to the struct validated, e.g.
    /// `stiffness_n_per_m` of [`crate::contact::ContactParams`], `mocap_vehicle.rate_hz` of
    /// [`crate::sensors::SensorParams`].
    pub field: String,
    /// The rejected value.
    pub value: f64,
    /// Human description of the allowed range, e.g. `"finite, in [100, 1e6] N/m"`.
    pub allowed: &'static str,
}

impl ParamError {
    /// The same error one level up: `prefix.field` (a composite struct naming its member).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }
}

/// Check that `value` is finite and lies in `[lo, hi]`; otherwise name the field and the range.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError { field: field.into(), value, allowed })
    }
}
