//! The `uam` command line as a library: `uam`'s own `main` is
//! `uam_cli::main_with(ControllerRegistry::builtins())`; a user crate registers its own
//! controllers ([`uam_run::CustomController`], behind `uam_control::FlightController`) and gets
//! every command with them added by name (docs/OWN_CONTROLLER.md, `examples/own-controller`).
//!
//! `uam`: simulate an aerial manipulator pushing movable structures under the paper's DOB controller.
//!
//! Subcommands: `run` (one scenario), `reproduce` (the paper's five experiments and `report.md`),
//! `compare` (every controller variant on one scenario and seed), `sweep` (Monte Carlo and grid
//! sweeps, sharded and merged with `sweep merge`), `tune` (search a controller's gains), `check` (validate a scenario, robot or sweep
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
mod cmd_tune;
mod controller_args;
mod error;
#[cfg(test)]
mod formats;
mod output;
mod plausible;
mod sitl_px4;
mod visual;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
pub use error::CliError;
pub use uam_run::{ControllerChoice, ControllerRegistry, CustomController};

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
    /// Search a controller's gains over training scenarios and seeds; write a controller file.
    Tune(cmd_tune::TuneArgs),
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

/// The options that take controller names, by subcommand (their help lists the registered names).
const CONTROLLER_OPTIONS: [(&str, &str); 5] = [
    ("run", "controller"),
    ("compare", "controllers"),
    ("reproduce", "controller"),
    ("fly", "controller"),
    ("tune", "controller"),
];

/// The command line, its controller options' help naming `registry`'s own controllers.
fn command(registry: &ControllerRegistry) -> clap::Command {
    let mut cmd = Cli::command();
    if registry.custom().is_empty() {
        return cmd;
    }
    let added: Vec<&str> = registry.custom().iter().map(CustomController::name).collect();
    let added = added.join(", ");
    for (sub, arg) in CONTROLLER_OPTIONS {
        let note = if sub == "tune" {
            format!(" (registered controllers have no gains to search: {added})")
        } else {
            format!("; registered: {added}")
        };
        cmd = cmd.mut_subcommand(sub, |s| {
            s.mut_arg(arg, |a| {
                let help = a.get_help().map(ToString::to_string).unwrap_or_default();
                a.help(format!("{help}{note}"))
            })
        });
    }
    cmd
}

/// Runs the command line `args` (the first item is the program's name) with the controllers of
/// `registry`; returns the exit code (0 done, 1 a run ended early or a check failed, 2 bad input)
/// after printing errors on stderr as `error: ...`. Help and version print and return 0.
pub fn run_with<I, T>(args: I, registry: &ControllerRegistry) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let matches = match command(registry).try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => {
            let _ = e.print();
            return e.exit_code();
        }
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return e.exit_code();
        }
    };
    let r = registry;
    let result: Result<(), CliError> = match &cli.command {
        Command::Run(a) => cmd_run::run(a, r),
        Command::Reproduce(a) => cmd_reproduce::run(a, r),
        Command::Check(a) => cmd_check::run(a, r),
        Command::Dynamics(a) => cmd_dynamics::run(a),
        Command::Compare(a) => cmd_compare::run(a, r),
        Command::Sweep(a) => cmd_sweep::run(a, r),
        Command::Tune(a) => cmd_tune::run(a, r),
        Command::Fly(a) => cmd_fly::run(a, r),
        Command::Sitl(a) => cmd_sitl::run(a),
        Command::View(a) => visual::view(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            for line in e.to_string().lines() {
                eprintln!("error: {line}");
            }
            e.exit_code()
        }
    }
}

/// The whole `uam` command line with `registry`'s controllers (the process's arguments; exits
/// with [`run_with`]'s code). A user crate's `main`:
///
/// ```no_run
/// use uam_cli::{ControllerRegistry, CustomController};
/// # fn build(setup: &uam_run::runner::Setup) -> Box<dyn uam_control::FlightController> {
/// #     Box::new(uam_control::Controller::new(setup.controller))
/// # }
/// fn main() {
///     let registry = ControllerRegistry::builtins()
///         .with(CustomController::new("mine", build))
///         .expect("a new name");
///     uam_cli::main_with(registry)
/// }
/// ```
pub fn main_with(registry: ControllerRegistry) -> ! {
    let code = run_with(std::env::args_os(), &registry);
    std::process::exit(code)
}
