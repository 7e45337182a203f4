//! `uam sweep SWEEP.toml [--out DIR] [--shard K/N|auto [--shards N]] [--jobs J]`,
//! `uam sweep SWEEP.toml --slurm N [--out DIR]` and `uam sweep merge --out DIR SHARD_DIR...`.
//!
//! A sweep writes `runs.csv` (one row per run, sorted by run index), `sweep.json` (what the folder
//! holds), and for a whole sweep (or a merge) `summary.csv`, `summary.md` and the figures
//! `success.png/.svg` and, if the sweep file asks for one, `plot.png/.svg`. A shard writes only
//! `runs.csv` and `sweep.json`; `merge` checks that the shards are of one sweep and complete, and
//! writes what the unsharded sweep would have written, row for row. Every folder is written under
//! a temporary name and renamed into place, so a rerun replaces it whole (docs/CLUSTER.md).

use crate::cluster::{self, SlurmPlan, Staged};
use crate::error::{CliError, io_error};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use uam_run::{ControllerChoice, ControllerRegistry};
use uam_sweep::shards::{merge_shards, read_shard_dir};
use uam_sweep::summary;
use uam_sweep::{RunsTable, Shard, SweepMeta, SweepSpec, execute, run_planned};
use uam_viz::plot::{line_figure, success_figure};

/// Arguments of `uam sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// Sweep file.
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    // (clap's help turns a braced n into a line break, hence "n in braces" below.)
    /// Output folder (default `out/sweeps/<sweep name>`, with `-shard-K-of-N` for a shard); `{k}`
    /// and n in braces in it take the shard's number and count (docs/CLUSTER.md). With `--slurm`:
    /// the job's folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only the runs i with i % N == K - 1 (1 <= K <= N); `auto`: K/N from UAM_SHARD, a Slurm
    /// job array or a Kubernetes Indexed Job (docs/CLUSTER.md).
    #[arg(long)]
    pub shard: Option<String>,
    /// With `--shard auto`: the number of shards (needed for a Kubernetes Indexed Job, checked
    /// against the others).
    #[arg(long)]
    pub shards: Option<u64>,
    /// Write the sbatch scripts of a Slurm array of N shards and its merge job to `--out`
    /// (submit with `bash DIR/submit.sh`); runs nothing.
    #[arg(long, value_name = "N")]
    pub slurm: Option<u64>,
    /// With `--slurm`: CPUs per array task (its `--jobs`).
    #[arg(long, value_name = "C", default_value_t = 1)]
    pub slurm_cpus: u64,
    /// With `--slurm`: an extra `#SBATCH` option for both jobs, e.g. `--sbatch=--partition=short`
    /// (repeatable).
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only run I of the sweep (runs.csv's `run_index`), with its drawn values, controller and
    /// noise seed, and write its `log.csv`, `summary.json` and figures as `uam run` does, to `--out`
    /// (default `out/sweeps/<sweep name>-run-I`).
    #[arg(long, value_name = "I")]
    pub replay: Option<u64>,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
    /// `merge`: join shards.
    #[command(subcommand)]
    pub merge: Option<SweepSub>,
}

