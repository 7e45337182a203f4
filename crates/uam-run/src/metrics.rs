//! Metrics of a run computed from its log, and `summary.json` (fields in docs/FORMATS.md).

use crate::log::{LogRow, PHASE_PUSH, RunLog};
use crate::outcome::Outcome;
use serde::{Deserialize, Serialize};
use uam_sim::structures::Motion;

/// Speed of the contact surface above which the structure counts as moving [m/s]
/// (docs/CONTROLLER.md, Algorithm 1's `v_rest`).
pub const MOVING_SPEED_M_S: f64 = 0.01;

/// The summary of one run (`summary.json`). Angles in degrees (an edge of the program).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Structure kind: `wall`, `cart` or `door`.
    pub structure: String,
    /// Controller variant.
    pub controller: String,
    /// Seed.
    pub seed: u64,
    /// `"completed"` or the failure reason.
    pub outcome: String,
    /// The outcome, typed.
    pub outcome_detail: Outcome,
    /// Simulated time reached \[s\].
    pub sim_time_s: f64,
    /// Wall-clock time of the run \[s\] (the only non-deterministic field).
    pub wall_time_s: f64,
    /// Time of first contact \[s\], if any.
    pub first_contact_s: Option<f64>,
    /// Peak pitch \[deg\].
    pub peak_pitch_deg: f64,
    /// Peak pitch reference \[deg\].
    pub peak_pitch_ref_deg: f64,
    /// Time of the peak pitch reference \[s\].
    pub peak_pitch_ref_t_s: f64,
    /// Maximum tilt \[deg\].
    pub max_tilt_deg: f64,
    /// Maximum tilt of the attitude reference \[deg\].
    pub max_tilt_ref_deg: f64,
    /// From first contact until the pitch reference first reaches 20 deg \[s\]; null if never.
    pub time_to_pitch_ref_20deg_s: Option<f64>,
    /// Number of separate pitch-reference build-ups (rises of at least 5 deg from a trough).
    pub pitch_ref_buildups: u32,
    /// Horizontal displacement of the structure from its initial position \[m\] (a structure that
    /// translates, [`Motion::Translation`]: the cart), else null.
    pub structure_displacement_m: Option<f64>,
    /// When the structure had moved 0.3 m \[s\], null if never or it does not translate.
    pub time_to_move_0p3m_s: Option<f64>,
    /// Final angle of the structure about the vertical from its start \[deg\] (a structure that
    /// rotates, [`Motion::Rotation`]: the door), else null.
    pub door_angle_deg: Option<f64>,
    /// When the structure had turned 15 deg \[s\], null if never or it does not rotate.
    pub time_to_open_15deg_s: Option<f64>,
    /// Maximum contact force magnitude \[N\].
    pub max_contact_force_n: f64,
    /// Mean contact force while the structure moves \[N\]; null if it never moved in contact.
    pub mean_push_force_moving_n: Option<f64>,
    /// Fraction of the pushing phase (after first contact) spent in contact.
    pub contact_fraction: f64,
    /// Peak penetration delta of Algorithm 1 \[m\].
    pub max_delta_m: f64,
    /// Fraction of the pushing phase's position ticks on which the door variant's yaw test
    /// (Algorithm 1, line 2a) deferred the forward update (0 for a cart or wall); null before contact.
    pub forward_deferred_fraction: Option<f64>,
    /// Time of the peak penetration, from first contact \[s\].
    pub delta_peak_after_contact_s: Option<f64>,
    /// RMS of the arm's tracking of -roll and -pitch \[deg\] (both joints pooled).
    pub arm_tracking_rms_deg: f64,
    /// Max of the arm's tracking error \[deg\].
    pub arm_tracking_max_deg: f64,
    /// RMS error of the horizontal DOB estimate against the true contact disturbance while
    /// pushing, in force units (`m_c * |u_u - f_c/m_c|`) \[N\]; null without DOB or contact.
    pub dob_force_error_rms_n: Option<f64>,
    /// Standard deviation of the end-effector x over the second half of the pushing phase \[m\].
    pub pe_x_std_late_m: Option<f64>,
    /// Largest horizontal distance of the pad from the structure's push target after first
    /// contact \[m\]; null before contact.
    #[serde(default)]
    pub max_pad_distance_m: Option<f64>,
    /// Whether the structure moved (translated over 5 cm, rotated over 2 deg; a wall never).
    #[serde(default)]
    pub structure_moved: bool,
    /// For a structure that never moved: the median contact force over the second half of the
    /// pushing phase, the force it was held with \[N\]; null otherwise.
    #[serde(default)]
    pub hold_force_n: Option<f64>,
    /// A box pushed to a goal pose (`[task]`): how close it got; null without a task.
    #[serde(default)]
    pub goal: Option<GoalSummary>,
}

