//! Step convergence (docs/ACCURACY.md): at the default physics step (2 ms) and integrator (Heun's
//! second-order method) a shipped scenario agrees with its run at a 1/16 ms step (same seed)
//! at every logged row within the accuracy bar, 1 mm (end-effector and structure position) and
//! 0.2 deg (attitude), shadowed across ties of the flight software's and the plant's decisions
//! (`uam_run::convergence::shadowed_deviation`): cart-42kg, door-95cm and wall in `cargo test`,
//! every shipped scenario in an ignored test, five scenarios over noise seeds 1-10 in another, and
//! a break-away tie of the plant (door-95cm seed 71) in a third.
//! A run whose answer depended on the step (events rounded to the step, a stiff law the step does
//! not resolve) fails here: between ties, every row is held to the fine run.
//!
//! `cargo test` checks cart-42kg, door-95cm and wall (the 1/16 ms runs are the cost: about 11.5 s
//! for the three in the test profile); the two ignored tests run in CI step 40 in release
//! (`cargo test --release -p uam-run --test convergence -- --ignored`).

use std::path::Path;
use uam_run::convergence::{deviation, shadowed_deviation};
use uam_run::runner::{prepare, run_setup};
use uam_run::scenario::TimingSpec;
use uam_sim::integrator::Method;

/// The reference step is the default's 1/32: 1/16 ms.
const FACTOR: u64 = 32;
/// At most this many ties of the flight software's decisions per run.
const MAX_TIES: usize = 8;

fn scenario(name: &str) -> uam_run::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    uam_run::Scenario::from_file(&path).expect("the shipped scenario loads")
}

fn check(name: &str, position_tol_m: f64, attitude_tol_deg: f64) {
    check_seed(name, None, position_tol_m, attitude_tol_deg);
}

/// [`check`] with the noise seed `seed` instead of the scenario's: the 2 ms run against the
/// 1/16 ms run, shadowed across ties of the controller's decisions
/// (`uam_run::convergence::shadowed_deviation`; docs/ACCURACY.md).
fn check_seed(name: &str, seed: Option<u64>, position_tol_m: f64, attitude_tol_deg: f64) {
    let mut s = scenario(name);
    if let Some(seed) = seed {
        s.seed = seed;
    }
    let name = &format!("{name} seed {}", s.seed);
    let dt = TimingSpec::default().physics_dt_s;
    assert_eq!(dt, 0.002, "the default step (docs/ACCURACY.md)");
    assert_eq!(s.timing.physics_dt_s, dt, "the scenario uses the default step");
    assert_eq!(dt / FACTOR as f64, 0.0000625, "the reference step");
    assert_eq!(Method::default(), Method::Heun2, "the default integrator (docs/ACCURACY.md)");
    let r = shadowed_deviation(&prepare(&s).expect("prepares"), FACTOR, MAX_TIES);
    let d = r.shadowed;
    println!(
        "{name}: end-effector {:.4} mm, structure {:.4} mm, attitude {:.4} deg ({} ties at {:?} s; \
         against the 1/16 ms run from the start: {:.4} mm, {:.4} deg)",
        d.end_effector_m * 1e3,
        d.structure_m * 1e3,
        d.attitude_rad.to_degrees(),
        r.ties_s.len(),
        r.ties_s,
        r.direct.end_effector_m * 1e3,
        r.direct.attitude_rad.to_degrees(),
    );
    assert!(r.resolved, "{name}: a tie the continuation did not resolve: {r:?}");
    assert!(d.same_length && d.rows > 500, "{name}: {d:?}");
    if r.ties_s.is_empty() {
        assert_eq!(d, uam_run::convergence::Deviation { rows: d.rows, ..r.direct }, "{name}");
    }
    let tol = position_tol_m;
    assert!(d.end_effector_m < tol, "{name}: end-effector {:.4} mm", d.end_effector_m * 1e3);
    assert!(d.structure_m < tol, "{name}: structure {:.4} mm", d.structure_m * 1e3);
    assert!(
        d.attitude_rad < attitude_tol_deg.to_radians(),
        "{name}: {:.4} deg",
        d.attitude_rad.to_degrees()
    );
}