/// `uam sweep merge`.
#[derive(Debug, clap::Subcommand)]
pub enum SweepSub {
    /// Join the output folders of the shards of one sweep into one folder.
    Merge {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// The shards' output folders (each with runs.csv and sweep.json).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

fn bad(e: impl std::fmt::Display) -> CliError {
    CliError::BadInput(e.to_string())
}

/// Runs `uam sweep`.
pub fn run(a: &SweepArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    if let Some(SweepSub::Merge { out, shards }) = &a.merge {
        return merge(out, shards);
    }
    let Some(file) = &a.sweep else { return Err(bad("sweep: a sweep file is needed")) };
    let mut spec = SweepSpec::from_file_with(file, registry)?;
    let custom: Vec<&str> = spec
        .controllers
        .iter()
        .filter(|c| c.builtin().is_none())
        .map(ControllerChoice::as_str)
        .collect();
    if a.slurm.is_some() && !custom.is_empty() {
        return Err(bad(format!(
            "--slurm: the sweep names registered controllers ({}) that the cluster's `uam` does not know (allowed: built-in controllers, or run the shards with this program's `sweep --shard K/N`)",
            custom.join(", ")
        )));
    }
    spec.space.controller_files = a.controller_file.load()?;
    if a.slurm.is_some() && !spec.space.controller_files.is_empty() {
        return Err(bad(
            "--controller-file: not with --slurm (allowed: name the file in the scenario's [controller_config] file)",
        ));
    }
    if let Some(n) = a.slurm {
        return slurm(a, &spec, n);
    }
    if let Some(i) = a.replay {
        return replay(a, &spec, i);
    }
    if a.shards == Some(0) {
        return Err(bad("--shards: 0 (allowed: at least 1)"));
    }
    let (shard, source) = match a.shard.as_deref() {
        Some("auto") => {
            let found = cluster::shard_from_env(a.shards).map_err(bad)?;
            (found.shard, Some(found.source))
        }
        Some(s) => {
            if a.shards.is_some() {
                return Err(bad("--shards: only with --shard auto (allowed: --shard K/N alone)"));
            }
            let shard = Shard::parse(s).map_err(|e| {
                bad(format!("{}: {} (allowed: {} or auto)", e.field, e.problem, e.allowed))
            })?;
            (shard, None)
        }
        None if a.shards.is_some() => {
            return Err(bad("--shards: only with --shard auto (allowed: --shard auto --shards N)"));
        }
        None => (Shard::ALL, None),
    };
    if a.jobs == Some(0) {
        return Err(bad("--jobs: 0 (allowed: at least 1)"));
    }
    let out = match &a.out {
        Some(o) => cluster::out_for_shard(o, shard),
        None => {
            let name = if shard.n > 1 {
                format!("{}-shard-{}-of-{}", spec.name, shard.k, shard.n)
            } else {
                spec.name.clone()
            };
            PathBuf::from("out/sweeps").join(name)
        }
    };
    if let Some(src) = &source {
        eprintln!("{}: shard {shard} (from {src}) -> {}", spec.name, out.display());
    }
    // The identity of the inputs as they are before the runs start.
    let meta = SweepMeta::of(&spec, shard).map_err(bad)?;
    let staged = Staged::new(&out).map_err(bad)?;
    let n = shard.indices(spec.total_runs()).len() as u64;
    let pb = ProgressBar::new(n);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix:>12} [{bar:40}] {pos}/{len} runs {elapsed} (eta {eta})",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(spec.name.clone());
    let clock = std::time::Instant::now();
    let table =
        execute(&spec, shard, a.jobs.unwrap_or(0), run_planned, &|| pb.inc(1)).map_err(bad)?;
    pb.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();
    write_outputs(staged.path(), &table, &meta, shard.n == 1)?;
    staged.commit().map_err(bad)?;
    let errors = table
        .rows
        .iter()
        .filter(|r| r[table.column("outcome").unwrap_or(0)].starts_with("error"))
        .count();
    println!(
        "{}: {} runs{} in {wall:.1} s ({:.1} runs/s); wrote {}",
        spec.name,
        table.rows.len(),
        if shard.n > 1 { format!(" (shard {shard})") } else { String::new() },
        table.rows.len() as f64 / wall.max(1e-9),
        out.display()
    );
    if errors > 0 {
        return Err(CliError::RunFailed(format!(
            "{errors} runs could not be set up (see the outcome column of runs.csv)"
        )));
    }
    Ok(())
}

/// Runs `uam sweep --replay I`: run I alone, with its whole log and figures.
fn replay(a: &SweepArgs, spec: &SweepSpec, i: u64) -> Result<(), CliError> {
    if a.shard.is_some() || a.shards.is_some() {
        return Err(bad("--replay: one run (allowed: --replay I without --shard/--shards)"));
    }
    let total = spec.total_runs();
    if i >= total {
        return Err(bad(format!(
            "--replay: run {i} (allowed: a run_index from 0 to {})",
            total.saturating_sub(1)
        )));
    }
    let plan = spec.plan(i);
    let setup = uam_sweep::planned_setup(spec, &plan).map_err(bad)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/sweeps").join(format!("{}-run-{i}", spec.name)));
    let result = uam_run::runner::run_setup(&setup, &mut |_| {});
    crate::output::write_run(&out, &result)?;
    let s = &result.summary;
    println!(
        "{} run {i} ({}, seed {}): {} ({} s simulated); wrote {}",
        spec.name,
        s.controller,
        s.seed,
        s.outcome,
        s.sim_time_s,
        out.display()
    );
    Ok(())
}

/// Runs `uam sweep --slurm N`: writes the job folder's scripts (docs/CLUSTER.md).
fn slurm(a: &SweepArgs, spec: &SweepSpec, n: u64) -> Result<(), CliError> {
    if a.shard.is_some() || a.shards.is_some() {
        return Err(bad("--slurm: the scripts choose the shards (allowed: --slurm N without \
             --shard/--shards)"));
    }
    if n == 0 || n > spec.total_runs() {
        return Err(bad(format!(
            "--slurm: {n} shards (allowed: 1 to the sweep's {} runs)",
            spec.total_runs()
        )));
    }
    if a.slurm_cpus == 0 {
        return Err(bad("--slurm-cpus: 0 (allowed: at least 1)"));
    }
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("out/sweeps").join(&spec.name));
    for sub in ["logs", "shards"] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(|e| io_error(&p, e))?;
    }
    let abs = |p: &Path| {
        p.canonicalize().map_err(|e| bad(format!("{}: cannot resolve: {e}", p.display())))
    };
    let uam = std::env::current_exe().map_err(|e| bad(format!("the uam binary's path: {e}")))?;
    let plan = SlurmPlan {
        name: spec.name.clone(),
        sweep: abs(&spec.file)?,
        uam: abs(&uam)?,
        shards: n,
        cpus: a.slurm_cpus,
        sbatch: a.sbatch.clone(),
        dir: abs(&dir)?,
    };
    for (name, text) in cluster::slurm_files(&plan) {
        let p = plan.dir.join(name);
        std::fs::write(&p, text).map_err(|e| io_error(&p, e))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755));
        }
    }
    println!(
        "{}: wrote the Slurm array of {n} shards and its merge job to {}; submit with\n  bash {}",
        spec.name,
        plan.dir.display(),
        cluster::sh_quote(&plan.dir.join("submit.sh").to_string_lossy())
    );
    Ok(())
}

