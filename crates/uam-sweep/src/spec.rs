//! The sweep file (`scenarios/sweeps/*.toml`) and its validation into a [`SweepSpec`]: which
//! scenario, which controllers, which parameters are drawn from which distribution, which are
//! stepped over a grid, and what counts as a success.
//!
//! ```toml
//! name = "cart-robustness"
//! scenario = "../cart-42kg.toml"     # relative to this file
//! seed = 2021                         # the sweep's seed: every run's draws derive from it
//! samples = 500                       # random draws per grid point, each run by every controller
//! controllers = ["pd", "pid", "dob-f", "dob"]
//! theorem1 = false                    # also score the deviation from the nominal closed loop (7)
//!
//! [[set]]                             # fixed for every run
//! path = "duration_s"
//! value = 10.0
//!
//! [[param]]                           # drawn per sample
//! path = "structure.mass_kg"          # or paths = [...] (all get the same draw)
//! kind = "uniform"                    # uniform | log_uniform | normal | list
//! low = 20.0
//! high = 60.0
//!
//! [[param]]
//! path = "robot.base.mass_kg"
//! mode = "scale"                      # set (default) | scale | offset
//! kind = "uniform"
//! low = 0.8
//! high = 1.2
//!
//! [[grid]]                            # stepped: every grid point runs all samples
//! path = "controller_config.dob.eps_u_s"
//! values = [0.05, 0.1, 0.2]
//! ```
//!
//! Run indices: `i = (grid_point * n_controllers + controller) * samples + sample`. The draws of a
//! sample depend on (sweep seed, sample index) only, so every controller and every grid point meets
//! the same uncertainties and noise seed (a paired comparison), and any `--jobs` or `--shard` gives
//! the same rows.

use super::dist::{Distribution, DistributionFile, SampleRng};
use super::path::Mode;
use super::space::ParamSpace;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Value;
use uam_run::error::{FieldError, LoadError, field_error_from_toml};
use uam_run::{ControllerChoice, ControllerRegistry};

/// The controller names, for errors: [`uam_control::Variant::NAMES`] (built from `Variant::ALL`).
pub const CONTROLLERS: &str = uam_control::Variant::NAMES;

/// A `[[set]]` entry: a fixed value for every run.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    path: String,
    value: Value,
}

/// A `[[param]]` entry: a path (or several sharing the draw), a mode and a distribution.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamFile {
    path: Option<String>,
    paths: Option<Vec<String>>,
    #[serde(default)]
    mode: Mode,
    kind: super::dist::DistKind,
    low: Option<f64>,
    high: Option<f64>,
    mean: Option<f64>,
    std: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
    values: Option<Vec<Value>>,
}

/// A `[[grid]]` entry: `path` + `values`, or `paths` + `values` whose items are arrays with one
/// value per path; optional `labels` name the points in tables and figures.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    path: Option<String>,
    paths: Option<Vec<String>>,
    #[serde(default)]
    mode: Mode,
    values: Vec<Value>,
    labels: Option<Vec<String>>,
    name: Option<String>,
}

/// What counts as a successful run (all must hold).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuccessCriteria {
    /// The cart must have moved at least this far \[m\].
    pub min_displacement_m: f64,
    /// The door must have opened at least this far \[deg\].
    pub min_door_angle_deg: f64,
    /// The tilt must have stayed below this \[deg\] (the paper: under 50 deg).
    pub max_tilt_deg: f64,
    /// Fraction of the pushing phase in contact, at least.
    pub min_contact_fraction: f64,
}

impl Default for SuccessCriteria {
    fn default() -> Self {
        Self {
            min_displacement_m: 0.3,
            min_door_angle_deg: 15.0,
            max_tilt_deg: 50.0,
            min_contact_fraction: 0.8,
        }
    }
}