/// How a push to a goal pose went (`summary.json`'s `goal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalSummary {
    /// The goal position of the box's centre `[x, y]` \[m\].
    pub goal_m: [f64; 2],
    /// The goal yaw \[deg\], null if any yaw.
    pub goal_yaw_deg: Option<f64>,
    /// Distance of the box's centre from the goal at the end \[m\].
    pub goal_position_error_m: f64,
    /// Yaw error at the end, wrapped to (-180, 180] \[deg\]; null without a goal yaw.
    pub goal_yaw_error_deg: Option<f64>,
    /// From which time on the box stayed within the task's tolerances \[s\]; null if it did not end
    /// there.
    pub time_to_goal_s: Option<f64>,
    /// Times the pad left a side and approached the box again.
    pub contact_switches: u32,
    /// `"reached"` (within the tolerances at the end of a completed run), `"safe_hold"` (completed,
    /// the box never moved: too heavy for the tilt limit, held as an immovable structure),
    /// `"not_reached"` (completed, moved, outside the tolerances), `"failed"` (the run ended early).
    pub goal_outcome: String,
}

/// The goal summary of a run from its log: the goal `goal_m`, `goal_yaw_rad`, the tolerances
/// `tol_m`, `tol_yaw_rad`, the controller's contact switches, and the rest of the summary
/// (outcome, whether the structure moved).
pub fn goal_summary(
    log: &RunLog,
    goal_m: [f64; 2],
    goal_yaw_rad: Option<f64>,
    (tol_m, tol_yaw_rad): (f64, f64),
    contact_switches: u32,
    summary: &Summary,
) -> GoalSummary {
    let err = |r: &LogRow| {
        let d = (r.structure_x_m - goal_m[0]).hypot(r.structure_y_m - goal_m[1]);
        let y = goal_yaw_rad.map(|g| crate::estimator::wrap(r.structure_yaw_rad - g));
        (d, y)
    };
    let within = |r: &LogRow| {
        let (d, y) = err(r);
        d <= tol_m && y.is_none_or(|y| y.abs() <= tol_yaw_rad)
    };
    let last = log.rows.last().copied().unwrap_or_default();
    let (d, y) = err(&last);
    let time_to_goal_s = if log.rows.last().is_some_and(within) {
        let first_out = log.rows.iter().rposition(|r| !within(r));
        Some(log.rows[first_out.map_or(0, |i| i + 1)].t_s)
    } else {
        None
    };
    let completed = summary.outcome_detail.is_completed();
    let goal_outcome = if !completed {
        "failed"
    } else if time_to_goal_s.is_some() {
        "reached"
    } else if !summary.structure_moved {
        "safe_hold"
    } else {
        "not_reached"
    };
    GoalSummary {
        goal_m,
        goal_yaw_deg: goal_yaw_rad.map(f64::to_degrees),
        goal_position_error_m: d,
        goal_yaw_error_deg: y.map(f64::to_degrees),
        time_to_goal_s,
        contact_switches,
        goal_outcome: goal_outcome.into(),
    }
}

/// A structure translated less than this has not moved \[m\].
pub const MOVED_DISPLACEMENT_M: f64 = 0.05;
/// A structure rotated less than this has not moved \[deg\].
pub const MOVED_DOOR_DEG: f64 = 2.0;

