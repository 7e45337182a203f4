//! The per-run numbers that `uam compare` tables and `uam sweep` rows report, from a run's log and
//! summary: tracking error, peak tilt, time until the structure moves, displacement, contact
//! fraction, outcome and success, and (optionally) the Theorem-1 deviation.

use super::spec::SuccessCriteria;
use super::theorem1::{self, Tick};
use serde::Serialize;
use uam_run::log::{PHASE_PUSH, RunLog};
use uam_run::metrics::{MOVING_SPEED_M_S, Summary};

/// The numbers of one run. Angles in degrees (an edge of the program).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// `"completed"` or the reason the run ended early.
    pub outcome: String,
    /// Whether the run met the success criteria.
    pub success: bool,
    /// RMS over the run of the horizontal end-effector error `|p_e,r - p_e|` \[m\] (while pushing it
    /// includes the penetration of the reference into the surface, by design of Algorithm 1).
    pub tracking_rms_m: f64,
    /// RMS while pushing of the end-effector error along the contact surface (sideways slip) \[m\].
    pub lateral_rms_m: Option<f64>,
    /// Largest tilt \[deg\].
    pub max_tilt_deg: f64,
    /// Largest pitch \[deg\].
    pub peak_pitch_deg: f64,
    /// From first contact until the structure first moves faster than `v_rest` \[s\].
    pub time_to_move_s: Option<f64>,
    /// Cart displacement at the end \[m\].
    pub structure_displacement_m: Option<f64>,
    /// Door angle at the end \[deg\].
    pub door_angle_deg: Option<f64>,
    /// Fraction of the pushing phase in contact.
    pub contact_fraction: f64,
    /// Largest contact force \[N\].
    pub max_contact_force_n: f64,
    /// `sup_t |q_u - q_u_bar|` against the nominal closed loop (7) \[m\], when asked for and the run
    /// went the full duration.
    pub theorem1_deviation_m: Option<f64>,
    /// Simulated time reached \[s\].
    pub sim_time_s: f64,
    /// Largest distance of the pad from the push target after first contact \[m\]; none before.
    pub max_pad_distance_m: Option<f64>,
    /// Whether the push can move the drawn structure at all (break-away force below the vehicle's
    /// horizontal authority at the tilt its controller lets it reach while pushing, within the
    /// rotors' thrust, [`super::feasibility`]); none for a wall or when not computed.
    pub feasible: Option<bool>,
}

/// Names of the metric columns, in the order of [`RunMetrics::numbers`].
pub const METRIC_COLUMNS: [&str; 14] = [
    "tracking_rms_m",
    "lateral_rms_m",
    "max_tilt_deg",
    "peak_pitch_deg",
    "time_to_move_s",
    "structure_displacement_m",
    "door_angle_deg",
    "contact_fraction",
    "max_contact_force_n",
    "theorem1_deviation_m",
    "sim_time_s",
    "success",
    "max_pad_distance_m",
    "feasible",
];

impl RunMetrics {
    /// The metrics in the order of [`METRIC_COLUMNS`] (`success` and `feasible` as 0 or 1).
    pub fn numbers(&self) -> [Option<f64>; 14] {
        [
            Some(self.tracking_rms_m),
            self.lateral_rms_m,
            Some(self.max_tilt_deg),
            Some(self.peak_pitch_deg),
            self.time_to_move_s,
            self.structure_displacement_m,
            self.door_angle_deg,
            Some(self.contact_fraction),
            Some(self.max_contact_force_n),
            self.theorem1_deviation_m,
            Some(self.sim_time_s),
            Some(if self.success { 1.0 } else { 0.0 }),
            self.max_pad_distance_m,
            self.feasible.map(|f| if f { 1.0 } else { 0.0 }),
        ]
    }
}

/// Horizontal PD gains of the outer loop, for the nominal closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalLoop {
    /// `K_p` [1/s^2].
    pub kp_per_s2: f64,
    /// `K_d` [1/s].
    pub kd_per_s: f64,
}

/// Farthest the pad may have been from the push target after first contact in a successful run \[m\].
pub const MAX_PAD_DISTANCE_SUCCESS_M: f64 = 0.5;

