//! The run function of a sweep: set a run up from its plan, simulate it, score it.

use super::feasibility::setup_feasible;
use super::metrics::{NominalLoop, RunMetrics, run_metrics};
use super::space;
use super::spec::{RunPlan, SweepSpec};
use uam_run::runner;

/// Runs one planned run of a sweep and returns its metrics; an `Err` is a run that could not be
/// set up (it becomes a row with outcome `error: ...`). Deterministic: the same plan gives the same
/// metrics on any thread.
pub fn run_planned(spec: &SweepSpec, plan: &RunPlan) -> Result<RunMetrics, String> {
    let setup = planned_setup(spec, plan)?;
    let result = runner::run_setup(&setup, &mut |_| {});
    let h = &setup.controller.config.horizontal;
    let nominal =
        spec.theorem1.then_some(NominalLoop { kp_per_s2: h.kp_per_s2, kd_per_s: h.kd_per_s });
    let mut m = run_metrics(&result.log, &result.summary, &spec.success, nominal);
    m.feasible = setup_feasible(&setup);
    Ok(m)
}

/// The set-up of one planned run (its drawn values applied to the scenario, its controller and
/// noise seed): what [`run_planned`] simulates, and what `uam sweep --replay I` runs alone to
/// write that run's whole log.
pub fn planned_setup(spec: &SweepSpec, plan: &RunPlan) -> Result<runner::Setup, String> {
    let prepared = spec
        .space
        .prepare(&spec.assignments(plan), &plan.controller, plan.seed, "run")
        .map_err(|e| e.to_string())?;
    space::setup(&prepared)
}