/// What the metrics need besides the log.
#[derive(Debug, Clone)]
pub struct RunMeta {
    /// Scenario name.
    pub scenario: String,
    /// The structure's kind (`wall`, `cart`, `door`: `StructureSection::kind`).
    pub structure: String,
    /// How its motion is measured (`StructureParams::motion`).
    pub motion: Motion,
    /// Controller variant name.
    pub controller: String,
    /// Seed.
    pub seed: u64,
    /// Whether the controller has a horizontal DOB (for the estimator error).
    pub has_horizontal_dob: bool,
    /// Total vehicle mass m_c \[kg\] (turns accelerations into forces).
    pub vehicle_mass_kg: f64,
}

/// Computes the summary of a run from its log.
pub fn summarize(log: &RunLog, meta: &RunMeta, outcome: &Outcome, wall_time_s: f64) -> Summary {
    let rows = &log.rows;
    let deg = f64::to_degrees;
    let max_of = |f: &dyn Fn(&LogRow) -> f64| rows.iter().map(f).fold(0.0_f64, f64::max);
    let first_contact = rows.iter().find(|r| r.phase == PHASE_PUSH).map(|r| r.t_s);
    let push: Vec<&LogRow> = rows.iter().filter(|r| r.phase == PHASE_PUSH).collect();
    let (peak_ref_t, peak_ref) = rows.iter().fold((0.0, f64::NEG_INFINITY), |(t, m), r| {
        if r.pitch_ref_rad > m { (r.t_s, r.pitch_ref_rad) } else { (t, m) }
    });
    let time_to_20 = first_contact.and_then(|t0| {
        push.iter().find(|r| r.pitch_ref_rad >= 20f64.to_radians()).map(|r| elapsed_s(r.t_s, t0))
    });
    let first = rows.first().copied().unwrap_or_default();
    let last = rows.last().copied().unwrap_or_default();
    let pose = |r: &LogRow| [r.structure_x_m, r.structure_y_m, r.structure_yaw_rad];
    let disp = |r: &LogRow| Motion::Translation.displacement(pose(&first), pose(r));
    // Wrapped to (-pi, pi]: the slab's yaw jumps by 2 pi when it crosses +-pi.
    let door_angle = |r: &LogRow| Motion::Rotation.displacement(pose(&first), pose(r));
    let translates = meta.motion == Motion::Translation;
    let rotates = meta.motion == Motion::Rotation;
    let (structure_displacement_m, time_to_move_0p3m_s) = if translates {
        (Some(disp(&last)), rows.iter().find(|r| disp(r) >= 0.3).map(|r| r.t_s))
    } else {
        (None, None)
    };
    let (door_angle_deg, time_to_open_15deg_s) = if rotates {
        (
            Some(deg(door_angle(&last))),
            rows.iter().find(|r| door_angle(r) >= 15f64.to_radians()).map(|r| r.t_s),
        )
    } else {
        (None, None)
    };
    let moving: Vec<f64> = push
        .iter()
        .filter(|r| r.in_contact == 1 && r.structure_speed_m_s > MOVING_SPEED_M_S)
        .map(|r| r.contact_force_n)
        .collect();
    let contact_fraction = if push.is_empty() {
        0.0
    } else {
        push.iter().filter(|r| r.in_contact == 1).count() as f64 / push.len() as f64
    };
    let (delta_peak_t, max_delta) = rows
        .iter()
        .fold((0.0, 0.0_f64), |(t, m), r| if r.delta_m > m { (r.t_s, r.delta_m) } else { (t, m) });
    let arm_err: Vec<f64> =
        rows.iter().flat_map(|r| [r.theta1_rad + r.roll_rad, r.theta2_rad + r.pitch_rad]).collect();
    let dob_err: Vec<f64> = push
        .iter()
        .map(|r| {
            meta.vehicle_mass_kg
                * (r.d_u_hat_x_m_s2 - r.d_u_true_x_m_s2).hypot(r.d_u_hat_y_m_s2 - r.d_u_true_y_m_s2)
        })
        .collect();
    let late: Vec<f64> = push.iter().skip(push.len() / 2).map(|r| r.pe_x_m).collect();
    let max_pad_distance_m = (!push.is_empty()).then(|| {
        push.iter().map(|r| (r.pe_x_m - r.ps_x_m).hypot(r.pe_y_m - r.ps_y_m)).fold(0.0, f64::max)
    });
    let structure_moved = rows.iter().any(|r| disp(r) > MOVED_DISPLACEMENT_M && translates)
        || rows.iter().any(|r| door_angle(r) > MOVED_DOOR_DEG.to_radians() && rotates);
    let hold_force_n = if structure_moved || push.is_empty() {
        None
    } else {
        let mut f: Vec<f64> = push.iter().skip(push.len() / 2).map(|r| r.contact_force_n).collect();
        f.sort_by(f64::total_cmp);
        f.get(f.len() / 2).copied()
    };
    Summary {
        scenario: meta.scenario.clone(),
        structure: meta.structure.clone(),
        controller: meta.controller.clone(),
        seed: meta.seed,
        outcome: outcome.reason(),
        outcome_detail: outcome.clone(),
        sim_time_s: last.t_s,
        wall_time_s,
        first_contact_s: first_contact,
        peak_pitch_deg: deg(max_of(&|r| r.pitch_rad)),
        peak_pitch_ref_deg: if rows.is_empty() { 0.0 } else { deg(peak_ref) },
        peak_pitch_ref_t_s: peak_ref_t,
        max_tilt_deg: deg(max_of(&|r| r.tilt_rad)),
        max_tilt_ref_deg: deg(max_of(&|r| tilt_of(r.roll_ref_rad, r.pitch_ref_rad))),
        time_to_pitch_ref_20deg_s: time_to_20,
        pitch_ref_buildups: count_buildups(rows.iter().map(|r| r.pitch_ref_rad), 5f64.to_radians()),
        structure_displacement_m,
        time_to_move_0p3m_s,
        door_angle_deg,
        time_to_open_15deg_s,
        max_contact_force_n: max_of(&|r| r.contact_force_n),
        mean_push_force_moving_n: mean(&moving),
        contact_fraction,
        max_delta_m: max_delta,
        forward_deferred_fraction: (!push.is_empty()).then(|| {
            push.iter().filter(|r| r.forward_deferred != 0).count() as f64 / push.len() as f64
        }),
        delta_peak_after_contact_s: first_contact
            .filter(|_| max_delta > 0.0)
            .map(|t0| elapsed_s(delta_peak_t, t0)),
        arm_tracking_rms_deg: deg(rms(&arm_err).unwrap_or(0.0)),
        arm_tracking_max_deg: deg(arm_err.iter().fold(0.0_f64, |m, e| m.max(e.abs()))),
        dob_force_error_rms_n: if meta.has_horizontal_dob { rms(&dob_err) } else { None },
        pe_x_std_late_m: std_dev(&late),
        max_pad_distance_m,
        structure_moved,
        hold_force_n,
        goal: None,
    }
}

