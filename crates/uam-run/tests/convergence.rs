//! Step convergence (docs/ACCURACY.md): at the default physics step (2 ms) the shipped cart-42kg,
//! door-95cm and wall scenarios agree with their runs at a 1/16 ms step (same seed) within 5 mm
//! (end-effector and structure position) and 1 deg (attitude) at every logged row. A run whose
//! answer depended on the step (events rounded to the step, a stiff law the step does not
//! resolve) fails here.

use std::path::Path;
use uam_run::convergence::deviation;
use uam_run::runner::{prepare, run_setup};
use uam_run::scenario::TimingSpec;

fn check(name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let s = uam_run::Scenario::from_file(&path).expect("the shipped scenario loads");
    let dt = TimingSpec::default().physics_dt_s;
    assert_eq!(dt, 0.002, "the default step (docs/ACCURACY.md)");
    assert_eq!(s.timing.physics_dt_s, dt, "the scenario uses the default step");
    let run = |dt: f64| {
        let mut s = s.clone();
        s.timing.physics_dt_s = dt;
        run_setup(&prepare(&s).expect("prepares"), &mut |_| {})
    };
    let (default, reference) = (run(dt), run(0.0000625));
    let d = deviation(&default.log, &reference.log);
    assert!(d.same_length && d.rows > 500, "{name}: {d:?}");
    assert_eq!(default.outcome, reference.outcome, "{name}");
    assert!(d.end_effector_m < 0.005, "{name}: end-effector {:.2} mm", d.end_effector_m * 1e3);
    assert!(d.structure_m < 0.005, "{name}: structure {:.2} mm", d.structure_m * 1e3);
    assert!(d.attitude_rad < 1f64.to_radians(), "{name}: {:.2} deg", d.attitude_rad.to_degrees());
}

#[test]
fn cart_42kg_agrees_with_its_sixteenth_ms_run() {
    check("cart-42kg");
}

#[test]
fn door_95cm_agrees_with_its_sixteenth_ms_run() {
    check("door-95cm");
}

#[test]
fn wall_agrees_with_its_sixteenth_ms_run() {
    check("wall");
}
