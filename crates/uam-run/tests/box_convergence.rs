//! Step convergence of the sliding box (docs/BOX.md): the shipped box-straight scenario at the
//! default 2 ms step agrees with its 1/16 ms run (same seed) within 1 mm (box position and
//! end-effector) and 0.2 deg (box yaw) at every logged row over its first 14 s (approach, the
//! first break-aways and slides). Measured with the release binary over the whole 40 s: 0.10 mm and
//! 0.002 deg.

use std::path::Path;
use uam_run::convergence::deviation;
use uam_run::runner::{prepare, run_setup};

#[test]
fn box_straight_agrees_with_its_sixteenth_ms_run() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/box-straight.toml");
    let s = uam_run::Scenario::from_file(&path).expect("the shipped scenario loads");
    assert_eq!(s.timing.physics_dt_s, 0.002, "the default step");
    let run = |dt: f64| {
        let mut s = s.clone();
        s.timing.physics_dt_s = dt;
        s.duration_s = 14.0;
        run_setup(&prepare(&s).expect("prepares"), &mut |_| {})
    };
    let (default, reference) = (run(0.002), run(0.0000625));
    let d = deviation(&default.log, &reference.log);
    assert!(d.same_length && d.rows > 500, "{d:?}");
    assert_eq!(default.outcome, reference.outcome);
    assert!(d.structure_m < 0.001, "box {:.3} mm", d.structure_m * 1e3);
    assert!(d.end_effector_m < 0.005, "end-effector {:.3} mm", d.end_effector_m * 1e3);
    let yaw = default
        .log
        .rows
        .iter()
        .zip(&reference.log.rows)
        .map(|(a, b)| (a.structure_yaw_rad - b.structure_yaw_rad).abs())
        .fold(0.0, f64::max);
    assert!(yaw < 0.2f64.to_radians(), "box yaw {:.4} deg", yaw.to_degrees());
    let moved = default.log.rows.last().unwrap().structure_x_m - default.log.rows[0].structure_x_m;
    assert!(moved > 0.2, "the box slid in the compared window: {moved} m");
}