/// Runs `uam sweep merge`.
fn merge(out: &Path, shards: &[PathBuf]) -> Result<(), CliError> {
    let parts =
        shards.iter().map(|d| read_shard_dir(d)).collect::<Result<Vec<_>, _>>().map_err(bad)?;
    let (meta, merged) = merge_shards(&parts).map_err(bad)?;
    let staged = Staged::new(out).map_err(bad)?;
    write_outputs(staged.path(), &merged, &meta, true)?;
    staged.commit().map_err(bad)?;
    println!(
        "{}: merged {} shards, {} runs; wrote {}",
        meta.name,
        shards.len(),
        merged.rows.len(),
        out.display()
    );
    Ok(())
}

/// Metrics shown in `summary.md`.
const SUMMARY_METRICS: [&str; 6] = [
    "max_tilt_deg",
    "time_to_move_s",
    "structure_displacement_m",
    "door_angle_deg",
    "tracking_rms_m",
    "theorem1_deviation_m",
];

fn write_outputs(
    out: &Path,
    table: &RunsTable,
    meta: &SweepMeta,
    whole: bool,
) -> Result<(), CliError> {
    let runs = out.join("runs.csv");
    table.write_csv(&runs).map_err(bad)?;
    let mp = out.join("sweep.json");
    let json = serde_json::to_string_pretty(meta).map_err(|e| io_error(&mp, e))?;
    std::fs::write(&mp, json + "\n").map_err(|e| io_error(&mp, e))?;
    if !whole {
        return Ok(());
    }
    let groups = summary::summarize(table, &meta.grid_axes).map_err(bad)?;
    let write = |name: &str, text: String| {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| io_error(&p, e))
    };
    write("summary.csv", summary::to_csv(&groups, &meta.grid_axes))?;
    // Show only metrics that some run has.
    let shown: Vec<&str> = SUMMARY_METRICS
        .iter()
        .copied()
        .filter(|m| groups.iter().any(|g| g.metric(m).is_some_and(|s| s.count > 0)))
        .collect();
    write(
        "summary.md",
        format!(
            "# Sweep `{}` ({} runs)\n\n{}",
            meta.name,
            table.rows.len(),
            summary::to_markdown(&groups, &meta.grid_axes, &shown)
        ),
    )?;
    success_figure(&groups, &meta.name, &out.join("success.png"), &out.join("success.svg"))
        .map_err(CliError::BadInput)?;
    if let Some(p) = &meta.plot {
        line_figure(&groups, meta, p, &out.join("plot.png"), &out.join("plot.svg"))
            .map_err(CliError::BadInput)?;
    }
    Ok(())
}