/// What the figure of a sweep plots: a metric's median against a grid axis (one line per other
/// grid point and controller).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// Name of the grid axis on the x axis (its `name`, else its first path).
    pub x: String,
    /// Metric column of `runs.csv`.
    pub y: String,
    /// Logarithmic x axis.
    #[serde(default)]
    pub log_x: bool,
    /// Logarithmic y axis.
    #[serde(default)]
    pub log_y: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: Option<String>,
    scenario: PathBuf,
    seed: u64,
    samples: u64,
    controllers: Option<Vec<String>>,
    #[serde(default)]
    theorem1: bool,
    #[serde(default)]
    set: Vec<SetFile>,
    #[serde(default)]
    param: Vec<ParamFile>,
    #[serde(default)]
    grid: Vec<GridFile>,
    #[serde(default)]
    success: SuccessCriteria,
    plot: Option<PlotSpec>,
}

/// A value put at one or more paths with a mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Parameter paths (all receive the same value).
    pub paths: Vec<String>,
    /// How the value acts.
    pub mode: Mode,
}

impl Target {
    /// Column name in `runs.csv`: the first path, with `:scale`/`:offset` for those modes.
    pub fn column(&self) -> String {
        match self.mode {
            Mode::Set => self.paths[0].clone(),
            m => format!("{}:{}", self.paths[0], m.as_str()),
        }
    }
}

/// A validated random parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Where it goes.
    pub target: Target,
    /// What it is drawn from.
    pub dist: Distribution,
}

/// A validated grid axis.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// Name (column in `runs.csv`).
    pub name: String,
    /// One target per path (values are per path).
    pub targets: Vec<Target>,
    /// `points[k][p]`: the value of path `p` at point `k`.
    pub points: Vec<Vec<Value>>,
    /// Label of each point.
    pub labels: Vec<String>,
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The sweep file.
    pub file: PathBuf,
    /// Name (default: the file stem).
    pub name: String,
    /// The sweep's seed.
    pub seed: u64,
    /// Random draws per grid point.
    pub samples: u64,
    /// Controllers, each run on every draw (built-in variants or registered controllers).
    pub controllers: Vec<ControllerChoice>,
    /// Whether the Theorem-1 deviation is scored.
    pub theorem1: bool,
    /// Fixed values.
    pub fixed: Vec<(Target, Value)>,
    /// Random parameters, in file order.
    pub params: Vec<Param>,
    /// Grid axes, in file order (the first varies slowest).
    pub grid: Vec<GridAxis>,
    /// Success criteria.
    pub success: SuccessCriteria,
    /// Figure.
    pub plot: Option<PlotSpec>,
    /// The scenario and robot trees the runs start from.
    pub space: ParamSpace,
}

/// One run of a sweep: everything needed to set it up, derived from its index alone.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// Index in the whole sweep.
    pub run_index: u64,
    /// Grid point.
    pub grid_index: u64,
    /// Random draw.
    pub sample_index: u64,
    /// Controller.
    pub controller: ControllerChoice,
    /// Seed of the run's noise streams.
    pub seed: u64,
    /// Grid labels, one per axis.
    pub grid_labels: Vec<String>,
    /// Drawn values, one per parameter.
    pub values: Vec<Value>,
}

