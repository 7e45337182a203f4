//! `uam run SCENARIO.toml [--out DIR] [--controller NAME] [--seed N] [--duration-s S]`.

use crate::error::CliError;
use crate::output::{progress_bar, write_run};
use std::path::PathBuf;
use uam_run::ControllerRegistry;

/// Arguments of `uam run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Output folder (default `out/<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Controller, overriding the scenario's (a built-in variant or a registered controller).
    #[arg(long, value_name = "NAME", help = format!(
        "Controller variant, overriding the scenario's: {}",
        uam_control::Variant::NAMES
    ))]
    pub controller: Option<String>,
    /// Seed, overriding the scenario's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulated duration in seconds, overriding the scenario's `duration_s` (0 < S <= 3600).
    #[arg(long, allow_hyphen_values = true)]
    pub duration_s: Option<f64>,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
    /// `--animate`, `--rrd FILE`.
    #[command(flatten)]
    pub visual: crate::visual::RunVisualArgs,
}

/// Runs `uam run`.
pub fn run(a: &RunArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    crate::visual::check_rrd_available(&a.visual.rrd)?;
    let mut scenario = crate::controller_args::scenario_with_controller(
        registry,
        &a.scenario,
        a.controller.as_deref(),
        &a.controller_file,
    )?;
    if let Some(s) = a.seed {
        scenario.seed = s;
    }
    if let Some(d) = a.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 3600.0) {
            return Err(CliError::BadInput(format!(
                "--duration-s: got {d} (allowed: a number of seconds in (0, 3600])"
            )));
        }
        scenario.duration_s = d;
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let pb = progress_bar(&scenario.name);
    let result = uam_run::runner::run(&scenario, &mut |f| pb.set_position((f * 1000.0) as u64))?;
    pb.finish_and_clear();
    write_run(&out, &result)?;
    a.visual.write(&out, &scenario, &result)?;
    let s = &result.summary;
    println!(
        "{}: {} ({} s simulated in {:.3} s); wrote {}",
        s.scenario,
        s.outcome,
        s.sim_time_s,
        s.wall_time_s,
        out.display()
    );
    if result.outcome.is_completed() {
        Ok(())
    } else {
        Err(CliError::RunFailed(format!(
            "{}: run ended early: {}",
            a.scenario.display(),
            s.outcome
        )))
    }
}
