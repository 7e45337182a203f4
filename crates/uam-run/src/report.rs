//! The paper's observations (docs/EXPERIMENTS.md) checked against measured summaries.
//!
//! [`observations`] turns the summaries of the five experiments into one [`Observation`] per claim:
//! the paper's words, the quantitative test used here, the measured value and pass/fail.
//! [`render_markdown`] writes `report.md`.

use crate::metrics::Summary;
use std::fmt::Write;

/// The experiment ids of docs/EXPERIMENTS.md, in order.
pub const EXPERIMENTS: [&str; 5] = ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"];

/// One observation of the paper, measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Experiment id (or `"all"` / a pair for comparisons).
    pub experiment: String,
    /// What the paper reports.
    pub paper: String,
    /// The quantitative test applied here.
    pub criterion: String,
    /// The measured value(s).
    pub measured: String,
    /// Whether the criterion holds.
    pub pass: bool,
}

fn fmt_opt(v: Option<f64>, unit: &str) -> String {
    v.map(|x| format!("{x:.2} {unit}")).unwrap_or_else(|| "never".into())
}

/// Checks every observation for which summaries are given (`(experiment id, summary)` pairs);
/// an experiment missing from `runs` yields a failed "ran" observation.
pub fn observations(runs: &[(&str, &Summary)]) -> Vec<Observation> {
    let get = |id: &str| runs.iter().find(|(n, _)| *n == id).map(|(_, s)| *s);
    let mut out = Vec::new();
    let mut obs = |experiment: &str, paper: &str, criterion: &str, measured: String, pass: bool| {
        out.push(Observation {
            experiment: experiment.into(),
            paper: paper.into(),
            criterion: criterion.into(),
            measured,
            pass,
        })
    };
    for id in EXPERIMENTS {
        let Some(s) = get(id) else {
            obs(id, "experiment run", "a summary exists", "not run".into(), false);
            continue;
        };
        obs(
            id,
            "run completes",
            "outcome = completed",
            s.outcome.clone(),
            s.outcome_detail.is_completed(),
        );
        obs(
            id,
            "tilt and tilt reference stay under 50 deg",
            "max tilt < 50 deg and max tilt reference < 50 deg",
            format!("tilt {:.1} deg, reference {:.1} deg", s.max_tilt_deg, s.max_tilt_ref_deg),
            s.max_tilt_deg < 50.0 && s.max_tilt_ref_deg < 50.0,
        );
        obs(
            id,
            "arm joints track theta_1 = -phi_x, theta_2 = -phi_y",
            "RMS error < 2 deg and max error < 6 deg",
            format!("RMS {:.2} deg, max {:.2} deg", s.arm_tracking_rms_deg, s.arm_tracking_max_deg),
            s.arm_tracking_rms_deg < 2.0 && s.arm_tracking_max_deg < 6.0,
        );
        obs(
            id,
            "the end-effector stays in contact while pushing",
            "contact made, and in contact > 90 % of the time after first contact",
            format!(
                "first contact {}, contact fraction {:.3}",
                fmt_opt(s.first_contact_s, "s"),
                s.contact_fraction
            ),
            s.first_contact_s.is_some() && s.contact_fraction > 0.9,
        );
        match id {
            "wall" => obs(
                id,
                "contact held stably against an immovable face",
                "end-effector x standard deviation over the late pushing phase < 1 cm",
                fmt_opt(s.pe_x_std_late_m.map(|v| v * 100.0), "cm"),
                s.pe_x_std_late_m.is_some_and(|v| v < 0.01),
            ),
            "cart-33kg" | "cart-42kg" => {
                obs(
                    id,
                    "pitch over 30 deg while pushing",
                    "30 deg < peak pitch < 50 deg",
                    format!("{:.1} deg", s.peak_pitch_deg),
                    s.peak_pitch_deg > 30.0 && s.peak_pitch_deg < 50.0,
                );
                obs(
                    id,
                    "pitch reference 0 -> 20 deg in about 2 s",
                    "time from first contact to a 20 deg pitch reference in [1, 3] s",
                    fmt_opt(s.time_to_pitch_ref_20deg_s, "s"),
                    s.time_to_pitch_ref_20deg_s.is_some_and(|t| (1.0..=3.0).contains(&t)),
                );
                obs(
                    id,
                    "the cart moves (run about 10 s)",
                    "cart displaced over 0.3 m within 10 s",
                    format!(
                        "0.3 m at {}, final displacement {:.2} m",
                        fmt_opt(s.time_to_move_0p3m_s, "s"),
                        s.structure_displacement_m.unwrap_or(0.0)
                    ),
                    s.time_to_move_0p3m_s.is_some_and(|t| t <= 10.0),
                );
                obs(
                    id,
                    "penetrating reference goes beyond the surface",
                    "peak penetration delta > 5 cm",
                    format!("{:.1} cm", s.max_delta_m * 100.0),
                    s.max_delta_m > 0.05,
                );
                obs(
                    id,
                    "penetration starts to fall (about 4 s) while the pitch reference keeps rising",
                    "penetration peaks 1-8 s after contact, before the pitch reference peaks",
                    format!(
                        "delta peak {} after contact, pitch reference peak at {:.2} s (contact {})",
                        fmt_opt(s.delta_peak_after_contact_s, "s"),
                        s.peak_pitch_ref_t_s,
                        fmt_opt(s.first_contact_s, "s")
                    ),
                    match (s.delta_peak_after_contact_s, s.first_contact_s) {
                        (Some(dp), Some(t0)) => {
                            (1.0..=8.0).contains(&dp) && t0 + dp <= s.peak_pitch_ref_t_s
                        }
                        _ => false,
                    },
                );
            }
            _ => {
                obs(
                    id,
                    "door opens (run about 30 s)",
                    "door angle over 15 deg within 30 s",
                    format!(
                        "15 deg at {}, final {:.1} deg",
                        fmt_opt(s.time_to_open_15deg_s, "s"),
                        s.door_angle_deg.unwrap_or(0.0)
                    ),
                    s.time_to_open_15deg_s.is_some_and(|t| t <= 30.0),
                );
                obs(
                    id,
                    "pitch reference 0 -> 20 deg takes over 5 s",
                    "the pitch reference reaches 20 deg, more than 5 s after first contact \
                     (a calibration check: the door's forward rate was set from it)",
                    fmt_opt(s.time_to_pitch_ref_20deg_s, "s"),
                    s.time_to_pitch_ref_20deg_s.is_some_and(|t| t > 5.0),
                );
            }
        }
    }
    let pair = |a: &str, b: &str| get(a).zip(get(b));
    if let Some((c33, c42)) = pair("cart-33kg", "cart-42kg") {
        obs(
            "cart-42kg vs cart-33kg",
            "slightly higher peak pitch and pitch reference for 42 kg",
            "peak pitch and peak pitch reference of 42 kg above those of 33 kg",
            format!(
                "pitch {:.1} vs {:.1} deg, reference {:.1} vs {:.1} deg",
                c42.peak_pitch_deg,
                c33.peak_pitch_deg,
                c42.peak_pitch_ref_deg,
                c33.peak_pitch_ref_deg
            ),
            c42.peak_pitch_deg > c33.peak_pitch_deg
                && c42.peak_pitch_ref_deg > c33.peak_pitch_ref_deg,
        );
    }
    for door in ["door-95cm", "door-85cm"] {
        let Some(d) = get(door) else { continue };
        let carts: Vec<f64> = ["cart-33kg", "cart-42kg"]
            .iter()
            .filter_map(|c| get(c)?.time_to_pitch_ref_20deg_s)
            .collect();
        let slowest_cart = carts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        obs(
            &format!("{door} vs carts"),
            "slower 0 -> 20 deg pitch-reference rise on the door than on the carts",
            "the door reaches a 20 deg pitch reference later after contact than both carts",
            format!(
                "door {}, carts {}",
                fmt_opt(d.time_to_pitch_ref_20deg_s, "s"),
                carts.iter().map(|t| format!("{t:.2} s")).collect::<Vec<_>>().join(", ")
            ),
            carts.len() == 2 && d.time_to_pitch_ref_20deg_s.is_some_and(|t| t > slowest_cart),
        );
        let cart_delta =
            ["cart-33kg", "cart-42kg"].iter().filter_map(|c| get(c)).map(|c| c.max_delta_m);
        let min_cart_delta = cart_delta.fold(f64::INFINITY, f64::min);
        obs(
            &format!("{door} vs carts"),
            "only a little penetrating reference on the door (forward update deferred until yaw matches)",
            "door's peak penetration below half of either cart's",
            format!(
                "door {:.1} cm, carts' smallest {:.1} cm; forward update deferred on {} of the door's pushing ticks",
                d.max_delta_m * 100.0,
                min_cart_delta * 100.0,
                d.forward_deferred_fraction
                    .map(|f| format!("{:.1} %", 100.0 * f))
                    .unwrap_or_else(|| "none".into())
            ),
            min_cart_delta.is_finite() && d.max_delta_m < 0.5 * min_cart_delta,
        );
    }
    if let Some((d95, d85)) = pair("door-95cm", "door-85cm") {
        obs(
            "door-85cm vs door-95cm",
            "the 85 cm door needs more force than the 95 cm one",
            "mean contact force while the door moves: 85 cm above 95 cm",
            format!(
                "{} vs {}",
                fmt_opt(d85.mean_push_force_moving_n, "N"),
                fmt_opt(d95.mean_push_force_moving_n, "N")
            ),
            matches!((d85.mean_push_force_moving_n, d95.mean_push_force_moving_n), (Some(a), Some(b)) if a > b),
        );
        obs(
            "door-85cm",
            "a second pitch-reference build-up (about 25-30 s in the paper)",
            "at least two pitch-reference build-ups of 5 deg",
            format!("{} build-up(s)", d85.pitch_ref_buildups),
            d85.pitch_ref_buildups >= 2,
        );
    }
    out
}

