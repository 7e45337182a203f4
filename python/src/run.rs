//! `uam.run`: one run as `uam run` does it, through the runner's library API.

use crate::ScenarioError;
use crate::convert::{load_error, log_to_dict};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use uam_run::runner::{self, Setup};
use uam_run::scenario::parse_controller;
use uam_run::{ControllerName, Scenario};
use uam_sweep::path::Mode;
use uam_sweep::space::{ParamSpace, setup as sweep_setup};
use uam_sweep::spec::Target;

/// What a run is built from: the scenario file, the paper's controller variant (if overriding
/// the scenario's), the seed, dotted-path overrides, the duration.
pub struct RunSpec<'a> {
    pub scenario: &'a Path,
    pub controller: Option<&'a str>,
    pub seed: Option<u64>,
    pub overrides: &'a [(String, toml::Value)],
    pub duration_s: Option<f64>,
}

fn bad(msg: String) -> PyErr {
    ScenarioError::new_err(msg)
}

/// The runner's setup for `spec`. Without overrides it is built exactly as `uam run` builds it
/// (the file, then `--controller`, `--seed`, `--duration-s`); with overrides, through the sweeps'
/// parameter space (`uam_sweep::space`): every path a sweep file may name (`structure.mass_kg`,
/// `controller.dob.eps_u_s`, `sensors.mocap.latency_s`, `robot.base.mass_kg`,
/// `plant.structure.mu_static`), unknown paths named with the nearest valid keys.
pub fn load_setup(spec: &RunSpec<'_>) -> PyResult<Setup> {
    let controller: Option<ControllerName> = spec
        .controller
        .map(|c| parse_controller(c, "controller").map_err(|e| bad(e.to_string())))
        .transpose()?;
    if let Some(d) = spec.duration_s
        && !(d.is_finite() && d > 0.0 && d <= 3600.0)
    {
        return Err(bad(format!(
            "duration_s: got {d} (allowed: a number of seconds in (0, 3600])"
        )));
    }
    let mut scenario = Scenario::from_file(spec.scenario).map_err(|e| load_error(&e))?;
    if spec.overrides.is_empty() {
        if let Some(c) = controller {
            scenario.controller = c;
        }
        if let Some(s) = spec.seed {
            scenario.seed = s;
        }
        if let Some(d) = spec.duration_s {
            scenario.duration_s = d;
        }
        return runner::prepare(&scenario).map_err(|e| load_error(&e));
    }
    let space = ParamSpace::load(spec.scenario).map_err(|e| load_error(&e))?;
    let assignments: Vec<(Target, toml::Value)> = spec
        .overrides
        .iter()
        .map(|(k, v)| (Target { paths: vec![k.clone()], mode: Mode::Set }, v.clone()))
        .collect();
    let prepared = space
        .prepare(
            &assignments,
            &uam_run::ControllerChoice::Builtin(controller.unwrap_or(scenario.controller)),
            spec.seed.unwrap_or(scenario.seed),
            "overrides",
        )
        .map_err(|e| bad(format!("{}: {e}", spec.scenario.display())))?;
    let mut setup =
        sweep_setup(&prepared).map_err(|e| bad(format!("{}: {e}", spec.scenario.display())))?;
    if let Some(d) = spec.duration_s {
        setup.scenario.duration_s = d;
        setup.n_steps = (d / setup.scenario.timing.physics_dt_s).round() as u64;
    }
    Ok(setup)
}

/// Runs a scenario with one of the paper's controller variants; returns `(summary JSON text,
/// {column: ndarray})`. The GIL is released while the run steps.
#[pyfunction]
#[pyo3(signature = (scenario, controller=None, seed=None, overrides=None, duration_s=None))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    controller: Option<String>,
    seed: Option<u64>,
    overrides: Option<&Bound<'py, PyDict>>,
    duration_s: Option<f64>,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let ov = crate::convert::overrides(overrides)?;
    let setup = load_setup(&RunSpec {
        scenario: &scenario,
        controller: controller.as_deref(),
        seed,
        overrides: &ov,
        duration_s,
    })?;
    let result = py.detach(|| runner::run_setup(&setup, &mut |_| {}));
    summary_and_log(py, &result)
}

/// The summary as JSON text (the `summary.json` the CLI writes) and the log as arrays.
pub fn summary_and_log<'py>(
    py: Python<'py>,
    result: &runner::RunResult,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let json = serde_json::to_string(&result.summary)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok((json, log_to_dict(py, &result.log)?))
}

/// The column names of `log.csv`, in order.
#[pyfunction]
pub fn log_columns() -> Vec<String> {
    uam_run::log::column_names()
}

/// The names of the paper's controller variants (`dob`, `dob-paper`, `pd`, ...).
#[pyfunction]
pub fn controller_names() -> Vec<String> {
    ControllerName::ALL.iter().map(|c| c.as_str().to_string()).collect()
}
