//! Step convergence (docs/ACCURACY.md): at the default physics step (2 ms) and integrator (Kutta's
//! third-order method) a shipped scenario agrees with its run at a 1/16 ms step (same seed)
//! at every logged row within the accuracy bar, 1 mm (end-effector and structure position) and
//! 0.2 deg (attitude): cart-42kg, door-95cm and wall in `cargo test`, every shipped scenario but
//! box-yaw in an ignored test, and cart-42kg, wall and door-85cm over noise seeds 1-10 in another.
//! A run whose answer depended on the step (events rounded to the step, a stiff law the step does
//! not resolve) fails here.
//!
//! `cargo test` checks cart-42kg, door-95cm and wall (the 1/16 ms runs are the cost: about 11.5 s
//! for the three in the test profile); every shipped scenario is the ignored test
//! `every_shipped_scenario_agrees_with_its_sixteenth_ms_run`, run by CI step 40 in release
//! (`cargo test --release -p uam-run --test convergence -- --ignored`; about 80 s in the test
//! profile on a loaded 2-core machine).

use std::path::Path;
use uam_run::convergence::deviation;
use uam_run::runner::{prepare, run_setup};
use uam_run::scenario::TimingSpec;
use uam_sim::integrator::Method;

fn check(name: &str, position_tol_m: f64, attitude_tol_deg: f64) {
    check_seed(name, None, position_tol_m, attitude_tol_deg);
}

/// [`check`] with the noise seed `seed` instead of the scenario's.
fn check_seed(name: &str, seed: Option<u64>, position_tol_m: f64, attitude_tol_deg: f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let mut s = uam_run::Scenario::from_file(&path).expect("the shipped scenario loads");
    if let Some(seed) = seed {
        s.seed = seed;
    }
    let name = &format!("{name} seed {}", s.seed);
    let dt = TimingSpec::default().physics_dt_s;
    assert_eq!(dt, 0.002, "the default step (docs/ACCURACY.md)");
    assert_eq!(s.timing.physics_dt_s, dt, "the scenario uses the default step");
    assert_eq!(Method::default(), Method::Kutta3, "the default integrator (docs/ACCURACY.md)");
    let run = |dt: f64| {
        let mut s = s.clone();
        s.timing.physics_dt_s = dt;
        run_setup(&prepare(&s).expect("prepares"), &mut |_| {})
    };
    let (default, reference) = (run(dt), run(0.0000625));
    let d = deviation(&default.log, &reference.log);
    assert!(d.same_length && d.rows > 500, "{name}: {d:?}");
    assert_eq!(default.outcome, reference.outcome, "{name}");
    println!(
        "{name}: end-effector {:.4} mm, structure {:.4} mm, attitude {:.4} deg",
        d.end_effector_m * 1e3,
        d.structure_m * 1e3,
        d.attitude_rad.to_degrees()
    );
    let tol = position_tol_m;
    assert!(d.end_effector_m < tol, "{name}: end-effector {:.4} mm", d.end_effector_m * 1e3);
    assert!(d.structure_m < tol, "{name}: structure {:.4} mm", d.structure_m * 1e3);
    assert!(
        d.attitude_rad < attitude_tol_deg.to_radians(),
        "{name}: {:.4} deg",
        d.attitude_rad.to_degrees()
    );
}

/// Every shipped scenario (`scenarios/*.toml`), checked in parallel.
#[test]
#[ignore = "every shipped scenario at 1/16 ms: minutes in the test profile; CI step 40 runs it"]
fn every_shipped_scenario_agrees_with_its_sixteenth_ms_run() {
    use rayon::prelude::*;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    // Every shipped scenario within 1 mm and 0.2 deg (measured at the 2 ms default by Kutta's RK3
    // against RK4 at 1/16 ms: largest 0.123 mm door-95cm, 0.069 deg cart-90kg; docs/ACCURACY.md,
    // "Where it stands"). box-yaw is left out: its goal-pose reference switches faces at
    // thresholds the two steps cross on different ticks (docs/BOX.md), so its runs part.
    let names: Vec<String> = names.into_iter().filter(|n| n != "box-yaw").collect();
    names.par_iter().for_each(|n| check(n, 1e-3, 0.2));
}

/// Over noise seeds 1-10, not only the shipped one: cart-42kg, wall and door-85cm hold the bar on
/// every seed (measured over seeds 1-20: worst 0.344 mm, 0.098 mm / 0.167 deg, 0.931 mm;
/// docs/ACCURACY.md, "Over noise seeds"). door-95cm and box-straight are not here: on some seeds
/// a threshold (the door's break-away, the box's contact) is crossed a tick apart and their runs
/// part, as that section says.
#[test]
#[ignore = "30 runs at 1/16 ms; CI step 40 runs it"]
fn scenarios_without_a_threshold_tie_agree_over_seeds() {
    use rayon::prelude::*;
    let cases: Vec<(&str, u64)> = ["cart-42kg", "wall", "door-85cm"]
        .iter()
        .flat_map(|n| (1..=10).map(move |seed| (*n, seed)))
        .collect();
    cases.par_iter().for_each(|(n, seed)| check_seed(n, Some(*seed), 1e-3, 0.2));
}

#[test]
fn cart_42kg_agrees_with_its_sixteenth_ms_run() {
    check("cart-42kg", 1e-3, 0.2);
}

#[test]
fn door_95cm_agrees_with_its_sixteenth_ms_run() {
    check("door-95cm", 1e-3, 0.2);
}

#[test]
fn wall_agrees_with_its_sixteenth_ms_run() {
    check("wall", 1e-3, 0.2);
}