/// Renders `report.md`: a table of every observation with pass/fail, and a count.
pub fn render_markdown(obs: &[Observation], header: &str) -> String {
    let mut s = String::new();
    let passed = obs.iter().filter(|o| o.pass).count();
    let _ = writeln!(s, "# Reproduction of Lee et al., RA-L 2021: observations\n");
    let _ = writeln!(s, "{header}\n");
    let _ = writeln!(s, "**{passed} of {} observations pass.**\n", obs.len());
    let _ = writeln!(s, "| experiment | paper's observation | test | measured | result |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for o in obs {
        let mark = if o.pass { "PASS" } else { "FAIL" };
        let cell = |t: &str| t.replace('|', "\\|");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {mark} |",
            cell(&o.experiment),
            cell(&o.paper),
            cell(&o.criterion),
            cell(&o.measured)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcome::Outcome;

    fn summary(structure: &str) -> Summary {
        Summary {
            scenario: "x".into(),
            structure: structure.into(),
            controller: "dob".into(),
            seed: 0,
            outcome: "completed".into(),
            outcome_detail: Outcome::Completed,
            sim_time_s: 10.0,
            wall_time_s: 0.0,
            first_contact_s: Some(1.0),
            peak_pitch_deg: 35.0,
            peak_pitch_ref_deg: 36.0,
            peak_pitch_ref_t_s: 6.0,
            max_tilt_deg: 35.0,
            max_tilt_ref_deg: 36.0,
            time_to_pitch_ref_20deg_s: Some(2.0),
            pitch_ref_buildups: 1,
            structure_displacement_m: Some(0.5),
            time_to_move_0p3m_s: Some(8.0),
            door_angle_deg: None,
            time_to_open_15deg_s: None,
            max_contact_force_n: 20.0,
            mean_push_force_moving_n: Some(15.0),
            contact_fraction: 1.0,
            max_delta_m: 0.2,
            forward_deferred_fraction: Some(0.0),
            delta_peak_after_contact_s: Some(3.0),
            arm_tracking_rms_deg: 0.5,
            arm_tracking_max_deg: 1.0,
            dob_force_error_rms_n: Some(1.0),
            pe_x_std_late_m: Some(0.001),
            max_pad_distance_m: Some(0.02),
            structure_moved: true,
            hold_force_n: None,
            goal: None,
        }
    }

    fn all_passing() -> Vec<(&'static str, Summary)> {
        let wall = summary("wall");
        let c33 = summary("cart");
        let c42 = Summary { peak_pitch_deg: 38.0, peak_pitch_ref_deg: 39.0, ..summary("cart") };
        let door = |force: f64, build: u32| Summary {
            time_to_pitch_ref_20deg_s: Some(6.0),
            door_angle_deg: Some(30.0),
            time_to_open_15deg_s: Some(20.0),
            max_delta_m: 0.02,
            mean_push_force_moving_n: Some(force),
            pitch_ref_buildups: build,
            ..summary("door")
        };
        vec![
            ("wall", wall),
            ("cart-33kg", c33),
            ("cart-42kg", c42),
            ("door-95cm", door(8.0, 1)),
            ("door-85cm", door(9.0, 2)),
        ]
    }

    #[test]
    fn consistent_summaries_pass_every_observation() {
        let runs = all_passing();
        let refs: Vec<(&str, &Summary)> = runs.iter().map(|(n, s)| (*n, s)).collect();
        let obs = observations(&refs);
        for o in &obs {
            assert!(o.pass, "{o:?}");
        }
        assert!(obs.len() > 30, "{}", obs.len());
        let md = render_markdown(&obs, "h");
        assert!(md.contains(&format!("**{} of {} observations pass.**", obs.len(), obs.len())));
    }

    #[test]
    fn each_violation_fails_its_observation() {
        let mut runs = all_passing();
        runs[2].1.peak_pitch_deg = 34.0; // 42 kg below 33 kg
        runs[1].1.max_tilt_ref_deg = 51.0; // 33 kg reference over 50 deg
        runs[4].1.mean_push_force_moving_n = Some(7.0); // 85 cm door needing less than 95 cm
        runs[3].1.time_to_pitch_ref_20deg_s = Some(1.5); // door faster than carts
        runs[4].1.time_to_pitch_ref_20deg_s = None; // 85 cm door never reaching 20 deg
        let refs: Vec<(&str, &Summary)> = runs.iter().map(|(n, s)| (*n, s)).collect();
        let failed: Vec<String> = observations(&refs)
            .into_iter()
            .filter(|o| !o.pass)
            .map(|o| format!("{} / {}", o.experiment, o.paper))
            .collect();
        assert_eq!(failed.len(), 7, "{failed:#?}");
        assert!(failed.iter().any(|f| f.starts_with("door-85cm vs carts / slower")));
        assert!(failed.iter().any(|f| f.starts_with("door-85cm / pitch reference")));
        assert!(failed.iter().any(|f| f.starts_with("cart-42kg vs cart-33kg")));
        assert!(failed.iter().any(|f| f.starts_with("cart-33kg / tilt")));
        assert!(failed.iter().any(|f| f.starts_with("door-85cm vs door-95cm")));
        assert!(failed.iter().any(|f| f.starts_with("door-95cm vs carts / slower")));
        assert!(failed.iter().any(|f| f.starts_with("door-95cm / pitch reference")));
    }

    #[test]
    fn missing_experiment_fails() {
        let obs = observations(&[]);
        assert_eq!(obs.len(), 5);
        assert!(obs.iter().all(|o| !o.pass));
    }
}
