//! Controller comparison (`uam compare`): every variant on the same scenario and seed, and the
//! table of their metrics (tracking error, peak tilt, time until the structure moves, structure
//! displacement or door angle, contact fraction, outcome, success).

use crate::metrics::{NominalLoop, RunMetrics, run_metrics};
use crate::spec::SuccessCriteria;
use rayon::prelude::*;
use uam_run::ControllerChoice;
use uam_run::error::LoadError;
use uam_run::runner::{self, RunResult};
use uam_run::scenario::Scenario;

/// One controller's run in a comparison.
#[derive(Debug, Clone)]
pub struct CompareRun {
    /// The controller (a variant or a registered one).
    pub controller: ControllerChoice,
    /// The run (log, outcome, summary).
    pub result: RunResult,
    /// Its metrics (with the Theorem-1 deviation).
    pub metrics: RunMetrics,
}

/// Runs `scenario` once per controller (same seed, in parallel, results in the given order).
/// Every controller's setup is validated before anything runs.
pub fn compare(
    scenario: &Scenario,
    controllers: &[ControllerChoice],
    success: &SuccessCriteria,
) -> Result<Vec<CompareRun>, LoadError> {
    let setups = controllers
        .iter()
        .map(|c| {
            let mut s = scenario.clone();
            c.apply(&mut s);
            runner::prepare(&s)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(setups
        .par_iter()
        .map(|setup| {
            let result = runner::run_setup(setup, &mut |_| {});
            // The Theorem-1 deviation from the paper's nominal loop: not for a user's controller.
            let h = &setup.controller.config.horizontal;
            let nominal = setup
                .scenario
                .custom_controller
                .is_none()
                .then_some(NominalLoop { kp_per_s2: h.kp_per_s2, kd_per_s: h.kd_per_s });
            let metrics = run_metrics(&result.log, &result.summary, success, nominal);
            CompareRun { controller: ControllerChoice::of(&setup.scenario), result, metrics }
        })
        .collect())
}

/// Columns of the comparison table (CSV names; the markdown adds units in the header).
pub const COLUMNS: [&str; 11] = [
    "controller",
    "outcome",
    "success",
    "tracking_rms_m",
    "lateral_rms_m",
    "max_tilt_deg",
    "time_to_move_s",
    "structure_displacement_m",
    "door_angle_deg",
    "contact_fraction",
    "theorem1_deviation_m",
];

fn cells(r: &CompareRun, digits: Option<usize>) -> Vec<String> {
    let m = &r.metrics;
    let f = |x: Option<f64>| match (x, digits) {
        (None, _) => String::new(),
        (Some(v), None) => format!("{v}"),
        (Some(v), Some(d)) => format!("{v:.d$}"),
    };
    vec![
        r.controller.as_str().to_string(),
        m.outcome.clone(),
        if m.success { "yes" } else { "no" }.to_string(),
        f(Some(m.tracking_rms_m)),
        f(m.lateral_rms_m),
        f(Some(m.max_tilt_deg)),
        f(m.time_to_move_s),
        f(m.structure_displacement_m),
        f(m.door_angle_deg),
        f(Some(m.contact_fraction)),
        f(m.theorem1_deviation_m),
    ]
}

/// The table as CSV (full precision).
pub fn to_csv(runs: &[CompareRun]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(COLUMNS);
    for r in runs {
        let _ = w.write_record(cells(r, None));
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The table as markdown (3 decimals; empty cells as `-`).
pub fn to_markdown(runs: &[CompareRun]) -> String {
    let mut s = format!("| {} |\n|{}\n", COLUMNS.join(" | "), "---|".repeat(COLUMNS.len()));
    for r in runs {
        let c: Vec<String> = cells(r, Some(3))
            .into_iter()
            .map(|x| if x.is_empty() { "-".into() } else { x })
            .collect();
        s.push_str(&format!("| {} |\n", c.join(" | ")));
    }
    s
}