/// Tilt of ZYX Euler roll/pitch: `acos(cos(roll) cos(pitch))`, the angle between body z and world z.
pub fn tilt_of(roll_rad: f64, pitch_rad: f64) -> f64 {
    tilt_of_cos_pitch(roll_rad, pitch_rad.cos())
}

/// [`tilt_of`] with the pitch's cosine given (`pitch_rad.cos()`, e.g. from
/// [`crate::estimator::euler_zyx_cos_pitch`], which computes it): the same number.
#[inline]
pub fn tilt_of_cos_pitch(roll_rad: f64, cos_pitch: f64) -> f64 {
    (roll_rad.cos() * cos_pitch).clamp(-1.0, 1.0).acos()
}

/// Counts build-ups of a signal: rises of at least `min_rise` above the running trough, a new
/// build-up being counted only after the signal fell at least `min_rise` below its last peak.
pub fn count_buildups(signal: impl Iterator<Item = f64>, min_rise: f64) -> u32 {
    let mut count = 0;
    let mut rising = false;
    let mut trough = f64::INFINITY;
    let mut peak = f64::NEG_INFINITY;
    for x in signal {
        if rising {
            peak = peak.max(x);
            if x <= peak - min_rise {
                rising = false;
                trough = x;
            }
        } else {
            trough = trough.min(x);
            if x >= trough + min_rise {
                rising = true;
                count += 1;
                peak = x;
            }
        }
    }
    count
}

