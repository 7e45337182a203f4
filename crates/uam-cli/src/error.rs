//! The CLI's error type: bad input (exit code 2) apart from a run that failed (exit code 1).

use std::fmt;

/// An error that ends the `uam` command, with the exit code it maps to.
///
/// The message may hold several lines (one problem each); `main` prefixes each with `error: `.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a file, field or argument is wrong. Exit code 2.
    BadInput(String),
    /// A run that started but failed (diverged, ended early). Exit code 1.
    RunFailed(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::RunFailed(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::BadInput(m) | CliError::RunFailed(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CliError {}

impl From<uam_run::LoadError> for CliError {
    fn from(e: uam_run::LoadError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

/// An I/O error on an output path: the path and what went wrong (exit code 2: the output folder is
/// part of the input).
pub fn io_error(path: &std::path::Path, e: impl fmt::Display) -> CliError {
    CliError::BadInput(format!("{}: cannot write: {e}", path.display()))
}
