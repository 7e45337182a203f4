//! Every named run outcome (`uam_run::Outcome`, docs/MODEL.md "Run outcome") produced end to end
//! by a run built to cause it, its fields checked against the physics or the limit that ended it:
//! `tilt_exceeded` (a horizontal loop with far too much stiffness), `thrust_saturated` and
//! `floor_crash` (rotors of 7 N each: enough to hover, not to hold the weight at the tilt a push
//! needs), `non_finite` (a rotor lag far shorter than the physics step, beyond RK4's stability),
//! and the three loss-of-control ends after first contact, `heading_lost`, `left_surface` and
//! `lost_contact`, each with its limit set below what the pushing run does (the vehicle's heading
//! off the door's face by over 0.5 deg, the penetrating reference stepping beyond the face at
//! contact, the pad bouncing off the door at first contact).

use std::path::{Path, PathBuf};
use uam_run::Outcome;
use uam_run::Scenario;
use uam_run::runner::{RunResult, prepare, run_setup};

const G: f64 = 9.81;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A shipped scenario's text plus `extra` TOML, with the robot file `robot` (a path), loaded as if
/// it were a file beside the shipped ones.
fn scenario_with_robot(id: &str, robot: &Path, extra: &str) -> Scenario {
    let dir = repo().join("scenarios");
    let text = std::fs::read_to_string(dir.join(format!("{id}.toml"))).unwrap();
    assert!(text.contains("\"../robots/s500-2dof.toml\""));
    let text =
        text.replace("\"../robots/s500-2dof.toml\"", &format!("{:?}", robot.display().to_string()));
    Scenario::from_str_at(&(text + "\n" + extra), &dir.join(format!("{id}-test.toml"))).unwrap()
}

fn scenario(id: &str, extra: &str) -> Scenario {
    scenario_with_robot(id, &repo().join("robots/s500-2dof.toml").canonicalize().unwrap(), extra)
}

/// The default robot file with `from` replaced by `to` (every occurrence), written to a scratch
/// file (the flight software and the plant both get it).
fn robot_variant(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("robots/s500-2dof.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    let dir = std::env::temp_dir().join(format!("uam-outcomes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text.replace(from, to)).unwrap();
    p
}

fn run(s: &Scenario) -> RunResult {
    run_setup(&prepare(s).unwrap(), &mut |_| {})
}

