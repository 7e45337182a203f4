//! `uam`: simulate an aerial manipulator pushing movable structures under the paper's DOB controller.

mod cmd_dynamics;
mod error;

use clap::{Parser, Subcommand};
use error::CliError;

/// Aerial manipulator pushing movable structures: simulation, reproduction of the paper, sweeps.
#[derive(Debug, Parser)]
#[command(name = "uam", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the mass matrix, bias and gravity vectors of a robot at a state, as JSON.
    Dynamics(cmd_dynamics::DynamicsArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match &cli.command {
        Command::Dynamics(a) => cmd_dynamics::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
