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
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;
use uam_run::sweep::shards::{merge_shards, read_shard_dir};
use uam_run::sweep::summary::{self, GroupSummary};
use uam_run::sweep::{RunsTable, Shard, SweepMeta, SweepSpec, execute, run_planned};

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
    if let Some(n) = a.slurm {
        return slurm(a, &spec, n);
    }
    if a.shards == Some(0) {
        return Err(bad("--shards: 0 (allowed: at least 1)"));
    }
    let (shard, source) = match a.shard.as_deref() {
        Some("auto") => {
            let found =
                cluster::shard_from_env(&|k| std::env::var(k).ok(), a.shards).map_err(bad)?;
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
    success_figure(&groups, &meta.name, &out.join("success.png"), &out.join("success.svg"))?;
    if let Some(p) = &meta.plot {
        line_figure(&groups, meta, p, &out.join("plot.png"), &out.join("plot.svg"))?;
    }
    Ok(())
}

/// Font family of the figures (the bundled DejaVu Sans).
pub const FONT_NAME: &str = "sans-serif";
const FONT_FAMILY: &str = FONT_NAME;
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font once (plotters looks fonts up by family name).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// A number for an axis label: 3 significant digits, no trailing zeros.
fn compact(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// A categorical colour.
pub fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 12] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 0),
        RGBColor(255, 187, 120),
    ];
    C[i % C.len()]
}

fn group_label(g: &GroupSummary) -> String {
    if g.grid.is_empty() {
        g.controller.clone()
    } else {
        format!("{} {}", g.grid.join(" "), g.controller)
    }
}

fn draw_success<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    title: &str,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = groups.len().max(1) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{title}: success rate"), (FONT_FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((0..(n - 1).max(1)).into_segmented(), 0.0..105.0)
        .map_err(|x| e(&x))?;
    let labels: Vec<String> = groups.iter().map(group_label).collect();
    let small = groups.len() > 12;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1))
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc("success [%]")
        .label_style((FONT_FAMILY, if small { 9 } else { 14 }))
        .draw()
        .map_err(|x| e(&x))?;
    let ctrls: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for g in groups {
            if !v.contains(&g.controller.as_str()) {
                v.push(&g.controller);
            }
        }
        v
    };
    chart
        .draw_series(groups.iter().enumerate().map(|(i, g)| {
            let c = palette(ctrls.iter().position(|x| *x == g.controller).unwrap_or(0));
            let mut bar = Rectangle::new(
                [
                    (SegmentValue::Exact(i as u32), 0.0),
                    (SegmentValue::Exact(i as u32 + 1), 100.0 * g.success_rate()),
                ],
                c.filled(),
            );
            bar.set_margin(0, 0, 6, 6);
            bar
        }))
        .map_err(|x| e(&x))?;
    if !small {
        let font = (FONT_FAMILY, 14).into_font().into_text_style(root).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Bottom,
            ),
        );
        chart
            .draw_series(groups.iter().enumerate().map(|(i, g)| {
                Text::new(
                    format!("{:.1} %", 100.0 * g.success_rate()),
                    (SegmentValue::CenterOf(i as u32), 100.0 * g.success_rate() + 1.0),
                    font.clone(),
                )
            }))
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

fn success_figure(
    groups: &[GroupSummary],
    title: &str,
    png: &Path,
    svg: &Path,
) -> Result<(), CliError> {
    register_font();
    let w = (160 + 40 * groups.len() as u32).clamp(500, 2400);
    {
        let root = BitMapBackend::new(png, (w, 600)).into_drawing_area();
        draw_success(&root, groups, title).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, (w, 600)).into_drawing_area();
    draw_success(&root, groups, title).map_err(|e| io_error(svg, e))?;
    root.present().map_err(|e| io_error(svg, e))
}

/// One line per (other grid labels, controller): the median of `y` against the x axis's values,
/// with the 25-75 % band as error bars.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    meta: &SweepMeta,
    p: &uam_run::sweep::spec::PlotSpec,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let xi = meta.grid_axes.iter().position(|a| *a == p.x).ok_or("plot.x is not a grid axis")?;
    type Line = (String, Vec<(f64, f64, f64, f64)>);
    let mut lines: Vec<Line> = Vec::new();
    for g in groups {
        let Ok(x) = g.grid[xi].parse::<f64>() else { continue };
        let Some(st) = g.metric(&p.y) else { continue };
        let (Some(lo), Some(mid), Some(hi)) = (st.quantiles[1], st.quantiles[2], st.quantiles[3])
        else {
            continue;
        };
        let mut others: Vec<String> =
            g.grid.iter().enumerate().filter(|(i, _)| *i != xi).map(|(_, s)| s.clone()).collect();
        others.push(g.controller.clone());
        let name = others.join(" ");
        match lines.iter_mut().find(|(n, _)| *n == name) {
            Some((_, pts)) => pts.push((x, mid, lo, hi)),
            None => lines.push((name, vec![(x, mid, lo, hi)])),
        }
    }
    lines.sort_by(|a, b| a.0.cmp(&b.0));
    let pts = lines.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, _, lo, hi) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(lo);
        y1 = y1.max(hi);
    }
    if !x0.is_finite() {
        return Err(format!("no numeric grid values of {} with {}", p.x, p.y));
    }
    if p.log_y {
        y0 = y0.max(1e-6);
    }
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 * 0.5, x0 * 1.5 + 1e-9) };
    let (y0, y1) = if y1 > y0 { (y0, y1) } else { (y0 - 1.0, y0 + 1.0) };
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let caption = format!("{}: median {} (bars 25-75 %)", meta.name, p.y);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&p.x)
                .y_desc(&p.y)
                .x_label_formatter(&|v| compact(*v))
                .y_label_formatter(&|v| compact(*v))
                .label_style((FONT_FAMILY, 14))
                .draw()
                .map_err(|x| e(&x))?;
            for (k, (name, pts)) in lines.iter().enumerate() {
                let c = palette(k);
                chart
                    .draw_series(LineSeries::new(pts.iter().map(|q| (q.0, q.1)), c.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                chart
                    .draw_series(
                        pts.iter().map(|q| {
                            PathElement::new(vec![(q.0, q.2), (q.0, q.3)], c.stroke_width(1))
                        }),
                    )
                    .map_err(|x| e(&x))?;
                chart
                    .draw_series(pts.iter().map(|q| Circle::new((q.0, q.1), 3, c.filled())))
                    .map_err(|x| e(&x))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FONT_FAMILY, 13))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }};
    }
    let mut b = ChartBuilder::on(root);
    b.caption(caption, (FONT_FAMILY, 20)).margin(12).x_label_area_size(45).y_label_area_size(70);
    match (p.log_x, p.log_y) {
        (true, true) => body!(
            b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()).map_err(|x| e(&x))?
        ),
        (true, false) => {
            body!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(|x| e(&x))?)
        }
        (false, true) => {
            body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|x| e(&x))?)
        }
        (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|x| e(&x))?),
    }
    Ok(())
}

fn line_figure(
    groups: &[GroupSummary],
    meta: &SweepMeta,
    p: &uam_run::sweep::spec::PlotSpec,
    png: &Path,
    svg: &Path,
) -> Result<(), CliError> {
    register_font();
    {
        let root = BitMapBackend::new(png, (1000, 650)).into_drawing_area();
        draw_lines(&root, groups, meta, p).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, (1000, 650)).into_drawing_area();
    draw_lines(&root, groups, meta, p).map_err(|e| io_error(svg, e))?;
    root.present().map_err(|e| io_error(svg, e))
}
