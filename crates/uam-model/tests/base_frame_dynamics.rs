//! The base-frame forward dynamics (`forward_dynamics`, one pass in B with a structured solve)
//! against the reference path: CRBA's mass matrix, RNEA's bias with the external forces and the
//! dense `L D L^T` solve, on robots of 0 to 6 joints with skewed axes, rotated joint origins,
//! off-axis centres of mass, products of inertia and servo armature, at random states.
#![allow(non_snake_case)]

mod common;

use common::{Rng, default_robot, urdf_robot};
use nalgebra::Vector3;
use uam_model::forward_dynamics::ldlt_solve;
use uam_model::*;

/// A TOML robot of `n` joints whose geometry and inertias are drawn from `rng` (skewed axes,
/// rotated origins, off-axis CoMs, products of inertia, armature).
fn random_robot(n: usize, rng: &mut Rng) -> RobotParams {
    random_robot_with(n, rng, false)
}

/// [`random_robot`], or with `elementary` every joint about `+-e_k` (`k` and the sign drawn) with
/// an identity origin rotation, as the shipped robot's (which a two-joint robot's dynamics
/// takes a written-out pass for).
fn random_robot_with(n: usize, rng: &mut Rng, elementary: bool) -> RobotParams {
    let mut t = String::from(
        "name = \"random\"\n[base]\nmass_kg = 2.2\ninertia_kg_m2 = { xx = 0.031, yy = 0.027, zz = 0.052, xy = 0.001, xz = -0.0007, yz = 0.0004 }\n",
    );
    for k in 0..n {
        let mut u = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let (ox, oy, oz) = (u(-0.15, 0.15), u(-0.1, 0.1), u(-0.12, 0.05));
        let (rr, rp, ry) = (u(-0.6, 0.6), u(-0.6, 0.6), u(-0.6, 0.6));
        let (mut ax, mut ay, mut az) = (u(-1.0, 1.0), u(-1.0, 1.0), u(0.2, 1.0));
        let (kk, sign) = (u(0.0, 3.0) as usize, if u(-1.0, 1.0) < 0.0 { -1.0 } else { 1.0 });
        let mass = u(0.05, 0.4);
        let (rr, rp, ry) = if elementary { (0.0, 0.0, 0.0) } else { (rr, rp, ry) };
        if elementary {
            [ax, ay, az] = [0, 1, 2].map(|i| if i == kk { sign } else { 0.0 });
        }
        let (cx, cy, cz) = (u(-0.1, 0.2), u(-0.05, 0.05), u(-0.05, 0.05));
        let d = u(1e-5, 1e-3);
        t += &format!(
            "[[joints]]\nname = \"j{k}\"\norigin_xyz_m = [{ox}, {oy}, {oz}]\norigin_rpy_rad = [{rr}, {rp}, {ry}]\naxis = [{ax}, {ay}, {az}]\nlink = {{ mass_kg = {mass}, com_m = [{cx}, {cy}, {cz}], inertia_kg_m2 = {{ xx = {}, yy = {}, zz = {}, xy = {}, xz = {}, yz = {} }} }}\n",
            2.0 * d,
            2.2 * d,
            2.5 * d,
            0.1 * d,
            -0.05 * d,
            0.08 * d
        );
    }
    t += "[[rotors]]\nposition_m = [0.17, -0.17, 0.0]\nspin = \"ccw\"\nthrust_coefficient_n_s2_per_rad2 = 2.0e-5\ndrag_to_thrust_m = 0.016\nthrust_min_n = 0.0\nthrust_max_n = 20.0\ntime_constant_s = 0.03\n";
    for k in 0..n {
        let arm = 0.001 * (k as f64 + 1.0);
        t += &format!(
            "[[servos]]\nposition_gain_per_s = 50.0\nvelocity_gain_n_m_s_per_rad = 0.85\ntorque_limit_n_m = 4.1\nspeed_limit_rad_s = 4.8\narmature_kg_m2 = {arm}\n"
        );
    }
    t += &format!("[end_effector]\nlink = {n}\noffset_m = [0.1, 0.0, 0.0]\npad_radius_m = 0.03\n");
    RobotParams::from_toml_str(&t).unwrap()
}

/// The reference: `M^-1 (tau - (C v + g - J^T f_ext))` by CRBA, RNEA and the dense `L D L^T`.
fn reference(
    robot: &RobotParams,
    q: &ConfigVector,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
) -> VelocityVector {
    let mut d = Data::new();
    let m = mass_matrix(robot, &mut d, q);
    let h = inverse_dynamics(robot, &mut d, q, v, &VelocityVector::zeros(), ext).unwrap();
    ldlt_solve(&m, &(tau - h), robot.nv()).unwrap()
}

