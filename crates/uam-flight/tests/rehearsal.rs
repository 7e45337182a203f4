//! `uam run` and an in-process rehearsal of the same scenario and seed (the PX4 emulator with the
//! paper's inner loop, `uam fly`'s companion running the paper's position loop on the emulator's
//! odometry) agree: same outcome, structure displacement (door angle) within 10 %, peak tilt
//! within 3 deg; a run that ends in a loss of control ends the same way in the rehearsal.

use std::path::Path;
use uam_flight::emulator::InnerLoop;
use uam_flight::rehearsal::{rehearse, rehearse_with_link};
use uam_run::Scenario;
use uam_run::runner::{prepare, run_setup};

fn scenario(name: &str, extra: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap() + extra;
    Scenario::from_str_at(&text, &path).unwrap()
}

/// The scenario's own seed and five others: the agreement is a property of the two paths,
/// not of one noise draw.
const SEEDS: [Option<u64>; 6] = [None, Some(1), Some(2), Some(3), Some(4), Some(5)];

fn same_flight(name: &str) {
    for seed in SEEDS {
        let mut sc = scenario(name, "");
        if let Some(s) = seed {
            sc.seed = s;
        }
        same_flight_seed(&sc);
    }
}

fn same_flight_seed(sc: &Scenario) {
    let name = format!("{} seed {}", sc.name, sc.seed);
    let setup = prepare(sc).unwrap();
    let run = run_setup(&setup, &mut |_| {});
    let r = rehearse(&setup, InnerLoop::Dob, sc.duration_s + 60.0);
    let (a, b) = (&run.summary, &r.run.summary);
    eprintln!(
        "{name}: run {} disp {:?} door {:?} tilt {:.2}; rehearsal {} disp {:?} door {:?} tilt {:.2}; companion {:?}",
        a.outcome,
        a.structure_displacement_m,
        a.door_angle_deg,
        a.max_tilt_deg,
        b.outcome,
        b.structure_displacement_m,
        b.door_angle_deg,
        b.max_tilt_deg,
        r.companion
    );
    eprintln!(
        "{name}: companion ticks {:?}, rows {} vs {}",
        r.fly.ticks(),
        run.log.rows.len(),
        r.run.log.rows.len()
    );
    assert_eq!(
        r.companion,
        Ok(()),
        "{name}: the companion lands and disarms: {:?}",
        r.vehicle.events
    );
    assert_eq!(
        std::mem::discriminant(&run.outcome),
        std::mem::discriminant(&r.run.outcome),
        "{name}: {:?} vs {:?}",
        run.outcome,
        r.run.outcome
    );
    let close = |x: f64, y: f64| (x - y).abs() <= 0.1 * x.abs();
    match (a.structure_displacement_m, b.structure_displacement_m) {
        (Some(x), Some(y)) => assert!(close(x, y), "{name}: displacement {x} vs {y}"),
        (None, None) => {}
        other => panic!("{name}: {other:?}"),
    }
    match (a.door_angle_deg, b.door_angle_deg) {
        (Some(x), Some(y)) => assert!(close(x, y), "{name}: door angle {x} vs {y}"),
        (None, None) => {}
        other => panic!("{name}: {other:?}"),
    }
    assert!(
        (a.max_tilt_deg - b.max_tilt_deg).abs() <= 3.0,
        "{name}: tilt {} vs {}",
        a.max_tilt_deg,
        b.max_tilt_deg
    );
}

#[test]
fn cart_42kg_same_outcome_in_run_and_rehearsal() {
    same_flight("cart-42kg");
}

#[test]
fn door_95cm_same_outcome_in_run_and_rehearsal() {
    same_flight("door-95cm");
}

/// The time in a loss-of-control message (`... at t = 10.58 s ...`) \[s\].
fn judged_at_s(msg: &str) -> f64 {
    let rest = msg.split(" at t = ").nth(1).unwrap_or_else(|| panic!("no time in {msg}"));
    rest.split(' ').next().unwrap().parse().unwrap()
}

