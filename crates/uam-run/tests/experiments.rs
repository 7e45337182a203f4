//! The five experiment files: shared calibration, timing of the loops, and the start at rest.

use std::path::{Path, PathBuf};
use uam_run::Scenario;
use uam_run::runner::{Setup, prepare, run_setup};
use uam_sim::contact::ContactParams;
use uam_sim::structures::{CartParams, DoorParams, StructureParams};

fn file(id: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{id}.toml"))
}

fn setup(id: &str) -> Setup {
    prepare(&Scenario::from_file(&file(id)).unwrap()).unwrap()
}

/// Calibration honesty: friction and contact values are the simulator's documented defaults, the
/// same in every experiment; only mass, lever arm and placement differ.
#[test]
fn every_experiment_shares_the_friction_and_contact_calibration() {
    let cart0 = CartParams::default();
    let door0 = DoorParams::default();
    let mut controller = None;
    for id in ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"] {
        let s = setup(id);
        assert_eq!(s.contact, ContactParams::default(), "{id}");
        match &s.structure {
            StructureParams::Cart(c) => {
                assert_eq!(
                    (c.mu_static, c.mu_rolling, c.viscous_n_s_per_m, c.v_stick_m_s),
                    (cart0.mu_static, cart0.mu_rolling, cart0.viscous_n_s_per_m, cart0.v_stick_m_s),
                    "{id}"
                );
                assert_eq!(
                    (c.length_m, c.width_m, c.face_center_height_m),
                    (cart0.length_m, cart0.width_m, cart0.face_center_height_m)
                );
            }
            StructureParams::Door(d) => {
                assert_eq!(
                    (
                        d.hinge_friction_n_m,
                        d.hinge_breakaway_ratio,
                        d.hinge_viscous_n_m_s_per_rad,
                        d.closer_stiffness_n_m_per_rad,
                        d.inertia_kg_m2
                    ),
                    (
                        door0.hinge_friction_n_m,
                        door0.hinge_breakaway_ratio,
                        door0.hinge_viscous_n_m_s_per_rad,
                        door0.closer_stiffness_n_m_per_rad,
                        door0.inertia_kg_m2
                    ),
                    "{id}"
                );
            }
            _ => {} // the wall (no friction)
        }
        // The controller configuration is the same too (apart from the structure kind).
        let mut c = s.controller.config;
        c.reference.structure = Default::default();
        if let Some(c0) = controller {
            assert_eq!(c, c0, "{id}: controller configuration differs");
        }
        controller = Some(c);
    }
    let masses: Vec<f64> = ["cart-33kg", "cart-42kg"]
        .iter()
        .map(|id| match setup(id).structure {
            StructureParams::Cart(c) => c.mass_kg,
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(masses, [33.0, 42.0]);
}

/// Multi-rate schedule: one log row per position-loop tick, from the first tick with a
/// motion-capture sample (delivered after its 7 ms latency) to the end.
#[test]
fn one_log_row_per_position_tick() {
    let mut s = setup("cart-33kg");
    s.n_steps = (2.0 / s.scenario.timing.physics_dt_s).round() as u64; // 2 s
    let r = run_setup(&s, &mut |_| {});
    assert!(r.outcome.is_completed());
    let rows = &r.log.rows;
    assert_eq!(rows.len(), 200, "ticks at 0.01, 0.02, ..., 2.00 s");
    assert!((rows[0].t_s - 0.01).abs() < 1e-12);
    for w in rows.windows(2) {
        assert!((w[1].t_s - w[0].t_s - 0.01).abs() < 1e-9);
    }
}

/// The run starts hovering at rest: over the first 0.5 s (before the approach has moved it much),
/// the roll stays within a degree of level and the pitch within 4 deg (a start-up transient
/// beside a reference under 1 deg: measured on cart-33kg, the recommended `dob` 3.4 deg at
/// 0.22 s, the printed `dob-paper` 2.5 deg at 0.18 s), and the altitude goes only from where it starts
/// towards its reference (the pad starts 5 cm above the 0.9 m contact height, to which the
/// altitude reference brings it): never more than 2 cm outside the band between the two, i.e. no
/// overshoot and no sag. (A 6 cm band around the start, which this replaces, only restated the 5 cm
/// the reference asks for.)
#[test]
fn the_run_starts_hovering_at_rest() {
    let mut s = setup("cart-33kg");
    s.n_steps = (0.5 / s.scenario.timing.physics_dt_s).round() as u64; // 0.5 s
    let r = run_setup(&s, &mut |_| {});
    let z0 = r.log.rows[0].pe_z_m;
    for row in &r.log.rows {
        assert!(
            row.roll_rad.abs() < 1f64.to_radians() && row.pitch_rad.abs() < 4f64.to_radians(),
            "t = {}: {row:?}",
            row.t_s
        );
        let (lo, hi) = (z0.min(row.pe_ref_z_m), z0.max(row.pe_ref_z_m));
        assert!(
            row.pe_z_m > lo - 0.02 && row.pe_z_m < hi + 0.02,
            "t = {}: z {} outside [{lo}, {hi}] +- 2 cm",
            row.t_s,
            row.pe_z_m
        );
        assert_eq!(row.in_contact, 0);
    }
    // And it does move towards the reference (the band is not met by standing still).
    let last = r.log.rows.last().unwrap();
    assert!(
        (last.pe_z_m - last.pe_ref_z_m).abs() < (z0 - last.pe_ref_z_m).abs(),
        "z {} -> {}, reference {}",
        z0,
        last.pe_z_m,
        last.pe_ref_z_m
    );
}

/// The contact force in the log is the plant's (truth), and the controller's horizontal DOB
/// estimates it: while pushing the 33 kg cart the estimate's error is well below the force.
#[test]
fn horizontal_dob_estimates_the_contact_force() {
    let s = setup("cart-33kg");
    let r = run_setup(&s, &mut |_| {});
    let err = r.summary.dob_force_error_rms_n.unwrap();
    assert!(r.summary.max_contact_force_n > 10.0);
    let push = r.summary.mean_push_force_moving_n.unwrap();
    println!("DOB force error RMS {err:.3} N, mean push while moving {push:.3} N");
    // Measured 2.50 N of 9.48 N (26 %).
    assert!(err < 0.3 * push, "DOB force error {err} N against a {push} N push");
    // Same sign and scale: the estimate regressed on the truth while pushing has a slope near 1.
    let push: Vec<_> = r.log.rows.iter().filter(|row| row.in_contact == 1).collect();
    let sxy: f64 = push.iter().map(|row| row.d_u_hat_x_m_s2 * row.d_u_true_x_m_s2).sum();
    let sxx: f64 = push.iter().map(|row| row.d_u_true_x_m_s2 * row.d_u_true_x_m_s2).sum();
    let slope = sxy / sxx;
    println!("estimate/truth slope {slope:.3}");
    assert!((SLOPE_LO..SLOPE_HI).contains(&slope), "estimate/truth slope {slope}");
}

/// Plant apart from flight software: the estimator's kinematics (CoM and pad from the measured pose
/// and encoders) use the robot the flight software knows (`nominal_robot`), not the simulated
/// truth. A nominal robot whose arm link is 50 g heavier (a wrong CoM estimate) changes the run; a
/// heavier TRUE link with the nominal robot unchanged changes it too (different physics), and
/// neither touches the other's field.
#[test]
fn the_estimator_uses_the_nominal_robot_not_the_true_one() {
    let heavier_link = || {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/s500-2dof.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let text = text.replacen("mass_kg = 0.12", "mass_kg = 0.17", 1);
        uam_model::RobotParams::from_toml_str(&text).unwrap()
    };
    let mut base = setup("cart-33kg");
    base.n_steps = 3000;
    let r0 = run_setup(&base, &mut |_| {});
    let mut wrong_nominal = base.clone();
    wrong_nominal.nominal_robot = heavier_link();
    let r1 = run_setup(&wrong_nominal, &mut |_| {});
    let mut wrong_truth = base.clone();
    wrong_truth.robot = heavier_link();
    let r2 = run_setup(&wrong_truth, &mut |_| {});
    let pc =
        |r: &uam_run::runner::RunResult| r.log.rows.iter().map(|x| x.pc_x_m).collect::<Vec<_>>();
    assert_ne!(pc(&r0), pc(&r1), "the nominal robot must reach the estimator");
    assert_ne!(pc(&r0), pc(&r2));
    assert_ne!(pc(&r1), pc(&r2));
    // Same inputs, same result.
    assert_eq!(pc(&r0), pc(&run_setup(&base, &mut |_| {})));
}

/// The DOB's estimate regressed on the true disturbance while pushing: its slope's range
/// (measured 0.797: the Q-filtered estimate lags the rising push).
const SLOPE_LO: f64 = 0.7;
const SLOPE_HI: f64 = 0.9;
