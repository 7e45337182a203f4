//! `uam reproduce [--out DIR]`: the paper's five experiments, one folder each, and `report.md`.
//!
//! Exit code 1 (after `report.md` is written) when a run ends early or an observation fails; with
//! `--seeds N`, when an observation passes on fewer than `--min-pass-rate` (default 0.95) of the
//! seed sets. Exit code 2 for bad input.

use crate::error::{CliError, io_error};
use crate::output::{progress_bar, write_run};
use indicatif::MultiProgress;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use uam_run::report::{EXPERIMENTS, observations, render_markdown};
use uam_run::{ControllerRegistry, Scenario};
use uam_viz::spread::{SampledRun, sample, write_spread};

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
    /// Noise seeds per experiment: the scenario's and N-1 derived from it (default 1: the
    /// scenario's only). With N > 1, report.md gives each observation's pass rate and spread.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Use derived seeds only (sets 1..=N), never the scenarios' own: a check on seeds nobody
    /// tuned for.
    #[arg(long)]
    pub skip_shipped: bool,
    /// Physics step in seconds, overriding every scenario's `[timing] physics_dt_s`.
    #[arg(long)]
    pub physics_dt_s: Option<f64>,
    /// With N > 1: fail (exit 1) if an observation passes on fewer than this fraction of the seeds.
    #[arg(long, default_value_t = 0.95)]
    pub min_pass_rate: f64,
    /// Controller flown in every experiment instead of the scenarios' own (a built-in variant or
    /// a registered controller).
    #[arg(long, value_name = "NAME", help = format!(
        "Controller flown in every experiment instead of the scenarios' own: {}",
        uam_control::Variant::NAMES
    ))]
    pub controller: Option<String>,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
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
pub fn run(a: &ReproduceArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    crate::visual::check_rrd_available(&a.visual.rrd)?;
    let controller =
        crate::controller_args::resolve(registry, a.controller.as_deref(), "--controller")?;
    let dir = scenario_dir(&a.scenarios);
    // Load (and validate) everything before running anything.
    let mut scenarios = Vec::new();
    let mut problems = Vec::new();
    for id in EXPERIMENTS {
        match Scenario::from_file(&dir.join(format!("{id}.toml"))) {
            Ok(mut s) => {
                crate::controller_args::apply_controller(
                    &mut s,
                    controller.as_ref(),
                    &a.controller_file,
                    true,
                )?;
                scenarios.push(s)
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    if !problems.is_empty() {
        return Err(CliError::BadInput(problems.join("\n")));
    }
    if let Some(dt) = a.physics_dt_s {
        for s in &mut scenarios {
            s.timing.physics_dt_s = dt;
            let ok = dt.is_finite()
                && dt > 0.0
                && dt <= 0.01
                && uam_run::scenario::period_steps(s.timing.position_period_s, dt).is_some()
                && uam_run::scenario::period_steps(s.timing.attitude_period_s, dt).is_some();
            if !ok {
                return Err(CliError::BadInput(format!(
                    "--physics-dt-s: got {dt}; allowed: a step in (0, 0.01] s that divides {}'s loop periods",
                    s.name
                )));
            }
        }
    }
    if a.seeds == 0 {
        return Err(CliError::BadInput("--seeds: got 0; allowed: 1 or more".into()));
    }
    if a.seeds > 1 || a.skip_shipped {
        return run_seeds(a, &dir, &scenarios);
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
    // Exit 1 when a run ended early or any observation fails; report.md is written either way.
    let mut failed: Vec<String> = done
        .iter()
        .filter(|(_, r)| !r.outcome.is_completed())
        .map(|(n, r)| format!("{n}: run ended early: {}", r.summary.outcome))
        .collect();
    failed.extend(
        obs.iter()
            .filter(|o| !o.pass)
            .map(|o| format!("{}: \"{}\" fails: {}", o.experiment, o.paper, o.measured)),
    );
    if failed.is_empty() { Ok(()) } else { Err(CliError::RunFailed(failed.join("\n"))) }
}

/// `uam reproduce --seeds N`: every experiment over N seed sets, pass rates and spreads.
fn run_seeds(a: &ReproduceArgs, dir: &Path, scenarios: &[Scenario]) -> Result<(), CliError> {
    use uam_run::seeds::{derived_seed, rates, render_rates_markdown};
    let first = u64::from(a.skip_shipped);
    let sets: Vec<u64> = (first..first + a.seeds).collect();
    let jobs: Vec<(u64, Scenario)> = sets
        .iter()
        .flat_map(|&i| {
            scenarios.iter().map(move |s| {
                let mut s = s.clone();
                s.seed = derived_seed(s.seed, i);
                (i, s)
            })
        })
        .collect();
    let pb = indicatif::ProgressBar::new(jobs.len() as u64);
    let results: Vec<_> = jobs
        .par_iter()
        .map(|(_, s)| {
            let r = uam_run::runner::run(s, &mut |_| {});
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    let mut runs = Vec::new();
    // Each experiment's traces over the seeds, the first set's run first (its line in spread.png).
    let mut sampled: Vec<(String, Vec<SampledRun>)> =
        scenarios.iter().map(|s| (s.name.clone(), Vec::new())).collect();
    for ((i, s), r) in jobs.iter().zip(results) {
        let r = r?;
        if let Some((_, v)) = sampled.iter_mut().find(|(n, _)| *n == s.name) {
            let one = sample(&r.log, s.seed, s.duration_s);
            if *i == first { v.insert(0, one) } else { v.push(one) }
        }
        // Set `first`'s runs in full (log, figures), every run's summary.
        let d = a.out.join(&s.name);
        if *i == first {
            write_run(&d, &r)?;
        }
        let sd = d.join("seeds");
        std::fs::create_dir_all(&sd).map_err(|e| io_error(&sd, e))?;
        let p = sd.join(format!("summary-{}.json", s.seed));
        let json = serde_json::to_string_pretty(&r.summary).map_err(|e| io_error(&p, e))?;
        std::fs::write(&p, json + "\n").map_err(|e| io_error(&p, e))?;
        runs.push((*i, s.name.clone(), r.summary));
    }
    let per_set: Vec<uam_run::seeds::SeedSet<'_>> = sets
        .iter()
        .map(|&i| {
            let pairs: Vec<(&str, &uam_run::Summary)> =
                runs.iter().filter(|(j, _, _)| *j == i).map(|(_, n, s)| (n.as_str(), s)).collect();
            (observations(&pairs), pairs)
        })
        .collect();
    for (name, v) in &sampled {
        let title = format!(
            "{name}: {} seeds, 5-95 % band and median over the seeds, line: seed {}",
            v.len(),
            v.first().map(|r| r.seed).unwrap_or_default()
        );
        write_spread(&a.out.join(name), &title, v).map_err(CliError::BadInput)?;
    }
    let r = rates(&per_set);
    let dt = scenarios.first().map(|s| s.timing.physics_dt_s).unwrap_or(0.0);
    let header = format!(
        "Scenarios from `{}`, {} noise seeds each ({}; derived seeds: `uam_run::seeds::derived_seed`), physics step {} s. Set {first}'s runs in full under `{}/<experiment>/`, every run's summary in `<experiment>/seeds/`, the spread of each experiment's traces over the seeds in `<experiment>/spread.png` (5-95 % band, median, set {first}'s line). Command: `uam reproduce --seeds {}{}{}`.",
        dir.display(),
        a.seeds,
        if a.skip_shipped {
            "derived only, not the shipped seeds"
        } else {
            "the scenario's and derived"
        },
        dt,
        a.out.display(),
        a.seeds,
        if a.skip_shipped { " --skip-shipped" } else { "" },
        a.physics_dt_s.map(|d| format!(" --physics-dt-s {d}")).unwrap_or_default(),
    );
    let mut md = render_rates_markdown(&r, &header, a.min_pass_rate);
    md.push_str("\n## Outcomes of every run\n\n| experiment | seed | outcome | max tilt [deg] | max pad distance [m] |\n|---|---|---|---|---|\n");
    for (_, n, s) in &runs {
        md.push_str(&format!(
            "| {n} | {} | {} | {:.1} | {} |\n",
            s.seed,
            s.outcome.replace('|', "/"),
            s.max_tilt_deg,
            s.max_pad_distance_m.map(|d| format!("{d:.3}")).unwrap_or_else(|| "-".into())
        ));
    }
    std::fs::create_dir_all(&a.out).map_err(|e| io_error(&a.out, e))?;
    let report = a.out.join("report.md");
    std::fs::write(&report, &md).map_err(|e| io_error(&report, e))?;
    for o in &r {
        let spread = o
            .spread()
            .map(|(lo, m, hi)| format!("median {m:.3} (5-95 %: {lo:.3}-{hi:.3})"))
            .unwrap_or_default();
        println!("{:>24} {:>5.1} % {}  {spread}", o.experiment, 100.0 * o.rate(), o.paper);
    }
    let below: Vec<String> = r
        .iter()
        .filter(|o| o.rate() < a.min_pass_rate)
        .map(|o| format!("{}: \"{}\" passes on {}/{}", o.experiment, o.paper, o.passed, o.total))
        .collect();
    println!(
        "{} of {} observations pass on at least {:.0} % of {} seed sets; wrote {}",
        r.len() - below.len(),
        r.len(),
        100.0 * a.min_pass_rate,
        a.seeds,
        report.display()
    );
    if below.is_empty() { Ok(()) } else { Err(CliError::RunFailed(below.join("\n"))) }
}