/// A scenario `uam run` ends with a loss of control (the heading limit tightened below what the
/// door's push turns the vehicle by): the companion, judging the same rule on its own odometry
/// (motion capture, not the truth), names it within 0.3 s of `uam run`'s instant, stops pushing,
/// lands and ends the flight with that error. (Its back-off then keeps the simulator's own judge,
/// on the truth, from seeing the limit crossed, or not: either outcome is the same rule.)
#[test]
fn loss_of_control_is_judged_alike() {
    let sc = scenario("door-95cm", "\n[end]\nmax_heading_error_deg = 2.0\n");
    let setup = prepare(&sc).unwrap();
    let run = run_setup(&setup, &mut |_| {});
    let r = rehearse(&setup, InnerLoop::Dob, sc.duration_s + 60.0);
    eprintln!("run {:?}; rehearsal {:?}; companion {:?}", run.outcome, r.run.outcome, r.companion);
    let uam_run::Outcome::HeadingLost { t_s, .. } = run.outcome else {
        panic!("uam run: {:?}", run.outcome)
    };
    assert!(
        r.run.outcome.is_completed()
            || matches!(r.run.outcome, uam_run::Outcome::HeadingLost { .. }),
        "{:?}",
        r.run.outcome
    );
    let err = r.companion.clone().expect_err("a lost heading is not a flight that went well");
    assert!(err.starts_with("loss of control: heading"), "{err}");
    assert!(err.ends_with("then landed and disarmed"), "{err}");
    assert!((judged_at_s(&err) - t_s).abs() < 0.3, "{err} vs uam run at {t_s} s");
}

/// The companion's tilt rule: with the scenario's run-ending tilt at 10 deg (the push tilts the
/// vehicle by more), the companion sees it in its odometry within 0.3 s of `uam run`'s instant,
/// stops pushing, lands, and its result is the loss of control.
#[test]
fn the_companion_judges_the_tilt_on_its_own_odometry() {
    let sc = scenario("cart-42kg", "\n[end]\nmax_tilt_deg = 10.0\n");
    let setup = prepare(&sc).unwrap();
    let run = run_setup(&setup, &mut |_| {});
    let uam_run::Outcome::TiltExceeded { t_s, .. } = run.outcome else {
        panic!("uam run: {:?}", run.outcome)
    };
    let r = rehearse(&setup, InnerLoop::Dob, sc.duration_s + 60.0);
    let err = r.companion.clone().expect_err("the tilt limit ends the flight with an error");
    eprintln!("uam run at {t_s} s; companion: {err}");
    assert!(err.starts_with("loss of control: tilt"), "{err}");
    assert!((judged_at_s(&err) - t_s).abs() < 0.3, "{err} vs uam run at {t_s} s");
}

/// The companion's stale-input failsafe: the structure's motion capture stops 1 s into the
/// pushing task (the link delivers nothing more from its component); within the companion's
/// 0.2 s limit it stops pushing, backs off, holds and lands, and its result names the stale
/// structure pose; the vehicle is not lost (no loss-of-control outcome over the whole flight).
#[test]
fn stale_structure_pose_triggers_the_failsafe() {
    let sc = scenario("cart-42kg", "");
    let setup = prepare(&sc).unwrap();
    let structure = uam_mavlink::px4::MOCAP_COMPONENT_ID;
    let mut task_start = None;
    let r =
        rehearse_with_link(&setup, InnerLoop::Dob, sc.duration_s + 60.0, |t, cid, _, in_task| {
            if in_task && task_start.is_none() {
                task_start = Some(t);
            }
            !(cid == structure && task_start.is_some_and(|t0| t > t0 + 1.0))
        });
    let t0 = task_start.expect("the task started");
    let err = r.companion.clone().expect_err("the failsafe ends the flight with an error");
    assert!(err.contains("structure pose") && err.contains("stale"), "{err}");
    let (ticks, _) = r.fly.ticks();
    assert!(ticks > 0, "the task ran before the failsafe");
    eprintln!("failsafe after task start {t0:.2} s: {err}; flight outcome {:?}", r.flight.outcome);
    assert!(r.flight.outcome.is_completed(), "{:?}", r.flight.outcome);
}
