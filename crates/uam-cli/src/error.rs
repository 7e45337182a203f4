//! The CLI's error type: bad input (exit code 2) apart from a run that failed (exit code 1).

use std::fmt;

/// An error that ends the `uam` command, with the exit code it maps to.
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
