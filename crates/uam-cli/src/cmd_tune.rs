//! `uam tune SCENARIO... --controller NAME [--budget RUNS] [--seeds K] [--seed S]
//! [--bound GAIN=LOW:HIGH]... [--jobs J] --out FILE`: searches the controller's gains
//! (`uam_sweep::tune`, where the objective, the bounds and the search are documented) and writes
//! the best as a controller-gains file, with the search history beside it (`FILE` with the
//! extension `.history.csv`). This file parses the arguments and does the I/O only.

use crate::error::{CliError, io_error};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use uam_run::Scenario;
use uam_run::{ControllerChoice, ControllerRegistry};
use uam_sweep::SuccessCriteria;
use uam_sweep::tune::{TuneSpec, check_bounds, history_csv, search_space, with_bounds};

/// Arguments of `uam tune`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Training scenarios (each must pass `uam check`).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// The controller whose gains are searched.
    #[arg(long, value_name = "NAME", help = format!(
        "The controller whose gains are searched: {}",
        uam_control::Variant::NAMES
    ))]
    pub controller: String,
    /// Simulated runs the search may spend (each candidate: scenarios x seeds runs).
    #[arg(long, value_name = "RUNS", default_value_t = 1000)]
    pub budget: u64,
    /// Training noise seeds per scenario (derived from `--seed`, never the scenario's own).
    #[arg(long, value_name = "K", default_value_t = 2)]
    pub seeds: u64,
    /// Seed of the search and of the training noise seeds: the same seed, the same file.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Bounds of one gain, replacing the shipped ones: `GAIN=LOW:HIGH` (repeatable; the gains and
    /// their bounds: docs/TUNING.md). Each bound must be inside the gain's valid range.
    #[arg(long, value_name = "GAIN=LOW:HIGH", allow_hyphen_values = true)]
    pub bound: Vec<String>,
    /// Worker threads (default: all cores). The file does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The controller-gains file to write.
    #[arg(long)]
    pub out: PathBuf,
}

fn bad(e: impl std::fmt::Display) -> CliError {
    CliError::BadInput(e.to_string())
}

fn parse_bound(s: &str) -> Result<(String, f64, f64), CliError> {
    let err = || bad(format!("--bound {s}: allowed: GAIN=LOW:HIGH, e.g. attitude.kp_per_s=3:12"));
    let (name, range) = s.split_once('=').ok_or_else(err)?;
    let (lo, hi) = range.split_once(':').ok_or_else(err)?;
    let lo: f64 = lo.trim().parse().map_err(|_| err())?;
    let hi: f64 = hi.trim().parse().map_err(|_| err())?;
    Ok((name.trim().to_string(), lo, hi))
}

/// Runs `uam tune`.
pub fn run(a: &TuneArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    let controller = match registry.resolve(&a.controller, "--controller").map_err(bad)? {
        ControllerChoice::Builtin(v) => v,
        ControllerChoice::Custom(c) => {
            return Err(bad(format!(
                "--controller: {} is a registered controller: uam tune searches the gains of the built-in ones (allowed: {})",
                c.name(),
                uam_control::Variant::NAMES
            )));
        }
    };
    if a.budget == 0 {
        return Err(bad("--budget: 0 runs (allowed: at least 2 x scenarios x --seeds)"));
    }
    if a.seeds == 0 {
        return Err(bad("--seeds: 0 (allowed: at least 1)"));
    }
    if a.jobs == Some(0) {
        return Err(bad("--jobs: 0 (allowed: at least 1)"));
    }
    let bounds = a.bound.iter().map(|b| parse_bound(b)).collect::<Result<Vec<_>, _>>()?;
    let space = with_bounds(search_space(controller), &bounds).map_err(bad)?;
    check_bounds(controller, &space).map_err(|e| bad(format!("--bound {e}")))?;
    let mut scenarios = Vec::new();
    let mut problems = Vec::new();
    for p in &a.scenarios {
        match Scenario::from_file(p).and_then(|s| {
            let s = Scenario { controller, ..s };
            uam_run::runner::check(&s).map(|_| s)
        }) {
            Ok(s) => scenarios.push(s),
            Err(e) => problems.push(format!("{e}\n{}: does not check (uam check)", p.display())),
        }
    }
    if !problems.is_empty() {
        return Err(bad(problems.join("\n")));
    }
    let spec = TuneSpec {
        controller,
        scenarios,
        seeds: a.seeds,
        seed: a.seed,
        budget_runs: a.budget,
        space,
        success: SuccessCriteria::default(),
    };
    let (particles, steps) = spec.plan().map_err(bad)?;
    let total = particles as u64 * (steps + 1) * spec.runs_per_candidate();
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix:>12} [{bar:40}] {pos}/{len} runs {elapsed} (eta {eta})",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(format!("tune {controller}"));
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(a.jobs.unwrap_or(0)).build().map_err(bad)?;
    let result = pool.install(|| spec.run(&|| pb.inc(1))).map_err(bad)?;
    pb.finish_and_clear();
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    }
    let header = format!(
        "# Gains of `{controller}` found by `uam tune` (docs/TUNING.md); [tuned] records how.\n"
    );
    let text = format!("{header}{}", result.file.to_toml_string());
    std::fs::write(&a.out, text).map_err(|e| io_error(&a.out, e))?;
    let hist = a.out.with_extension("history.csv");
    std::fs::write(
        &hist,
        history_csv(
            &spec.space,
            &spec.scenarios.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
            &result.history,
        ),
    )
    .map_err(|e| io_error(&hist, e))?;
    let b = &result.history[result.best];
    let c = &result.history[0];
    println!(
        "{controller}: best {} of {} training runs succeed (cost {:.3}; the shared calibration: {} of {}, cost {:.3}), \
         {} candidates in {} runs; wrote {} and {}",
        b.successes,
        b.runs,
        b.cost,
        c.successes,
        c.runs,
        c.cost,
        result.history.len(),
        result.history.iter().map(|e| e.runs).sum::<usize>(),
        a.out.display(),
        hist.display()
    );
    Ok(())
}
