//! `uam compare SCENARIO.toml [--controllers pd,pid,dob-f,dob] [--out DIR] [--seed N]`: every
//! variant on the same scenario and seed; writes `compare.md`, `compare.csv`, the overlay figure
//! `overlay.png/.svg` (end-effector x, pitch, structure motion against time, one colour per
//! controller) and each run's files in `DIR/<controller>/`.

use crate::error::{CliError, io_error};
use crate::output::write_run;
use std::path::PathBuf;
use uam_run::{ControllerRegistry, Scenario};
use uam_sweep::SuccessCriteria;
use uam_sweep::compare::{compare, to_csv, to_markdown};

/// Arguments of `uam compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Comma-separated controllers (default: every built-in variant, `uam_control::Variant::NAMES`;
    /// registered controllers by name).
    #[arg(long, default_value = uam_control::Variant::NAMES, help = format!(
        "Comma-separated controller variants ({})",
        uam_control::Variant::NAMES
    ))]
    pub controllers: String,
    /// Output folder (default `out/compare/<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed, overriding the scenario's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
}

/// Runs `uam compare`.
pub fn run(a: &CompareArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    let controllers =
        registry.resolve_list(&a.controllers, "--controllers").map_err(CliError::BadInput)?;
    let mut scenario = Scenario::from_file(&a.scenario)?;
    if let Some(s) = a.seed {
        scenario.seed = s;
    }
    a.controller_file.apply(&mut scenario, None, false)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("out/compare").join(&scenario.name));
    let runs = compare(&scenario, &controllers, &SuccessCriteria::default())?;
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
    for r in &runs {
        write_run(&out.join(r.controller.as_str()), &r.result)?;
    }
    let md = format!(
        "# `{}`: controllers compared (seed {})\n\n{}",
        scenario.name,
        scenario.seed,
        to_markdown(&runs)
    );
    for (name, text) in [("compare.md", md.clone()), ("compare.csv", to_csv(&runs))] {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| io_error(&p, e))?;
    }
    uam_viz::compare::overlay_figure(
        &runs,
        &scenario.name,
        &out.join("overlay.png"),
        &out.join("overlay.svg"),
    )
    .map_err(CliError::BadInput)?;
    print!("{md}");
    println!("wrote {}", out.display());
    Ok(())
}
