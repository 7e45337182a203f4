//! The parameter-validation error.

use core::fmt;

/// A controller parameter that failed validation: which one, its value, and what is allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// Dotted path of the parameter as it appears in the configuration, e.g. `"dob.a1"`.
    pub parameter: &'static str,
    /// The offending value (for vector parameters, the offending entry).
    pub value: f64,
    /// What the parameter must satisfy, e.g. `"must be > 0"`.
    pub requirement: &'static str,
}

impl ParamError {
    /// Builds an error.
    pub const fn new(parameter: &'static str, value: f64, requirement: &'static str) -> Self {
        Self { parameter, value, requirement }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid controller parameter `{}` = {}: {}",
            self.parameter, self.value, self.requirement
        )
    }
}

impl core::error::Error for ParamError {}

/// Checks `value > 0` and finite.
pub(crate) fn positive(parameter: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(parameter, value, "must be finite and > 0"))
    }
}

/// Checks `value >= 0` and finite.
pub(crate) fn non_negative(parameter: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(parameter, value, "must be finite and >= 0"))
    }
}
