//! `uam sweep SWEEP.toml [--out DIR] [--shard K/N] [--jobs J]` and
//! `uam sweep merge --out DIR SHARD_DIR...`.
//!
//! A sweep writes `runs.csv` (one row per run, sorted by run index), `sweep.json` (what the folder
//! holds), and for a whole sweep (or a merge) `summary.csv`, `summary.md` and the figures
//! `success.png/.svg` and, if the sweep file asks for one, `plot.png/.svg`. A shard writes only
//! `runs.csv` and `sweep.json`; `merge` checks that the shards are of one sweep and complete, and
//! writes what the unsharded sweep would have written, row for row.

use crate::error::{CliError, io_error};
use crate::plot::{line_figure, success_figure};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use uam_run::sweep::summary;
use uam_run::sweep::{RunsTable, Shard, SweepMeta, SweepSpec, execute, run_planned};

/// Arguments of `uam sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// Sweep file.
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output folder (default `out/sweeps/<sweep name>`, with `-shard-K-of-N` for a shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only the runs i with i % N == K - 1 (1 <= K <= N).
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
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
pub fn run(a: &SweepArgs) -> Result<(), CliError> {
    if let Some(SweepSub::Merge { out, shards }) = &a.merge {
        return merge(out, shards);
    }
    let Some(file) = &a.sweep else { return Err(bad("sweep: a sweep file is needed")) };
    let spec = SweepSpec::from_file(file)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)
            .map_err(|e| bad(format!("{}: {} (allowed: {})", e.field, e.problem, e.allowed)))?,
        None => Shard::ALL,
    };
    if a.jobs == Some(0) {
        return Err(bad("--jobs: 0 (allowed: at least 1)"));
    }
    let out = a.out.clone().unwrap_or_else(|| {
        let name = if shard.n > 1 {
            format!("{}-shard-{}-of-{}", spec.name, shard.k, shard.n)
        } else {
            spec.name.clone()
        };
        PathBuf::from("out/sweeps").join(name)
    });
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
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
    let meta = SweepMeta::of(&spec, shard);
    write_outputs(&out, &table, &meta, shard.n == 1)?;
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

fn read_meta(dir: &Path) -> Result<SweepMeta, CliError> {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        bad(format!(
            "{}: (file): cannot read: {e} (allowed: the output folder of `uam sweep`)",
            p.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| bad(format!("{}: (file): {e}", p.display())))
}

/// Runs `uam sweep merge`.
fn merge(out: &Path, shards: &[PathBuf]) -> Result<(), CliError> {
    let mut metas = Vec::new();
    let mut tables = Vec::new();
    for d in shards {
        metas.push(read_meta(d)?);
        tables.push(RunsTable::read_csv(&d.join("runs.csv")).map_err(bad)?);
    }
    let first = metas[0].clone();
    if let Some((d, _)) = shards.iter().zip(&metas).find(|(_, m)| !m.same_sweep(&first)) {
        return Err(bad(format!(
            "{}: not a shard of the sweep `{}` of {}",
            d.display(),
            first.name,
            shards[0].display()
        )));
    }
    let merged = RunsTable::merge(&tables, Some(first.total_runs)).map_err(bad)?;
    std::fs::create_dir_all(out).map_err(|e| io_error(out, e))?;
    let meta = SweepMeta { shard: Shard::ALL.to_string(), ..first };
    write_outputs(out, &merged, &meta, true)?;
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
    success_figure(&groups, &meta.name, &out.join("success.png"), &out.join("success.svg"))?;
    if let Some(p) = &meta.plot {
        line_figure(&groups, meta, p, &out.join("plot.png"), &out.join("plot.svg"))?;
    }
    Ok(())
}
