//! `uam dynamics ROBOT --q ... --v ...` (placeholder).

use crate::error::CliError;

/// Arguments of `uam dynamics`.
#[derive(Debug, clap::Args)]
pub struct DynamicsArgs {
    /// Robot file: a robot TOML, or a URDF whose root link is the floating base.
    pub robot: std::path::PathBuf,
    /// Generalized position, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Generalized velocity, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub v: String,
}

/// Runs `uam dynamics`.
pub fn run(_args: &DynamicsArgs) -> Result<(), CliError> {
    Err(CliError::BadInput("uam dynamics: not built yet".into()))
}
