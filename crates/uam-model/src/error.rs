//! The error of loading or validating a robot description.

use std::fmt;

/// A problem in a robot file: which file, which field, what is wrong and what is allowed.
///
/// Displays as `<file>: <field>: <problem> (allowed: <allowed>)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError {
    /// The file the problem is in (or `<string>` for text parsed from memory).
    pub file: String,
    /// The field, as a path into the file (`joints[1].link.mass_kg`).
    pub field: String,
    /// What is wrong.
    pub problem: String,
    /// What is allowed, when that can be said.
    pub allowed: Option<String>,
}

impl ModelError {
    /// A new error.
    pub fn new(
        file: impl Into<String>,
        field: impl Into<String>,
        problem: impl Into<String>,
        allowed: Option<&str>,
    ) -> Self {
        Self {
            file: file.into(),
            field: field.into(),
            problem: problem.into(),
            allowed: allowed.map(str::to_owned),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file, self.field, self.problem)?;
        if let Some(a) = &self.allowed {
            write!(f, " (allowed: {a})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// Why a dynamics call could not produce a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicsError {
    /// The mass matrix is not positive definite (e.g. a non-finite configuration).
    NotPositiveDefinite,
    /// An external force names a body the robot does not have.
    LinkOutOfRange {
        /// The body index the force named.
        link: usize,
        /// The robot's number of bodies (valid indices are `0..n_bodies`).
        n_bodies: usize,
    },
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositiveDefinite => write!(f, "the mass matrix is not positive definite"),
            Self::LinkOutOfRange { link, n_bodies } => write!(
                f,
                "external force on link {link}, but the robot has bodies 0..={}",
                n_bodies.saturating_sub(1)
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

/// `Ok` if every external force names a body of a robot with `n_bodies` bodies.
pub(crate) fn check_links(
    ext: &[crate::rnea::ExternalForce],
    n_bodies: usize,
) -> Result<(), DynamicsError> {
    match ext.iter().find(|e| e.link >= n_bodies) {
        Some(e) => Err(DynamicsError::LinkOutOfRange { link: e.link, n_bodies }),
        None => Ok(()),
    }
}