/// `Sim::refine_step` at the start gives the run of the scenario prepared at the fine step, bit
/// for bit: the shadowed comparison's continuations are runs at the reference step.
#[test]
fn a_run_refined_at_its_start_is_the_fine_run() {
    use uam_run::sim::{Sim, Start};
    let mut s = scenario("cart-42kg");
    s.duration_s = 0.6;
    let coarse = prepare(&s).expect("prepares");
    let mut fine_scenario = s.clone();
    fine_scenario.timing.physics_dt_s = s.timing.physics_dt_s / 4.0;
    let fine = run_setup(&prepare(&fine_scenario).expect("prepares"), &mut |_| {});
    let mut sim = Sim::new(&coarse, Start::Hovering);
    sim.refine_step(4);
    let mut controller = uam_control::Controller::new(coarse.controller);
    while sim.step(&mut controller) == uam_run::sim::Status::Running {}
    assert!(fine.log.rows.len() > 50);
    assert_eq!(sim.log().rows, fine.log.rows);
    // And at a step other than the first: the continuation is a fine run through that state.
    let mut sim = Sim::new(&coarse, Start::Hovering);
    let mut controller = uam_control::Controller::new(coarse.controller);
    for _ in 0..100 {
        sim.step(&mut controller);
    }
    let t = sim.t_s();
    sim.refine_step(4);
    assert_eq!(sim.t_s(), t);
    assert_eq!(sim.dt_s(), fine_scenario.timing.physics_dt_s);
    while sim.step(&mut controller) == uam_run::sim::Status::Running {}
    assert_eq!(sim.log().rows.len(), fine.log.rows.len());
    // What is left is the coarse method's error over its first 0.2 s, carried on (Heun's RK2:
    // 0.021 mm; as large as the coarse run's own over all 0.6 s, since errors of the hover's
    // oscillation do not add up in one direction): a tenth of the 1 mm bar at most.
    let d = deviation(sim.log(), &fine.log);
    assert!(d.end_effector_m < 1e-4, "{d:?}");
    assert!(d.attitude_rad < 0.02_f64.to_radians(), "{d:?}");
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
    // Every shipped scenario within 1 mm and 0.2 deg (docs/ACCURACY.md, "Where it stands").
    names.par_iter().for_each(|n| check(n, 1e-3, 0.2));
}

/// Over noise seeds 1-10, not only the shipped one: the three scenarios of `cargo test`, the
/// narrower door and the straight box push, each on every seed (docs/ACCURACY.md, "Over noise
/// seeds": the decisions part at a tie on a few of them, and the shadowed comparison holds the
/// bar through the tie).
#[test]
#[ignore = "50 runs at 1/16 ms; CI step 40 runs it"]
fn the_bar_holds_over_noise_seeds() {
    use rayon::prelude::*;
    let cases: Vec<(&str, u64)> = ["cart-42kg", "door-95cm", "wall", "door-85cm", "box-straight"]
        .iter()
        .flat_map(|n| (1..=10).map(move |seed| (*n, seed)))
        .collect();
    cases.par_iter().for_each(|(n, seed)| check_seed(n, Some(*seed), 1e-3, 0.2));
}

/// A tie of the plant itself is shadowed like the controller's: on door-95cm seed 71 the 2 ms and
/// 1/16 ms runs agree within 0.01 mm until the door's hinge friction breaks away, at 23.16 s in the
/// 2 ms run and about 50 ms later in the other (the push 0.002 N apart on its slow rise to the
/// break-away torque); compared row by row they then part by millimetres, across the tie they
/// stay within the bar (docs/ACCURACY.md, "Over noise seeds").
#[test]
#[ignore = "a 30 s door run at 1/16 ms; CI step 40 runs it"]
fn a_break_away_tie_of_the_plant_is_shadowed() {
    let mut s = scenario("door-95cm");
    s.seed = 71;
    let r = shadowed_deviation(&prepare(&s).expect("prepares"), FACTOR, MAX_TIES);
    assert!(r.direct.end_effector_m > 2e-3, "the runs part row by row: {:?}", r.direct);
    assert!(
        r.ties_s.first().is_some_and(|t| (23.1..23.2).contains(t)),
        "the first tie is the door's break-away: {:?}",
        r.ties_s
    );
    check_seed("door-95cm", Some(71), 1e-3, 0.2);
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
