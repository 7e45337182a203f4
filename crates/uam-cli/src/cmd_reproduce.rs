//! `uam reproduce [--out DIR]`: the paper's five experiments, one folder each, and `report.md`.

use crate::error::{CliError, io_error};
use crate::output::{progress_bar, write_run};
use indicatif::MultiProgress;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use uam_run::Scenario;
use uam_run::report::{EXPERIMENTS, observations, render_markdown};

/// Arguments of `uam reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Folder holding the experiments' scenario files (`wall.toml`, `cart-33kg.toml`, ...);
    /// default `scenarios` in the current folder, else the repository's.
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// `--animate`, `--rrd DIR`.
    #[command(flatten)]
    pub visual: crate::visual::ReproduceVisualArgs,
}

fn scenario_dir(given: &Option<PathBuf>) -> PathBuf {
    if let Some(d) = given {
        return d.clone();
    }
    let here = PathBuf::from("scenarios");
    if here.join("wall.toml").is_file() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// Runs `uam reproduce`.
pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    crate::visual::check_rrd_available(&a.visual.rrd)?;
    let dir = scenario_dir(&a.scenarios);
    // Load (and validate) everything before running anything.
    let mut scenarios = Vec::new();
    let mut problems = Vec::new();
    for id in EXPERIMENTS {
        match Scenario::from_file(&dir.join(format!("{id}.toml"))) {
            Ok(s) => scenarios.push(s),
            Err(e) => problems.push(e.to_string()),
        }
    }
    if !problems.is_empty() {
        return Err(CliError::BadInput(problems.join("\n")));
    }
    let multi = MultiProgress::new();
    let results: Vec<_> = scenarios
        .par_iter()
        .map(|s| {
            let pb = multi.add(progress_bar(&s.name));
            let r = uam_run::runner::run(s, &mut |f| pb.set_position((f * 1000.0) as u64));
            pb.finish_and_clear();
            r
        })
        .collect();
    let mut done = Vec::new();
    for (s, r) in scenarios.iter().zip(results) {
        let r = r?;
        write_run(&a.out.join(&s.name), &r)?;
        a.visual.write(&a.out.join(&s.name), s, &r)?;
        done.push((s.name.clone(), r));
    }
    let pairs: Vec<(&str, &uam_run::Summary)> =
        done.iter().map(|(n, r)| (n.as_str(), &r.summary)).collect();
    let obs = observations(&pairs);
    let header = format!(
        "Scenarios from `{}`; one folder per experiment under `{}` (log.csv, summary.json, figure.png, figure.svg).",
        dir.display(),
        a.out.display()
    );
    let md = render_markdown(&obs, &header);
    let report = a.out.join("report.md");
    std::fs::write(&report, &md).map_err(|e| io_error(&report, e))?;
    for (name, r) in &done {
        println!("{name:>10}: {} ({:.3} s wall)", r.summary.outcome, r.summary.wall_time_s);
    }
    let passed = obs.iter().filter(|o| o.pass).count();
    println!("{passed} of {} observations pass; wrote {}", obs.len(), report.display());
    let failed: Vec<String> = done
        .iter()
        .filter(|(_, r)| !r.outcome.is_completed())
        .map(|(n, r)| format!("{n}: run ended early: {}", r.summary.outcome))
        .collect();
    if failed.is_empty() { Ok(()) } else { Err(CliError::RunFailed(failed.join("\n"))) }
}