fn check_robot(robot: &RobotParams, rng: &mut Rng, states: usize) {
    let mut d = Data::new();
    let n = robot.n_joints();
    for _ in 0..states {
        let (q, v) = rng.state(robot);
        let mut tau = VelocityVector::zeros();
        for k in 0..robot.nv() {
            tau[k] = rng.uniform(-5.0, 5.0);
        }
        tau[2] += 25.0;
        // Forces on the last link, the base and (when there is one) the first link (a force on a
        // body the robot does not have is an error: `external_force_on_a_missing_link_is_an_error`).
        let mut ext = vec![
            ExternalForce::at_point(
                n,
                Vector3::new(rng.uniform(-1.0, 1.0), 0.2, 0.5),
                Vector3::new(-5.0, rng.uniform(-2.0, 2.0), 1.5),
            ),
            ExternalForce {
                link: 0,
                point_W: Vector3::new(-1.0, 0.4, 0.1),
                force_W: Vector3::new(0.5, 2.0, -1.5),
                torque_W: Vector3::new(0.1, -0.2, 0.3),
            },
        ];
        if n > 0 {
            ext.push(ExternalForce {
                link: 1,
                point_W: Vector3::new(0.3, -0.6, 0.9),
                force_W: Vector3::new(-1.0, 0.7, 2.0),
                torque_W: Vector3::new(0.05, 0.02, -0.04),
            });
        }
        let want = reference(robot, &q, &v, &tau, &ext);
        let got = forward_dynamics(robot, &mut d, &q, &v, &tau, &ext).unwrap();
        let err = (got - want).norm();
        assert!(err <= 1e-12 * want.norm(), "{n} joints: |error| {err:e} vs |a| {}", want.norm());
        assert_eq!(got.rows(robot.nv(), MAX_NV - robot.nv()).norm(), 0.0);
        // The kinematics-sharing entry point gives the same bits.
        forward_kinematics(robot, &mut d, &q);
        let again = forward_dynamics_on_kinematics(robot, &mut d, &v, &tau, &ext, GRAVITY_M_S2);
        assert_eq!(again, Ok(got));
    }
}

#[test]
fn base_frame_forward_dynamics_matches_crba_rnea_ldlt_for_0_to_6_joints() {
    let mut rng = Rng(71);
    for n in 0..=MAX_JOINTS {
        for _ in 0..4 {
            let robot = random_robot(n, &mut rng);
            check_robot(&robot, &mut rng, 25);
        }
    }
}

/// Robots of two joints about coordinate axes with identity origin rotations (every axis pair
/// and sign is drawn): the written-out pass equals the reference.
#[test]
fn elementary_two_joint_forward_dynamics_matches_crba_rnea_ldlt() {
    let mut rng = Rng(75);
    for _ in 0..60 {
        let robot = random_robot_with(2, &mut rng, true);
        check_robot(&robot, &mut rng, 25);
    }
}

#[test]
fn base_frame_forward_dynamics_matches_reference_on_shipped_robots() {
    let mut rng = Rng(72);
    check_robot(&default_robot(), &mut rng, 200);
    check_robot(&urdf_robot(), &mut rng, 200);
}

#[test]
fn base_frame_forward_dynamics_rejects_non_finite_configurations() {
    let mut rng = Rng(73);
    let robot = urdf_robot();
    let mut d = Data::new();
    let (q, v) = rng.state(&robot);
    let tau = VelocityVector::zeros();
    assert!(forward_dynamics(&robot, &mut d, &q, &v, &tau, &[]).is_ok());
    for k in 0..robot.nq() {
        let mut bad = q;
        bad[k] = f64::NAN;
        // M depends on the joint angles only: a NaN angle makes it indefinite (an error); a NaN
        // attitude reaches the result through gravity (non-finite, checked by the caller); the
        // position does not enter without external forces.
        let a = forward_dynamics(&robot, &mut d, &bad, &v, &tau, &[]);
        match k {
            0..3 => assert!(a.is_ok_and(|a| a.iter().all(|x| x.is_finite())), "q[{k}]"),
            3..7 => assert!(a.is_ok_and(|a| a.iter().any(|x| !x.is_finite())), "q[{k}]"),
            _ => assert_eq!(a, Err(DynamicsError::NotPositiveDefinite), "q[{k}]"),
        }
    }
}

/// A force on a body the robot does not have is an error from every entry point (it used to be
/// dropped silently), and a force on the last body is accepted.
#[test]
fn external_force_on_a_missing_link_is_an_error() {
    let mut rng = Rng(74);
    let robot = urdf_robot();
    let nb = robot.n_bodies();
    let mut d = Data::new();
    let (q, v) = rng.state(&robot);
    let tau = VelocityVector::zeros();
    let z = VelocityVector::zeros();
    let f = Vector3::new(1.0, 2.0, -3.0);
    let ok = [ExternalForce::at_point(nb - 1, Vector3::zeros(), f)];
    assert!(forward_dynamics(&robot, &mut d, &q, &v, &tau, &ok).is_ok());
    assert!(inverse_dynamics(&robot, &mut d, &q, &v, &z, &ok).is_ok());
    for link in [nb, nb + 1, usize::MAX] {
        let bad = [ok[0], ExternalForce::at_point(link, Vector3::zeros(), f)];
        let want = Err(DynamicsError::LinkOutOfRange { link, n_bodies: nb });
        assert_eq!(forward_dynamics(&robot, &mut d, &q, &v, &tau, &bad), want);
        forward_kinematics(&robot, &mut d, &q);
        let on_kin = forward_dynamics_on_kinematics(&robot, &mut d, &v, &tau, &bad, GRAVITY_M_S2);
        assert_eq!(on_kin, want);
        assert_eq!(inverse_dynamics(&robot, &mut d, &q, &v, &z, &bad), want);
        let msg = DynamicsError::LinkOutOfRange { link, n_bodies: nb }.to_string();
        assert!(msg.contains(&link.to_string()), "{msg}");
    }
}
