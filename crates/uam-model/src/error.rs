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