/// A deterministic slice of a sweep: run indices `i` with `i % n == k - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(s: &str) -> Result<Shard, FieldError> {
        let bad = || {
            FieldError::new(
                "--shard",
                format!("\"{s}\" is not a shard"),
                "K/N with 1 <= K <= N, e.g. 3/8",
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether run `i` belongs to this shard.
    pub fn contains(&self, i: u64) -> bool {
        i % self.n == self.k - 1
    }

    /// The run indices of this shard among `total`, in order.
    pub fn indices(&self, total: u64) -> Vec<u64> {
        (self.k - 1..total).step_by(self.n as usize).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// The first non-finite float in `v` (looking into arrays and tables), if any.
fn non_finite(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) if !x.is_finite() => Some(*x),
        Value::Array(a) => a.iter().find_map(non_finite),
        Value::Table(t) => t.values().find_map(non_finite),
        _ => None,
    }
}

fn paths_of(
    path: &Option<String>,
    paths: &Option<Vec<String>>,
    field: &str,
) -> Result<Vec<String>, FieldError> {
    match (path, paths) {
        (Some(p), None) => Ok(vec![p.clone()]),
        (None, Some(ps)) if !ps.is_empty() => Ok(ps.clone()),
        _ => Err(FieldError::new(
            format!("{field}.path"),
            "needs exactly one of path or paths (non-empty)",
            "path = \"structure.mass_kg\" or paths = [\"a\", \"b\"]",
        )),
    }
}

/// Representative values of a distribution, tried on the scenario when the sweep is loaded.
fn probes(d: &Distribution) -> Vec<Value> {
    match d {
        Distribution::Uniform { low, high } | Distribution::LogUniform { low, high } => {
            vec![Value::Float(*low), Value::Float(*high)]
        }
        Distribution::Normal { mean, .. } => vec![Value::Float(*mean)],
        Distribution::List { values } => values.clone(),
    }
}

impl SweepSpec {
    /// Reads and validates a sweep file: every path must name a parameter of the scenario (or of its
    /// robot), every distribution must be possible, and the scenario must stay valid at the edges of
    /// every distribution. Collects every problem.
    pub fn from_file(path: &Path) -> Result<SweepSpec, LoadError> {
        Self::from_file_with(path, &ControllerRegistry::builtins())
    }

    /// [`SweepSpec::from_file`], its `controllers` named in `registry` (the built-in variants and
    /// a user's registered controllers).
    pub fn from_file_with(
        path: &Path,
        registry: &ControllerRegistry,
    ) -> Result<SweepSpec, LoadError> {
        let src = LoadError::read_toml_text(path)?;
        Self::from_str_at_with(&src, path, registry)
    }

    /// Parses and validates sweep text as if read from `path` (the scenario is resolved against it).
    pub fn from_str_at(src: &str, path: &Path) -> Result<SweepSpec, LoadError> {
        Self::from_str_at_with(src, path, &ControllerRegistry::builtins())
    }

    /// [`SweepSpec::from_str_at`] with the controllers named in `registry`.
    pub fn from_str_at_with(
        src: &str,
        path: &Path,
        registry: &ControllerRegistry,
    ) -> Result<SweepSpec, LoadError> {
        let f: SweepFile = toml::from_str(src)
            .map_err(|e| LoadError::one(path, field_error_from_toml(src, &e)))?;
        let scenario_path = path.parent().unwrap_or(Path::new(".")).join(&f.scenario);
        let space = ParamSpace::load(&scenario_path).map_err(|mut e| {
            // Problems in the scenario itself are reported against it; a missing file against us.
            if e.file == scenario_path && e.errors.iter().any(|x| x.field == "(file)") {
                e.file = path.to_path_buf();
                for x in &mut e.errors {
                    x.field = "scenario".into();
                }
            }
            e
        })?;
        let mut errs = Vec::new();
        if f.samples == 0 || f.samples > 1_000_000 {
            errs.push(FieldError::new("samples", format!("got {}", f.samples), "1 to 1000000"));
        }
        let controllers = match &f.controllers {
            None => vec![space.base_choice()],
            Some(v) if v.is_empty() => {
                errs.push(FieldError::new("controllers", "empty list", registry.names()));
                vec![]
            }
            Some(v) => v
                .iter()
                .filter_map(|s| match registry.lookup(s) {
                    Some(c) => Some(c),
                    None => {
                        errs.push(FieldError::new(
                            "controllers",
                            format!("unknown controller \"{s}\""),
                            registry.names(),
                        ));
                        None
                    }
                })
                .collect(),
        };
        let mut fixed = Vec::new();
        for (i, s) in f.set.iter().enumerate() {
            let field = format!("set[{i}].path");
            let t = Target { paths: vec![s.path.clone()], mode: Mode::Set };
            if let Some(x) = non_finite(&s.value) {
                errs.push(FieldError::new(
                    format!("set[{i}].value"),
                    format!("{x} is not finite"),
                    "finite numbers",
                ));
                continue;
            }
            match space.probe(&t, &s.value, &field) {
                Ok(()) => fixed.push((t, s.value.clone())),
                Err(e) => errs.push(e),
            }
        }
        let mut params = Vec::new();
        for (i, p) in f.param.iter().enumerate() {
            let field = format!("param[{i}]");
            let r = (|| {
                let paths = paths_of(&p.path, &p.paths, &field)?;
                let mode = p.mode;
                let dist = DistributionFile {
                    kind: p.kind,
                    low: p.low,
                    high: p.high,
                    mean: p.mean,
                    std: p.std,
                    min: p.min,
                    max: p.max,
                    values: p.values.clone(),
                }
                .validate(&field)?;
                let target = Target { paths, mode };
                for v in probes(&dist) {
                    space.probe(&target, &v, &format!("{field}.path"))?;
                }
                Ok(Param { target, dist })
            })();
            match r {
                Ok(p) => params.push(p),
                Err(e) => errs.push(e),
            }
        }
        let mut grid = Vec::new();
        for (i, g) in f.grid.iter().enumerate() {
            let field = format!("grid[{i}]");
            let r = (|| {
                let paths = paths_of(&g.path, &g.paths, &field)?;
                let mode = g.mode;
                if g.values.is_empty() {
                    return Err(FieldError::new(
                        format!("{field}.values"),
                        "no grid points",
                        "a non-empty array",
                    ));
                }
                let several = g.paths.is_some();
                let mut points = Vec::new();
                for (k, v) in g.values.iter().enumerate() {
                    if let Some(x) = non_finite(v) {
                        return Err(FieldError::new(
                            format!("{field}.values[{k}]"),
                            format!("{x} is not finite"),
                            "finite numbers",
                        ));
                    }
                    let point = if several {
                        match v.as_array() {
                            Some(a) if a.len() == paths.len() => a.clone(),
                            _ => {
                                return Err(FieldError::new(
                                    format!("{field}.values[{k}]"),
                                    "with paths = [...], each value must be an array with one value per path",
                                    format!("arrays of {} values", paths.len()),
                                ));
                            }
                        }
                    } else {
                        vec![v.clone()]
                    };
                    points.push(point);
                }
                let targets: Vec<Target> =
                    paths.iter().map(|p| Target { paths: vec![p.clone()], mode }).collect();
                for point in &points {
                    for (t, v) in targets.iter().zip(point) {
                        space.probe(t, v, &format!("{field}.path"))?;
                    }
                }
                let labels = match &g.labels {
                    Some(l) if l.len() == points.len() => l.clone(),
                    Some(_) => {
                        return Err(FieldError::new(
                            format!("{field}.labels"),
                            "not one label per value",
                            format!("{} labels", points.len()),
                        ));
                    }
                    None => points
                        .iter()
                        .map(|p| p.iter().map(value_text).collect::<Vec<_>>().join("+"))
                        .collect(),
                };
                let name = g.name.clone().unwrap_or_else(|| targets[0].column());
                Ok(GridAxis { name, targets, points, labels })
            })();
            match r {
                Ok(a) => grid.push(a),
                Err(e) => errs.push(e),
            }
        }
        if let Some(p) = &f.plot {
            if !grid.iter().any(|a| a.name == p.x) {
                errs.push(FieldError::new(
                    "plot.x",
                    format!("\"{}\" is not a grid axis", p.x),
                    grid.iter().map(|a| a.name.clone()).collect::<Vec<_>>().join(", "),
                ));
            }
            if !super::table::METRIC_COLUMNS.contains(&p.y.as_str()) {
                errs.push(FieldError::new(
                    "plot.y",
                    format!("\"{}\" is not a metric", p.y),
                    super::table::METRIC_COLUMNS.join(", "),
                ));
            }
        }
        if !errs.is_empty() {
            return Err(LoadError { file: path.to_path_buf(), errors: errs });
        }
        let name = f.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into())
        });
        Ok(SweepSpec {
            file: path.to_path_buf(),
            name,
            seed: f.seed,
            samples: f.samples,
            controllers,
            theorem1: f.theorem1,
            fixed,
            params,
            grid,
            success: f.success,
            plot: f.plot,
            space,
        })
    }

    /// Number of grid points (1 without a grid).
    pub fn grid_points(&self) -> u64 {
        self.grid.iter().map(|a| a.points.len() as u64).product()
    }

    /// Number of runs of the whole sweep.
    pub fn total_runs(&self) -> u64 {
        self.grid_points() * self.controllers.len() as u64 * self.samples
    }

    /// The grid point's index along each axis (the first axis varies slowest).
    pub fn grid_coords(&self, grid_index: u64) -> Vec<usize> {
        let mut rem = grid_index;
        let mut coords = vec![0; self.grid.len()];
        for (a, axis) in self.grid.iter().enumerate().rev() {
            let n = axis.points.len() as u64;
            coords[a] = (rem % n) as usize;
            rem /= n;
        }
        coords
    }

    /// The plan of run `i` (`i < total_runs()`), from the index and the sweep seed alone.
    pub fn plan(&self, i: u64) -> RunPlan {
        let s = self.samples;
        let c = self.controllers.len() as u64;
        let sample_index = i % s;
        let controller = self.controllers[((i / s) % c) as usize].clone();
        let grid_index = i / (s * c);
        let mut rng = SampleRng::new(self.seed, sample_index);
        let seed = rng.next_u64() >> 1; // fits TOML's signed integers
        let values = self.params.iter().map(|p| p.dist.sample(&mut rng)).collect();
        let grid_labels = self
            .grid_coords(grid_index)
            .iter()
            .zip(&self.grid)
            .map(|(k, a)| a.labels[*k].clone())
            .collect();
        RunPlan { run_index: i, grid_index, sample_index, controller, seed, grid_labels, values }
    }

    /// Every assignment of a run, in the order applied: fixed values, grid values, drawn values.
    pub fn assignments(&self, plan: &RunPlan) -> Vec<(Target, Value)> {
        let mut out = self.fixed.clone();
        for (k, axis) in self.grid_coords(plan.grid_index).into_iter().zip(&self.grid) {
            for (t, v) in axis.targets.iter().zip(&axis.points[k]) {
                out.push((t.clone(), v.clone()));
            }
        }
        for (p, v) in self.params.iter().zip(&plan.values) {
            out.push((p.target.clone(), v.clone()));
        }
        out
    }
}

/// A value as written in `runs.csv` (numbers in Rust's shortest round-trip form).
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Float(x) => format!("{x}"),
        Value::Integer(i) => format!("{i}"),
        Value::Boolean(b) => format!("{b}"),
        other => other.to_string(),
    }
}
/// One note per sweep path spelled with the `controller.` shorthand (`controller.dob.eps_u_s`):
/// the scenario file's section is `[controller_config]`, and that is the name the docs use.
pub fn sweep_path_notes(text: &str) -> Vec<String> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else { return Vec::new() };
    let mut out = Vec::new();
    for section in ["param", "grid", "set"] {
        let Some(entries) = table.get(section).and_then(|v| v.as_array()) else { continue };
        for (i, e) in entries.iter().enumerate() {
            let paths = e
                .get("path")
                .into_iter()
                .chain(e.get("paths").and_then(|p| p.as_array()).into_iter().flatten());
            for p in paths.filter_map(|p| p.as_str()) {
                if let Some(rest) = p.strip_prefix("controller.") {
                    out.push(format!(
                        "{section}[{i}]: path \"{p}\" is read as \"controller_config.{rest}\" \
                         (write it so: the scenario's section is [controller_config])"
                    ));
                }
            }
        }
    }
    out
}