/// Whether a run succeeded: it went the full duration, the tilt stayed below the limit, contact
/// was kept, the pad never went more than 0.5 m from the push target after first contact (no run
/// that left the surface counts), and the structure moved (cart displacement or door angle;
/// a wall only needs contact). A push to a goal pose (a box with a `[task]`) succeeds when it went
/// the full duration below the tilt limit and the goal was reached (`summary.goal`): the pad leaves
/// the box on purpose to push another side, so contact and distance are not criteria.
pub fn is_success(s: &Summary, c: &SuccessCriteria) -> bool {
    if let Some(g) = &s.goal {
        return s.outcome_detail.is_completed()
            && s.max_tilt_deg < c.max_tilt_deg
            && g.goal_outcome == "reached";
    }
    let moved = match s.structure.as_str() {
        "cart" => s.structure_displacement_m.is_some_and(|d| d >= c.min_displacement_m),
        "door" => s.door_angle_deg.is_some_and(|a| a >= c.min_door_angle_deg),
        _ => s.first_contact_s.is_some(),
    };
    s.outcome_detail.is_completed()
        && s.max_tilt_deg < c.max_tilt_deg
        && s.first_contact_s.is_some()
        && s.contact_fraction >= c.min_contact_fraction
        && s.max_pad_distance_m.is_none_or(|d| d <= MAX_PAD_DISTANCE_SUCCESS_M)
        && moved
}

fn rms(it: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = it.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x * x));
    (n > 0).then(|| (s / n as f64).sqrt())
}

