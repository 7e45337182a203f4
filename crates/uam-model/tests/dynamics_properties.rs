//! Properties of the multibody algorithms that would fail if the physics were wrong: M symmetric
//! positive definite, CRBA against RNEA, forward against inverse dynamics, the external-force path
//! against the Jacobian, the Jacobian against finite differences, the power balance, gravity.
#![allow(non_snake_case)]

mod common;

use common::{Rng, default_robot, integrate_q, urdf_robot};
use nalgebra::Vector3;
use uam_model::*;

fn robots() -> Vec<RobotParams> {
    vec![default_robot(), urdf_robot()]
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea_columns() {
    let mut rng = Rng(1);
    for robot in robots() {
        let mut d = Data::new();
        let nv = robot.nv();
        for _ in 0..100 {
            let (q, _) = rng.state(&robot);
            let m = mass_matrix(&robot, &mut d, &q);
            let active = m.view((0, 0), (nv, nv)).into_owned();
            assert!((&active - active.transpose()).norm() < 1e-14 * active.norm());
            let eig = active.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "not PD: {eig}");
            // Columns past nv are unused.
            assert_eq!(m.view((0, nv), (MAX_NV, MAX_NV - nv)).norm(), 0.0);
            // CRBA vs RNEA: M e_i = ID(q, 0, e_i) - g(q).
            let g = gravity(&robot, &mut d, &q);
            for i in 0..nv {
                let mut e = VelocityVector::zeros();
                e[i] = 1.0;
                let col = inverse_dynamics(&robot, &mut d, &q, &VelocityVector::zeros(), &e, &[])
                    .unwrap()
                    - g;
                assert!((col - m.column(i)).norm() < 1e-12 * m.norm(), "column {i}");
            }
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics_with_external_forces() {
    let mut rng = Rng(2);
    for robot in robots() {
        let mut d = Data::new();
        for _ in 0..50 {
            let (q, v) = rng.state(&robot);
            let mut tau = VelocityVector::zeros();
            for k in 0..robot.nv() {
                tau[k] = rng.uniform(-5.0, 5.0);
            }
            let link = robot.n_joints();
            let ext = [
                ExternalForce::at_point(
                    link,
                    Vector3::new(0.3, -0.2, 0.5),
                    Vector3::new(3.0, -1.0, 2.0),
                ),
                ExternalForce {
                    link: 0,
                    point_W: Vector3::new(-1.0, 0.4, 0.1),
                    force_W: Vector3::new(0.5, 2.0, -1.5),
                    torque_W: Vector3::new(0.1, -0.2, 0.3),
                },
            ];
            let a = forward_dynamics(&robot, &mut d, &q, &v, &tau, &ext).unwrap();
            let back = inverse_dynamics(&robot, &mut d, &q, &v, &a, &ext).unwrap();
            assert!((back - tau).norm() < 1e-10 * (1.0 + tau.norm()), "{}", (back - tau).norm());
        }
    }
}

#[test]
fn external_force_enters_as_jacobian_transpose_and_jacobian_matches_finite_differences() {
    let mut rng = Rng(3);
    for robot in robots() {
        let mut d = Data::new();
        let nv = robot.nv();
        for _ in 0..30 {
            let (q, v) = rng.state(&robot);
            let link = robot.n_joints();
            forward_kinematics(&robot, &mut d, &q);
            let x = *d.link_pose_W(link);
            let point_W = x.pos + x.rot * Vector3::new(0.1, -0.05, 0.02);
            let f_W = Vector3::new(1.5, -2.0, 0.7);
            let j = point_jacobian_W(&robot, &d, link, &point_W);
            let jt_f = j.fixed_rows::<3>(0).transpose() * f_W;
            let z = VelocityVector::zeros();
            let g = gravity(&robot, &mut d, &q);
            let with = inverse_dynamics(
                &robot,
                &mut d,
                &q,
                &z,
                &z,
                &[ExternalForce::at_point(link, point_W, f_W)],
            )
            .unwrap();
            assert!(((g - with) - jt_f).norm() < 1e-12 * (1.0 + jt_f.norm()));
            // Jacobian times v equals the point velocity, and the finite-difference rate of the point.
            update_kinematics(&robot, &mut d, &q, &v);
            let vel = point_velocity_W(&d, link, &point_W);
            assert!((j.fixed_rows::<3>(0) * v - vel).norm() < 1e-12 * (1.0 + vel.norm()));
            let r_L = x.rot.transpose() * (point_W - x.pos);
            let at = |eps: f64, d: &mut Data| {
                forward_kinematics(&robot, d, &integrate_q(&q, &v, eps, robot.n_joints()));
                let x = d.link_pose_W(link);
                x.pos + x.rot * r_L
            };
            let h = 1e-6;
            let fd = (at(h, &mut d) - at(-h, &mut d)) / (2.0 * h);
            assert!((fd - vel).norm() < 1e-7 * (1.0 + vel.norm()), "{fd} vs {vel}");
            // The end-effector Jacobian is the pad point's.
            forward_kinematics(&robot, &mut d, &q);
            let ee = robot.end_effector();
            let xe = *d.link_pose_W(ee.link);
            let je = end_effector_jacobian_W(&robot, &d);
            let jp = point_jacobian_W(&robot, &d, ee.link, &(xe.pos + xe.rot * ee.offset_m));
            assert_eq!(je, jp);
            assert_eq!(je.columns(nv, MAX_NV - nv).norm(), 0.0);
        }
    }
}

#[test]
fn power_balance_kinetic_energy_rate_equals_v_dot_tau_minus_gravity() {
    // dT/dt = v^T M v_dot + 1/2 v^T M_dot v = v^T (tau - g) (the bias's C v does no work).
    let mut rng = Rng(4);
    for robot in robots() {
        let mut d = Data::new();
        for _ in 0..30 {
            let (q, v) = rng.state(&robot);
            let mut tau = VelocityVector::zeros();
            for k in 0..robot.nv() {
                tau[k] = rng.uniform(-3.0, 3.0);
            }
            let a = forward_dynamics(&robot, &mut d, &q, &v, &tau, &[]).unwrap();
            let g = gravity(&robot, &mut d, &q);
            let power = v.dot(&(tau - g));
            let mut ke = |eps: f64| {
                let qe = integrate_q(&q, &v, eps, robot.n_joints());
                let ve = v + a * eps;
                update_kinematics(&robot, &mut d, &qe, &ve);
                kinetic_energy_J(&robot, &d)
            };
            let h = 1e-5;
            let rate = (ke(h) - ke(-h)) / (2.0 * h);
            assert!((rate - power).abs() < 1e-6 * (1.0 + power.abs()), "{rate} vs {power}");
            // And kinetic energy is 1/2 v^T M v.
            update_kinematics(&robot, &mut d, &q, &v);
            let t = kinetic_energy_J(&robot, &d);
            let m = mass_matrix(&robot, &mut d, &q);
            assert!((t - 0.5 * v.dot(&(m * v))).abs() < 1e-12 * (1.0 + t));
        }
    }
}

#[test]
fn gravity_is_weight_at_the_centre_of_mass_and_momentum_is_m_v_com() {
    let mut rng = Rng(5);
    for robot in robots() {
        let mut d = Data::new();
        for _ in 0..30 {
            let (q, v) = rng.state(&robot);
            let g = gravity(&robot, &mut d, &q);
            forward_kinematics(&robot, &mut d, &q);
            let base = *d.link_pose_W(0);
            let w_W = Vector3::new(0.0, 0.0, robot.total_mass_kg() * GRAVITY_M_S2);
            // Base rows: the weight (reversed) in B, and its moment about B's origin.
            let f_B = base.rot.transpose() * w_W;
            let c = com_position_W(&robot, &d);
            let m_B = base.rot.transpose() * (c - base.pos).cross(&w_W);
            assert!((Vector3::new(g[0], g[1], g[2]) - f_B).norm() < 1e-12 * w_W.norm());
            assert!((Vector3::new(g[3], g[4], g[5]) - m_B).norm() < 1e-12 * w_W.norm());
            update_kinematics(&robot, &mut d, &q, &v);
            let (p, _) = momentum_W(&robot, &d);
            assert!(
                (p - com_velocity_W(&robot, &d) * robot.total_mass_kg()).norm()
                    < 1e-12 * (1.0 + p.norm())
            );
        }
    }
}

#[test]
fn default_robot_numbers() {
    let r = default_robot();
    assert_eq!((r.n_joints(), r.nq(), r.nv(), r.rotors().len(), r.servos().len()), (2, 9, 8, 4, 2));
    assert!((r.total_mass_kg() - 2.51).abs() < 1e-12);
    assert!(r.summary().contains("s500-2dof: 2 joints (nq 9, nv 8), total mass 2.510 kg, 4 rotors (max thrust 80.0 N, thrust/weight 3.25)"), "{}", r.summary());
    assert!((r.base_mass_kg() - 2.3).abs() < 1e-12);
    assert!(
        (r.base_inertia_kg_m2()
            - nalgebra::Matrix3::from_diagonal(&Vector3::new(0.03, 0.03, 0.05)))
        .norm()
            < 1e-15
    );
    for rot in r.rotors() {
        assert!((rot.position_B_m.norm() - 0.24).abs() < 1e-5);
        assert_eq!((rot.thrust_min_n, rot.thrust_max_n, rot.time_constant_s), (0.0, 20.0, 0.03));
        assert_eq!(rot.drag_to_thrust_m, 0.016);
    }
    // At q = 0 the pad is 0.10 + 0.05 + 0.30 = 0.45 m ahead of B's origin (docs/MODEL.md: "about
    // 0.45 m ahead"), at joint 1's height, 0.05 m below it.
    let mut d = Data::new();
    let mut q = ConfigVector::zeros();
    q[6] = 1.0;
    update_kinematics(&r, &mut d, &q, &VelocityVector::zeros());
    let e = end_effector_state(&r, &d);
    assert!((e.p_WE - Vector3::new(0.45, 0.0, -0.05)).norm() < 1e-15, "{}", e.p_WE);
    assert_eq!(r.end_effector().pad_radius_m, 0.03);
    // Joint 1 (about x_B) at +90 deg: the arm lies along joint 1's axis, so the pad stays put.
    q[7] = std::f64::consts::FRAC_PI_2;
    update_kinematics(&r, &mut d, &q, &VelocityVector::zeros());
    let e = end_effector_state(&r, &d);
    assert!((e.p_WE - Vector3::new(0.45, 0.0, -0.05)).norm() < 1e-12, "{}", e.p_WE);
    // Joint 2 (about y) at +90 deg takes x to -z: the pad hangs 0.30 m below joint 2 at x = 0.15.
    q[7] = 0.0;
    q[8] = std::f64::consts::FRAC_PI_2;
    update_kinematics(&r, &mut d, &q, &VelocityVector::zeros());
    let e = end_effector_state(&r, &d);
    assert!((e.p_WE - Vector3::new(0.15, 0.0, -0.35)).norm() < 1e-12, "{}", e.p_WE);
    // The servos' armature sits on the joint diagonal of M only.
    let m = mass_matrix(&r, &mut d, &q);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/s500-2dof.toml"
    ))
    .unwrap();
    let bare = RobotParams::from_toml_str(&text.replace("armature_kg_m2 = 0.005", "")).unwrap();
    let m0 = mass_matrix(&bare, &mut d, &q);
    let diff = m - m0;
    assert!((diff[(6, 6)] - 0.005).abs() < 1e-15 && (diff[(7, 7)] - 0.005).abs() < 1e-15);
    assert!(diff.abs().sum() - 0.010 < 1e-15);
}