/// `t1 - t0` between two log times, rounded to 1 ns. Log times are whole numbers of physics steps
/// (`k dt`), so their difference is too; the rounding removes the subtraction's round-off, and the
/// summary says 5.61 s rather than 5.6099999999999.
fn elapsed_s(t1_s: f64, t0_s: f64) -> f64 {
    ((t1_s - t0_s) * 1e9).round() / 1e9
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

fn std_dev(v: &[f64]) -> Option<f64> {
    let m = mean(v)?;
    Some((v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(kind: &str) -> RunMeta {
        RunMeta {
            scenario: "s".into(),
            structure: kind.into(),
            motion: match kind {
                "cart" => Motion::Translation,
                "door" => Motion::Rotation,
                _ => Motion::None,
            },
            controller: "dob".into(),
            seed: 1,
            has_horizontal_dob: true,
            vehicle_mass_kg: 2.0,
        }
    }

    /// A synthetic cart run: contact at 1 s, pitch reference a ramp of 10 deg/s from contact, cart
    /// moving at 0.1 m/s from 3 s.
    fn ramp_log() -> RunLog {
        let rows = (0..=1000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let push = t >= 1.0;
                let pitch_ref = if push { (10.0 * (t - 1.0)).min(35.0).to_radians() } else { 0.0 };
                let x = if t > 3.0 { 0.1 * (t - 3.0) } else { 0.0 };
                LogRow {
                    t_s: t,
                    phase: push as u8,
                    pitch_ref_rad: pitch_ref,
                    pitch_rad: pitch_ref * 0.9,
                    tilt_rad: pitch_ref * 0.9,
                    theta2_rad: -pitch_ref * 0.9,
                    in_contact: push as u8,
                    contact_force_n: if push { 10.0 } else { 0.0 },
                    structure_x_m: x,
                    structure_speed_m_s: if t > 3.0 { 0.1 } else { 0.0 },
                    d_u_hat_x_m_s2: 1.0,
                    d_u_true_x_m_s2: 1.5,
                    ..LogRow::default()
                }
            })
            .collect();
        RunLog { rows }
    }

    /// Durations between log times carry no subtraction round-off: 7.34 s - 1.73 s (steps of
    /// 1 ms, `k as f64 * 0.001`) is the double nearest 5.61, which prints as 5.61.
    #[test]
    fn elapsed_time_between_log_times_is_exact_to_the_step() {
        let (t1, t0) = (7340_f64 * 0.001, 1730_f64 * 0.001);
        assert_ne!(t1 - t0, 5.61, "the plain difference carries round-off");
        assert_eq!(elapsed_s(t1, t0), 5.61);
        assert_eq!(format!("{}", elapsed_s(t1, t0)), "5.61");
        for k in 0..20_000_u32 {
            let (a, b) = (f64::from(k + 1234) * 0.001, f64::from(k) * 0.001);
            assert_eq!(elapsed_s(a, b), 1.234, "{k}");
        }
    }

    #[test]
    fn ramp_metrics_match_closed_form() {
        let s = summarize(&ramp_log(), &meta("cart"), &Outcome::Completed, 0.1);
        assert_eq!(s.first_contact_s, Some(1.0));
        let t20 = s.time_to_pitch_ref_20deg_s.unwrap();
        assert!((t20 - 2.0).abs() < 0.011, "{t20}");
        assert!((s.peak_pitch_ref_deg - 35.0).abs() < 1e-9);
        assert!((s.peak_pitch_deg - 31.5).abs() < 1e-9);
        assert!((s.max_tilt_ref_deg - 35.0).abs() < 1e-6);
        // 0.3 m at 0.1 m/s after 3 s: t = 6 s.
        assert!((s.time_to_move_0p3m_s.unwrap() - 6.0).abs() < 0.011);
        assert!((s.structure_displacement_m.unwrap() - 0.7).abs() < 1e-9);
        assert_eq!(s.door_angle_deg, None);
        assert_eq!(s.contact_fraction, 1.0);
        assert_eq!(s.mean_push_force_moving_n, Some(10.0));
        assert!(s.arm_tracking_max_deg < 1e-9);
        // |1.0 - 1.5| m/s^2 * 2 kg = 1 N.
        assert!((s.dob_force_error_rms_n.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(s.pitch_ref_buildups, 1);
        assert_eq!(s.outcome, "completed");
        assert_eq!(s.forward_deferred_fraction, Some(0.0));
    }

    /// The deferral fraction counts the pushing phase's ticks only: 1 in 4 of them deferred.
    #[test]
    fn forward_deferred_fraction_over_the_pushing_phase() {
        let mut log = ramp_log();
        for (i, r) in log.rows.iter_mut().enumerate() {
            // Deferred every 4th tick, before contact too (which must not count).
            r.forward_deferred = u8::from(i % 4 == 0);
        }
        let s = summarize(&log, &meta("door"), &Outcome::Completed, 0.1);
        // Pushing from t = 1.00 s (tick 100) to tick 1000: 901 ticks, 226 of them multiples of 4.
        assert_eq!(s.forward_deferred_fraction, Some(226.0 / 901.0));
        let mut early = ramp_log();
        early.rows.iter_mut().for_each(|r| r.phase = 0);
        let s = summarize(&early, &meta("door"), &Outcome::Completed, 0.1);
        assert_eq!(s.forward_deferred_fraction, None);
    }

    /// A door whose slab yaw crosses +-pi while opening (closed at 170 deg, opened 20 deg): the
    /// angle is 20 deg, not the 340 deg of the unwrapped difference.
    #[test]
    fn door_angle_is_wrapped_across_pi() {
        let mut log = ramp_log();
        for (i, r) in log.rows.iter_mut().enumerate() {
            r.structure_yaw_rad = crate::estimator::wrap((170.0 + i as f64 * 0.02).to_radians());
        }
        let s = summarize(&log, &meta("door"), &Outcome::Completed, 0.1);
        assert!((s.door_angle_deg.unwrap() - 20.0).abs() < 1e-9, "{:?}", s.door_angle_deg);
        // 15 deg is reached on the row at 7.5 s or, by rounding of the wrap, the next one.
        let t15 = s.time_to_open_15deg_s.unwrap();
        assert!((7.5 - 1e-9..=7.51 + 1e-9).contains(&t15), "{t15}");
    }

    #[test]
    fn door_angle_and_contact_fraction() {
        let mut log = ramp_log();
        for (i, r) in log.rows.iter_mut().enumerate() {
            r.structure_yaw_rad = (i as f64 * 0.02).to_radians();
            r.in_contact = (r.phase == 1 && i % 2 == 0) as u8;
        }
        let s = summarize(&log, &meta("door"), &Outcome::Completed, 0.1);
        assert!((s.door_angle_deg.unwrap() - 20.0).abs() < 1e-9);
        assert!((s.time_to_open_15deg_s.unwrap() - 7.5).abs() < 1e-9);
        assert!((s.contact_fraction - 0.5).abs() < 0.01);
        assert_eq!(s.structure_displacement_m, None);
    }

    #[test]
    fn tilt_of_matches_pure_rotations() {
        assert!((tilt_of(0.3, 0.0) - 0.3).abs() < 1e-12);
        assert!((tilt_of(0.0, -0.4) - 0.4).abs() < 1e-12);
        assert!(tilt_of(0.3, 0.4) > 0.4);
    }

    #[test]
    fn buildups_count_separate_rises_only() {
        let d = |x: f64| x.to_radians();
        let two = [0.0, 10.0, 20.0, 12.0, 8.0, 15.0, 25.0].map(d);
        assert_eq!(count_buildups(two.into_iter(), d(5.0)), 2);
        let noisy = [0.0, 10.0, 8.0, 11.0, 9.0, 12.0].map(d);
        assert_eq!(count_buildups(noisy.into_iter(), d(5.0)), 1);
        assert_eq!(count_buildups([0.0, 0.01].into_iter(), d(5.0)), 0);
    }
}