/// The metrics of a run. `nominal`: score the Theorem-1 deviation with these gains.
pub fn run_metrics(
    log: &RunLog,
    s: &Summary,
    c: &SuccessCriteria,
    nominal: Option<NominalLoop>,
) -> RunMetrics {
    let rows = &log.rows;
    let tracking =
        rms(rows.iter().map(|r| (r.pe_ref_x_m - r.pe_x_m).hypot(r.pe_ref_y_m - r.pe_y_m)));
    // Tangent of the surface: normal along the yaw reference (the pad faces the surface squarely).
    let lateral = rms(rows.iter().filter(|r| r.phase == PHASE_PUSH).map(|r| {
        let (sn, cs) = r.yaw_ref_rad.sin_cos();
        -(r.pe_ref_x_m - r.pe_x_m) * sn + (r.pe_ref_y_m - r.pe_y_m) * cs
    }));
    let time_to_move_s = s.first_contact_s.and_then(|t0| {
        rows.iter()
            .find(|r| r.t_s >= t0 && r.structure_speed_m_s > MOVING_SPEED_M_S)
            .map(|r| r.t_s - t0)
    });
    // A run that ended early has left the operating set: the theorem says nothing about it, and its
    // deviation up to the end would understate it, so it has none.
    let theorem1_deviation_m = nominal.filter(|_| s.outcome_detail.is_completed()).map(|g| {
        let ticks: Vec<Tick> = rows
            .iter()
            .map(|r| Tick {
                t_s: r.t_s,
                // Algorithm 1, line 8: q_u,r = p_e,r - (p_e - p_c), horizontal.
                q_ref_m: [r.pe_ref_x_m - r.pe_x_m + r.pc_x_m, r.pe_ref_y_m - r.pe_y_m + r.pc_y_m],
                q_m: [r.pc_x_m, r.pc_y_m],
            })
            .collect();
        theorem1::deviation(&ticks, g.kp_per_s2, g.kd_per_s, 0.0)
    });
    RunMetrics {
        outcome: s.outcome.clone(),
        success: is_success(s, c),
        tracking_rms_m: tracking.unwrap_or(0.0),
        lateral_rms_m: lateral,
        max_tilt_deg: s.max_tilt_deg,
        peak_pitch_deg: s.peak_pitch_deg,
        time_to_move_s,
        structure_displacement_m: s.structure_displacement_m,
        door_angle_deg: s.door_angle_deg,
        contact_fraction: s.contact_fraction,
        max_contact_force_n: s.max_contact_force_n,
        theorem1_deviation_m,
        sim_time_s: s.sim_time_s,
        max_pad_distance_m: s.max_pad_distance_m,
        feasible: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_run::log::LogRow;
    use uam_run::metrics::{RunMeta, summarize};
    use uam_run::outcome::Outcome;

    /// A synthetic cart push: contact at 1 s, the reference 0.1 m into the face (x) and 0.02 m to the
    /// side (y), yaw reference 90 deg from 2 s (so x becomes the lateral axis), the cart moving from
    /// 3 s at 0.2 m/s; the CoM at rest and its reference 1 m ahead.
    fn log() -> RunLog {
        let rows = (0..=1000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let push = t >= 1.0;
                LogRow {
                    t_s: t,
                    phase: push as u8,
                    pe_ref_x_m: 0.1,
                    pe_ref_y_m: 0.02,
                    yaw_ref_rad: if t >= 2.0 { std::f64::consts::FRAC_PI_2 } else { 0.0 },
                    in_contact: push as u8,
                    structure_x_m: if t > 3.0 { 0.2 * (t - 3.0) } else { 0.0 },
                    structure_speed_m_s: if t > 3.0 { 0.2 } else { 0.0 },
                    tilt_rad: 0.3,
                    ..LogRow::default()
                }
            })
            .collect();
        RunLog { rows }
    }

    fn summary(log: &RunLog, outcome: Outcome) -> Summary {
        let meta = RunMeta {
            scenario: "s".into(),
            structure: "cart".into(),
            motion: uam_sim::structures::Motion::Translation,
            controller: "dob".into(),
            seed: 1,
            has_horizontal_dob: true,
            vehicle_mass_kg: 2.7,
        };
        summarize(log, &meta, &outcome, 0.0)
    }

    #[test]
    fn metrics_match_the_synthetic_push() {
        let l = log();
        let s = summary(&l, Outcome::Completed);
        let m = run_metrics(
            &l,
            &s,
            &SuccessCriteria::default(),
            Some(NominalLoop { kp_per_s2: 4.0, kd_per_s: 4.0 }),
        );
        assert!((m.tracking_rms_m - 0.1f64.hypot(0.02)).abs() < 1e-12);
        // Lateral: the y error (0.02) while the yaw reference is 0 (1-2 s), the x error (-0.1 along
        // the tangent (-1, 0)) from 2 s: RMS over 101 + 800 push rows.
        let lat = ((100.0 * 0.02f64.powi(2) + 801.0 * 0.1f64.powi(2)) / 901.0).sqrt();
        assert!((m.lateral_rms_m.unwrap() - lat).abs() < 1e-3, "{:?} vs {lat}", m.lateral_rms_m);
        assert!((m.time_to_move_s.unwrap() - 2.01).abs() < 1e-9, "{:?}", m.time_to_move_s);
        assert!((m.structure_displacement_m.unwrap() - 1.4).abs() < 1e-9);
        assert!(m.success, "{m:?}");
        // The CoM stays at 0 while its reference is p_e,r - p_e + p_c = (0.1, 0.02): the nominal loop
        // settles there, so the deviation is that distance.
        assert!((m.theorem1_deviation_m.unwrap() - 0.1f64.hypot(0.02)).abs() < 1e-4);
        assert_eq!(m.numbers()[11], Some(1.0));
    }

    #[test]
    fn success_needs_every_criterion() {
        let l = log();
        let c = SuccessCriteria::default();
        let early =
            summary(&l, Outcome::TiltExceeded { t_s: 5.0, tilt_deg: 71.0, limit_deg: 70.0 });
        let m = run_metrics(&l, &early, &c, Some(NominalLoop { kp_per_s2: 4.0, kd_per_s: 4.0 }));
        assert!(!m.success);
        assert_eq!(m.theorem1_deviation_m, None, "an early end has no deviation");
        let s = summary(&l, Outcome::Completed);
        assert!(!is_success(&s, &SuccessCriteria { min_displacement_m: 2.0, ..c.clone() }));
        assert!(!is_success(&s, &SuccessCriteria { max_tilt_deg: 10.0, ..c.clone() }));
        assert!(is_success(&s, &c));
    }

    /// A push to a goal succeeds on the goal alone (with the duration and the tilt limit): not
    /// reached fails however far the box moved, reached succeeds though the pad left the box.
    #[test]
    fn a_goal_push_succeeds_when_the_goal_is_reached() {
        let l = log();
        let c = SuccessCriteria::default();
        let mut s = summary(&l, Outcome::Completed);
        s.contact_fraction = 0.3;
        s.max_pad_distance_m = Some(0.9);
        let goal = |outcome: &str| uam_run::metrics::GoalSummary {
            goal_m: [2.5, 0.0],
            goal_yaw_deg: None,
            goal_position_error_m: 0.04,
            goal_yaw_error_deg: None,
            time_to_goal_s: Some(20.0),
            contact_switches: 2,
            goal_outcome: outcome.to_string(),
        };
        s.goal = Some(goal("reached"));
        assert!(is_success(&s, &c));
        assert!(!is_success(&s, &SuccessCriteria { max_tilt_deg: 10.0, ..c.clone() }));
        for o in ["not_reached", "safe_hold", "failed"] {
            s.goal = Some(goal(o));
            assert!(!is_success(&s, &c), "{o}");
        }
    }
}
