//! The parameter-validation error.

use core::fmt;

/// How many dotted segments a [`ParamError`]'s path holds at most (`dob.saturation_u_m_s2.bound`
/// is three; the runner's `controller_config.` prefix is added outside, with a heap).
const MAX_PATH_SEGMENTS: usize = 4;

/// A controller parameter that failed validation: which one, its value, and what is allowed.
///
/// Each block validates its own fields ([`ParamError::new`] with the field's name) and the block
/// that holds it prefixes its section ([`ParamError::within`]), so the path is the configuration's
/// (`dob.saturation_u_m_s2.bound`) without a heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// Segments of the dotted path, outermost first; unused ones are empty.
    segments: [&'static str; MAX_PATH_SEGMENTS],
    /// The offending value (for vector parameters, the offending entry).
    pub value: f64,
    /// What the parameter must satisfy, e.g. `"must be > 0"`.
    pub requirement: &'static str,
}

impl ParamError {
    /// Builds an error for `parameter` (a field name, or a dotted path as it appears in the
    /// configuration, e.g. `"dob.a1"`).
    pub const fn new(parameter: &'static str, value: f64, requirement: &'static str) -> Self {
        Self { segments: [parameter, "", "", ""], value, requirement }
    }

    /// The same error inside section `section`: `kp_per_s2` becomes `horizontal.kp_per_s2`. An
    /// empty section leaves the path as it is. Beyond four segments the innermost
    /// is dropped (no configuration is that deep).
    #[must_use]
    pub const fn within(self, section: &'static str) -> Self {
        if section.is_empty() {
            return self;
        }
        let s = self.segments;
        Self { segments: [section, s[0], s[1], s[2]], ..self }
    }

    /// The dotted path of the parameter, e.g. `dob.a0/a1^2` (formats with `{}`).
    pub const fn path(&self) -> ParamPath {
        ParamPath(self.segments)
    }
}

/// The dotted path of a [`ParamError`]'s parameter ([`ParamError::path`]); compares with a `&str`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamPath([&'static str; MAX_PATH_SEGMENTS]);

impl ParamPath {
    fn parts(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.0.iter().copied().filter(|s| !s.is_empty())
    }
}

impl fmt::Display for ParamPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, part) in self.parts().enumerate() {
            if i > 0 {
                f.write_str(".")?;
            }
            f.write_str(part)?;
        }
        Ok(())
    }
}

impl PartialEq<&str> for ParamPath {
    fn eq(&self, other: &&str) -> bool {
        let mut rest = *other;
        for (i, part) in self.parts().enumerate() {
            if i > 0 {
                match rest.strip_prefix('.') {
                    Some(r) => rest = r,
                    None => return false,
                }
            }
            match rest.strip_prefix(part) {
                Some(r) => rest = r,
                None => return false,
            }
        }
        rest.is_empty()
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid controller parameter `{}` = {}: {}",
            self.path(),
            self.value,
            self.requirement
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

/// Prefixes the section `path` to the error of one block's validation.
pub(crate) fn within(
    path: &'static str,
    validate: impl FnOnce() -> Result<(), ParamError>,
) -> Result<(), ParamError> {
    validate().map_err(|e| e.within(path))
}

/// Checks every entry of `v` with [`positive`].
pub(crate) fn positive3(parameter: &'static str, v: &[f64; 3]) -> Result<(), ParamError> {
    v.iter().try_for_each(|x| positive(parameter, *x).map(|_| ()))
}

/// Checks every entry of `v` with [`non_negative`].
pub(crate) fn non_negative3(parameter: &'static str, v: &[f64; 3]) -> Result<(), ParamError> {
    v.iter().try_for_each(|x| non_negative(parameter, *x).map(|_| ()))
}
