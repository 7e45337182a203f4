//! `uam`: simulate an aerial manipulator pushing movable structures under the paper's DOB controller.
//!
//! Subcommands: `run` (one scenario), `reproduce` (the paper's five experiments and `report.md`),
//! `compare` (every controller variant on one scenario and seed), `sweep` (Monte Carlo and grid
//! sweeps, sharded and merged with `sweep merge`), `check` (validate a scenario, robot or sweep
//! file, warning on implausible values), `dynamics` (mass matrix, bias and gravity as JSON), `fly`
//! (the companion program on a PX4 vehicle over MAVLink), `sitl` (the simulator as a PX4 vehicle or
//! PX4 SITL's simulator), `view` (Rerun recordings). Architecture: `docs/ARCHITECTURE.md`.
//! Bad input prints `error: <file>: <field>: <problem> (allowed: ...)` on stderr and exits with 2;
//! a run that ends early exits with 1.

mod cluster;
mod cmd_check;
mod cmd_compare;
mod cmd_dynamics;
mod cmd_fly;
mod cmd_reproduce;
mod cmd_run;
mod cmd_sitl;
mod cmd_sweep;
mod error;
#[cfg(test)]
mod formats;
mod output;
mod plausible;
mod sitl_px4;
mod visual;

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
    /// Run one scenario; write log.csv, summary.json, figure.png and figure.svg.
    Run(cmd_run::RunArgs),
    /// Run the paper's five experiments; one folder each plus report.md.
    Reproduce(cmd_reproduce::ReproduceArgs),
    /// Validate a scenario, robot or sweep file: explain every problem, warn on implausible values.
    Check(cmd_check::CheckArgs),
    /// Print the mass matrix, bias and gravity vectors of a robot at a state, as JSON.
    Dynamics(cmd_dynamics::DynamicsArgs),
    /// Run every controller variant on one scenario and seed; a table and an overlay figure.
    Compare(cmd_compare::CompareArgs),
    /// Monte Carlo / grid sweep (runs.csv, summary, figures); `uam sweep merge` joins shards.
    Sweep(cmd_sweep::SweepArgs),
    /// Fly a scenario on a PX4 vehicle over MAVLink 2 (the companion-computer program).
    Fly(cmd_fly::FlyArgs),
    /// Serve the simulator as a PX4 vehicle on MAVLink 2 (`--mavlink`), or as PX4 SITL's
    /// external simulator (`--px4 tcpin:HOST:PORT`, lockstep).
    Sitl(cmd_sitl::SitlArgs),
    /// Open Rerun recordings (`.rrd`, or a folder of them) in the Rerun viewer.
    View(visual::ViewArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match &cli.command {
        Command::Run(a) => cmd_run::run(a),
        Command::Reproduce(a) => cmd_reproduce::run(a),
        Command::Check(a) => cmd_check::run(a),
        Command::Dynamics(a) => cmd_dynamics::run(a),
        Command::Compare(a) => cmd_compare::run(a),
        Command::Sweep(a) => cmd_sweep::run(a),
        Command::Fly(a) => cmd_fly::run(a),
        Command::Sitl(a) => cmd_sitl::run(a),
        Command::View(a) => visual::view(a),
    };
    if let Err(e) = result {
        for line in e.to_string().lines() {
            eprintln!("error: {line}");
        }
        std::process::exit(e.exit_code());
    }
}
