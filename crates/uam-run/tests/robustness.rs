//! The recommended controller where the vehicle differs from its robot file (docs/ROBUSTNESS.md):
//! the TRUE rotors slower (60 ms against the file's 30 ms) or the motion capture later (25 ms), the
//! controller told only the robot file's values. cart-42kg and door-95cm must succeed on a few noise
//! seeds (the RESULTS criteria); the printed design (`dob-paper`) fails the slow rotors (checked so
//! the test would notice if the case stopped being hard). The full grid over many seeds is
//! `scripts/robustness/grid.sh`.

use std::path::{Path, PathBuf};
use uam_control::Variant;
use uam_model::RobotParams;
use uam_run::Scenario;
use uam_run::metrics::Summary;
use uam_run::runner::{Setup, prepare, run_setup};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The scenario with the true rotor time constant `tau_s`, the motion-capture latency `latency_s`
/// (vehicle and structure), the noise seed and the variant; the nominal robot stays the file's.
fn setup(id: &str, tau_s: f64, latency_s: f64, seed: u64, variant: Variant) -> Setup {
    let mut sc = Scenario::from_file(&root().join(format!("scenarios/{id}.toml"))).unwrap();
    sc.seed = seed;
    let mut s = prepare(&sc).unwrap();
    let text = std::fs::read_to_string(root().join("robots/s500-2dof.toml")).unwrap();
    assert_eq!(text.matches("time_constant_s = 0.03").count(), 4, "the robot file's rotors");
    let truth = text.replace("time_constant_s = 0.03", &format!("time_constant_s = {tau_s}"));
    s.robot = RobotParams::from_toml_str(&truth).unwrap();
    s.sensors.mocap_vehicle.latency_s = latency_s;
    s.sensors.mocap_structure.latency_s = latency_s;
    s.controller =
        uam_control::ControllerParams::new(s.controller.config, s.controller.nominal, variant)
            .unwrap();
    s
}

/// The RESULTS criteria (uam-sweep's `is_success` with the default criteria).
fn success(s: &Summary) -> bool {
    let moved = match s.structure.as_str() {
        "cart" => s.structure_displacement_m.is_some_and(|d| d >= 0.3),
        "door" => s.door_angle_deg.is_some_and(|a| a >= 15.0),
        _ => false,
    };
    s.outcome_detail.is_completed()
        && s.max_tilt_deg < 50.0
        && s.first_contact_s.is_some()
        && s.contact_fraction >= 0.8
        && moved
}

fn check(id: &str, tau_s: f64, latency_s: f64, seeds: &[u64]) {
    for &seed in seeds {
        let r = run_setup(&setup(id, tau_s, latency_s, seed, Variant::Dob), &mut |_| {});
        let s = &r.summary;
        assert!(
            success(s),
            "{id}, rotors {tau_s} s, latency {latency_s} s, seed {seed}: {} tilt {:.1} deg, \
             contact {:.2}, moved {:?} / {:?}",
            s.outcome,
            s.max_tilt_deg,
            s.contact_fraction,
            s.structure_displacement_m,
            s.door_angle_deg
        );
    }
}

#[test]
fn cart_with_60_ms_rotors() {
    check("cart-42kg", 0.06, 0.007, &[3, 11]);
}

#[test]
fn cart_with_25_ms_latency() {
    check("cart-42kg", 0.03, 0.025, &[3, 11]);
}

#[test]
fn door_with_60_ms_rotors() {
    check("door-95cm", 0.06, 0.007, &[5]);
}

#[test]
fn door_with_25_ms_latency() {
    check("door-95cm", 0.03, 0.025, &[5]);
}

#[test]
fn the_printed_design_fails_the_slow_rotors() {
    let r = run_setup(&setup("cart-42kg", 0.06, 0.007, 3, Variant::DobPaper), &mut |_| {});
    assert!(!success(&r.summary), "dob-paper at 60 ms: {}", r.summary.outcome);
}