#[test]
fn tilt_exceeded_a_horizontal_loop_far_too_stiff() {
    let mut s = scenario(
        "cart-33kg",
        "[controller_config.horizontal]\nkp_per_s2 = 400.0\nkd_per_s = 1.0\n",
    );
    s.controller = "pd".parse().unwrap();
    let r = run(&s);
    let Outcome::TiltExceeded { t_s, tilt_deg, limit_deg } = r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(limit_deg, s.end.max_tilt_deg);
    // Past the limit, by at most what one 2 ms step can add at a tumbling rate (< 20 rad/s).
    assert!(tilt_deg > limit_deg && tilt_deg < limit_deg + 3.0, "{tilt_deg}");
    assert!(t_s < s.duration_s && r.summary.sim_time_s < s.duration_s, "{t_s}");
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// Rotors of 7 N each: 28 N against the vehicle's 24.6 N of weight, so it hovers, but pushing the
/// cart needs a tilt whose vertical share of the full thrust no longer carries the weight.
fn weak_rotors() -> PathBuf {
    robot_variant("weak-rotors", "thrust_max_n = 20.0", "thrust_max_n = 7.0")
}

/// The tilt above which the full thrust cannot carry the weight: `acos(m g / T_max)`.
fn unsustainable_tilt_deg(s: &Scenario) -> f64 {
    let robot = prepare(s).unwrap().robot;
    let t_max: f64 = robot.rotors().iter().map(|r| r.thrust_max_n).sum();
    (robot.total_mass_kg() * G / t_max).acos().to_degrees()
}

/// While pushing, the controller asks for more collective thrust than the weak rotors have; after
/// `max_thrust_saturated_s` (1 s by default) of it the run ends.
#[test]
fn thrust_saturated_rotors_too_weak_for_the_push() {
    let s = scenario_with_robot("cart-33kg", &weak_rotors(), "");
    let r = run(&s);
    let Outcome::ThrustSaturated { t_s, duration_s } = r.outcome else { panic!("{:?}", r.outcome) };
    let limit = s.end.max_thrust_saturated_s;
    // Just past the limit (the timer counts physics steps), and saturated only once pushing.
    assert!(duration_s > limit && duration_s < limit + 0.01, "{duration_s} s");
    let t0 = first_contact_s(&r);
    assert!(
        t_s - duration_s > t0 && t_s < s.duration_s,
        "at {t_s} s after {duration_s} s, contact {t0} s"
    );
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// The same weak rotors with the saturation, distance, heading and contact ends out of the way: the
/// vehicle tilts past `acos(m g / T_max)` to push, sinks, and the run ends at the floor limit.
#[test]
fn floor_crash_rotors_too_weak_to_hold_the_weight_while_pushing() {
    let s = scenario_with_robot(
        "cart-33kg",
        &weak_rotors(),
        "[end]\nmax_thrust_saturated_s = 3600.0\nmax_pad_distance_m = 100.0\n\
         max_heading_error_deg = 180.0\nlost_contact_fails = false\n",
    );
    let r = run(&s);
    let Outcome::FloorCrash { t_s, z_m } = r.outcome else { panic!("{:?}", r.outcome) };
    let z_min = s.end.min_altitude_m;
    // Below the floor limit by at most one step's fall (under 10 m/s at 2 ms: 2 cm).
    assert!(z_m < z_min && z_m > z_min - 0.02, "z {z_m} m");
    // It fell while pushing, after tilting past the tilt the full thrust cannot sustain; and not
    // faster than free fall from the start height.
    let t0 = first_contact_s(&r);
    let t_free = (2.0 * (s.p_WB0_m[2] - z_min) / G).sqrt();
    assert!(t_s > t0 + t_free && t_s < s.duration_s, "{t_s} s, contact {t0} s");
    let limit = unsustainable_tilt_deg(&s);
    assert!(
        r.summary.max_tilt_deg > limit,
        "tilt {} deg, unsustainable from {limit} deg",
        r.summary.max_tilt_deg
    );
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// A rotor lag of 1 us under a 2 ms RK4 step (h / tau = 2000, far outside RK4's stability region
/// of about 2.8): the rotor speeds grow by orders of magnitude each step until the state overflows.
/// The tilt limit is set at 180 deg so that only the finiteness check can end the run.
#[test]
fn non_finite_a_rotor_lag_far_below_the_step() {
    let robot = robot_variant("fast-rotors", "time_constant_s = 0.03", "time_constant_s = 1e-6");
    let s = scenario_with_robot(
        "cart-33kg",
        &robot,
        "[end]\nmax_tilt_deg = 180.0\nmax_thrust_saturated_s = 3600.0\n",
    );
    let r = run(&s);
    let Outcome::NonFinite { t_s, what } = &r.outcome else { panic!("{:?}", r.outcome) };
    assert_eq!(what, "plant state");
    // Growth by ~(h / tau)^4 / 24 per step overflows f64 (1e308) within a few dozen steps.
    assert!(*t_s < 0.1, "{t_s} s");
    assert!(r.log.rows.iter().all(|row| row.pe_z_m.is_finite()), "the log holds finite rows only");
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// First contact (the log's first row in contact), from when the loss-of-control checks run.
fn first_contact_s(r: &RunResult) -> f64 {
    r.log.rows.iter().find(|row| row.in_contact == 1).map(|row| row.t_s).expect("contact made")
}

/// Pushing the 95 cm door (its face's yaw is the heading reference) turns the vehicle off the
/// face's heading by a fraction of a degree as the door starts to move: with a heading limit of
/// 0.5 deg that ends the run.
#[test]
fn heading_lost_the_door_turning_faster_than_the_limit_allows() {
    let s = scenario("door-95cm", "[end]\nmax_heading_error_deg = 0.5\n");
    let r = run(&s);
    let Outcome::HeadingLost { t_s, heading_error_deg, limit_deg } = r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(limit_deg, 0.5);
    // Just past the limit: the error grows continuously (checked every position tick; the
    // recommended dob's is 0.63 deg at the tick it ends).
    assert!(heading_error_deg > limit_deg && heading_error_deg < 0.8, "{heading_error_deg}");
    assert!(t_s >= first_contact_s(&r) && t_s < s.duration_s, "{t_s}");
    // The door had started to turn (0.29 deg when this was written).
    let turned = r.log.rows.last().unwrap().structure_yaw_rad - r.log.rows[0].structure_yaw_rad;
    assert!(turned.abs() > 0.1f64.to_radians(), "door turned {turned} rad");
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// At first contact Algorithm 1 puts the 33 kg cart's end-effector reference beyond the face (the
/// penetrating reference, docs/EXPERIMENTS.md): with a pad-distance limit of 3 cm the pad's
/// distance to its reference ends the run there.
#[test]
fn left_surface_the_penetrating_reference_beyond_the_limit() {
    let s = scenario("cart-33kg", "[end]\nmax_pad_distance_m = 0.03\n");
    let r = run(&s);
    let Outcome::LeftSurface { t_s, distance_m, limit_m } = r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(limit_m, 0.03);
    assert!(distance_m > limit_m && distance_m < 0.5, "{distance_m}");
    let t0 = first_contact_s(&r);
    assert!(t_s >= t0 && t_s < t0 + 0.5, "{t_s} s, contact {t0} s");
    // The distance is the pad's to its reference (the face is closer): the logged reference is
    // that far from the pad.
    let row = r.log.rows.last().unwrap();
    let d = ((row.pe_x_m - row.pe_ref_x_m).powi(2)
        + (row.pe_y_m - row.pe_ref_y_m).powi(2)
        + (row.pe_z_m - row.pe_ref_z_m).powi(2))
    .sqrt();
    assert!((d - distance_m).abs() < 1e-6, "logged {d} m vs {distance_m} m");
    assert_eq!(r.summary.outcome, r.outcome.reason());
}

/// The pad bounces off the 95 cm door at first contact for longer than 50 ms: with
/// `max_lost_contact_s` 0.05 s (and the distance and heading ends out of the way) the run ends
/// there, the log showing no contact over the interval.
#[test]
fn lost_contact_the_pad_bouncing_off_the_door() {
    let s = scenario(
        "door-95cm",
        "[end]\nmax_lost_contact_s = 0.05\nmax_pad_distance_m = 100.0\nmax_heading_error_deg = 180.0\n",
    );
    let r = run(&s);
    let Outcome::LostContact { t_s, duration_s } = r.outcome else { panic!("{:?}", r.outcome) };
    // Just past the limit (the timer counts 2 ms physics steps).
    assert!(duration_s > 0.05 && duration_s < 0.05 + 0.005, "{duration_s} s");
    let t0 = first_contact_s(&r);
    assert!(t_s - duration_s >= t0 && t_s < t0 + 1.0, "{t_s} s, first contact {t0} s");
    // The log agrees: no contact in its rows (every 10 ms) over the lost interval.
    let lost: Vec<_> = r
        .log
        .rows
        .iter()
        .filter(|row| row.t_s > t_s - duration_s + 0.01 && row.t_s < t_s)
        .collect();
    assert!(!lost.is_empty() && lost.iter().all(|row| row.in_contact == 0), "{}", lost.len());
    assert_eq!(r.summary.outcome, r.outcome.reason());
}
