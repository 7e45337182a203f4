//! With no arm, the multibody vehicle plant is a rigid body: it must follow a hand-written
//! Newton-Euler model (m a_W = R_WB f_B + m g, J w_dot + w x J w = tau) for the same rotor-thrust
//! history, integrated apart from the crate (plain quaternion RK4 at a 20x finer step), and
//! closed-form solutions for constant wrenches.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use uam_model::{MAX_ROTORS, RobotParams, VelocityVector};
use uam_sim::integrator::rk4_step;
use uam_sim::rotor;
use uam_sim::vehicle::{VehicleInput, VehiclePlant, VehicleState};

/// The default robot's base and rotors with no arm.
fn quad() -> RobotParams {
    let text = include_str!("../../../robots/s500-2dof.toml");
    let a = text.find("[[joints]]").unwrap();
    let b = text.find("# Rotors").unwrap();
    let c = text.find("# Dynamixel").unwrap();
    let d = text.find("# End-effector").unwrap();
    let t = format!("{}{}{}", &text[..a], &text[b..c], &text[d..]).replace("link = 2", "link = 0");
    RobotParams::from_toml_str(&t).unwrap()
}

/// The reference, written apart from the crate's integrator (no Lie-group retraction, no dexp):
/// plain RK4 on the flat 17-vector `[p_W, v_W, q = (w, x, y, z), w_B, rotor speeds]` of the
/// Newton-Euler ODE, `q_dot = q (0, w_B) / 2`, the quaternion renormalised after each step.
type Flat = [f64; 17];

/// `R(q) v` for a quaternion `q = (w, x, y, z)` (normalised here).
fn rotate(q: &[f64], v: Vector3<f64>) -> Vector3<f64> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    let r = Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    );
    r * v
}

fn newton_euler(robot: &RobotParams, y: &Flat, cmd: &[f64; 4]) -> Flat {
    let m = robot.total_mass_kg();
    let j: Matrix3<f64> = robot.base_inertia_kg_m2();
    let w_B = Vector3::new(y[10], y[11], y[12]);
    let mut f = Vector3::zeros();
    let mut tau = Vector3::zeros();
    let mut d = [0.0; 17];
    for (k, r) in robot.rotors().iter().enumerate() {
        let t = r.k_f * y[13 + k] * y[13 + k];
        f.z += t;
        tau += r.position_B_m.cross(&Vector3::new(0.0, 0.0, t));
        tau.z += r.spin.drag_sign() * r.drag_to_thrust_m * t;
        let wc = (cmd[k].clamp(r.thrust_min_n, r.thrust_max_n) / r.k_f).sqrt();
        d[13 + k] = (wc - y[13 + k]) / r.time_constant_s;
    }
    let a_W = rotate(&y[6..10], f) / m - Vector3::new(0.0, 0.0, 9.81);
    let w_dot = j.try_inverse().unwrap() * (tau - w_B.cross(&(j * w_B)));
    let (qw, qx, qy, qz) = (y[6], y[7], y[8], y[9]);
    let (wx, wy, wz) = (w_B.x, w_B.y, w_B.z);
    d[..3].copy_from_slice(&[y[3], y[4], y[5]]);
    d[3..6].copy_from_slice(a_W.as_slice());
    d[6] = 0.5 * (-qx * wx - qy * wy - qz * wz);
    d[7] = 0.5 * (qw * wx + qy * wz - qz * wy);
    d[8] = 0.5 * (qw * wy - qx * wz + qz * wx);
    d[9] = 0.5 * (qw * wz + qx * wy - qy * wx);
    d[10..13].copy_from_slice(w_dot.as_slice());
    d
}

fn flat_rk4(robot: &RobotParams, y: &Flat, h: f64, cmd: &[f64; 4]) -> Flat {
    let add = |a: &Flat, k: &Flat, c: f64| -> Flat { std::array::from_fn(|i| a[i] + c * k[i]) };
    let k1 = newton_euler(robot, y, cmd);
    let k2 = newton_euler(robot, &add(y, &k1, h / 2.0), cmd);
    let k3 = newton_euler(robot, &add(y, &k2, h / 2.0), cmd);
    let k4 = newton_euler(robot, &add(y, &k3, h), cmd);
    let mut out: Flat =
        std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    let n = (out[6..10].iter().map(|x| x * x).sum::<f64>()).sqrt();
    out[6..10].iter_mut().for_each(|x| *x /= n);
    out
}

/// A thrust history that tilts, spins and climbs: piecewise constant over 20 ms.
fn command(t: f64) -> [f64; 4] {
    let base = 6.5;
    [
        base + 1.5 * (3.0 * t).sin(),
        base - 1.0 * (2.0 * t).cos(),
        base + 0.8 * (5.0 * t).sin(),
        base + 0.5 * (1.3 * t).cos() - 0.3,
    ]
}

/// The reference's step: 1/20 ms, 20 and 10 times finer than the plant's two, so its own RK4
/// error (about h^4) is 1e-5 of theirs.
const REFERENCE_DT_S: f64 = 5e-5;

/// The thrust history's command at time `t` (held over 20 ms).
fn held_command(t: f64) -> [f64; 4] {
    command((t / 0.02 + 1e-9).floor() * 0.02)
}

/// The reference's state after 3 s.
fn reference(robot: &RobotParams, w0: f64) -> Flat {
    let mut y = [0.0; 17];
    y[2] = 1.0;
    y[6] = 1.0;
    y[10] = 0.2; // initial body rate
    y[12] = -0.4;
    y[13..17].fill(w0);
    for k in 0..(3.0 / REFERENCE_DT_S).round() as usize {
        y = flat_rk4(robot, &y, REFERENCE_DT_S, &held_command(k as f64 * REFERENCE_DT_S));
    }
    y
}

/// Runs the plant for 3 s at step `dt`; returns its differences from the reference (position,
/// velocity, attitude, body rate) and the reference's final state.
fn compare(dt: f64) -> ([f64; 4], Flat) {
    let robot = quad();
    assert_eq!(robot.nv(), 6);
    let mut plant = VehiclePlant::new(robot.clone());
    let w0 = rotor::speed_for_thrust_rad_s(&robot.rotors()[0], 6.0);
    let mut s = VehicleState {
        q: Default::default(),
        v: VelocityVector::zeros(),
        rotor_speed_rad_s: [0.0; MAX_ROTORS],
    };
    s.q[6] = 1.0;
    s.q[2] = 1.0;
    s.v[3] = 0.2; // initial body rate
    s.v[5] = -0.4;
    s.rotor_speed_rad_s[..4].copy_from_slice(&[w0; 4]);
    let mut u = VehicleInput::default();
    for k in 0..(3.0 / dt).round() as usize {
        let cmd = held_command(k as f64 * dt);
        u.rotor_thrust_cmd_n[..4].copy_from_slice(&cmd);
        s = rk4_step(&s, dt, |x| plant.derivative(x, &u, &[]).unwrap());
    }
    let h = reference(&robot, w0);
    let p_W = Vector3::new(h[0], h[1], h[2]);
    let v_ref = Vector3::new(h[3], h[4], h[5]);
    let q_ref = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(h[6], h[7], h[8], h[9]));
    let dp = (s.position_W() - p_W).norm();
    let v_W = s.attitude() * Vector3::new(s.v[0], s.v[1], s.v[2]);
    let dv = (v_W - v_ref).norm();
    let da = s.attitude().angle_to(&q_ref);
    let dw = (Vector3::new(s.v[3], s.v[4], s.v[5]) - Vector3::new(h[10], h[11], h[12])).norm();
    ([dp, dv, da, dw], h)
}

#[test]
fn multibody_without_arm_follows_hand_written_newton_euler() {
    let (e1, h) = compare(1e-3);
    let (e2, _) = compare(5e-4);
    println!(
        "after 3 s at 1 ms: |dp| {:.2e} m, |dv| {:.2e} m/s, attitude {:.2e} rad, |dw| {:.2e} rad/s",
        e1[0], e1[1], e1[2], e1[3]
    );
    println!(
        "after 3 s at 0.5 ms: |dp| {:.2e} m, |dv| {:.2e} m/s, attitude {:.2e} rad, |dw| {:.2e} rad/s",
        e2[0], e2[1], e2[2], e2[3]
    );
    // The trajectory really moved (tilted and travelled) ...
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(h[6], h[7], h[8], h[9]));
    assert!(q.angle() > 0.3 && (Vector3::new(h[0], h[1], h[2] - 1.0)).norm() > 0.5);
    // ... and the plant converges on the independent reference at RK4's order: its error is
    // small at 1 ms and falls ~16x (over 10x asserted) when the step halves.
    assert!(e1.iter().all(|e| *e < 1e-7), "{e1:?}");
    for i in 0..4 {
        assert!(e1[i] / e2[i] > 10.0, "{i}: {e1:?} vs {e2:?}");
    }
}

#[test]
fn constant_wrenches_match_closed_form() {
    let robot = quad();
    let m = robot.total_mass_kg();
    let izz = robot.base_inertia_kg_m2()[(2, 2)];
    let mut plant = VehiclePlant::new(robot);
    let mut s = VehicleState {
        q: Default::default(),
        v: VelocityVector::zeros(),
        rotor_speed_rad_s: [0.0; MAX_ROTORS],
    };
    s.q[6] = 1.0;
    // Thrust 30 N along z_B and yaw torque 0.2 N m from rest: z = (F/m - g) t^2 / 2,
    // yaw = tau t^2 / (2 I_zz) (a principal axis, so no gyroscopic coupling).
    let mut tau = VelocityVector::zeros();
    tau[2] = 30.0;
    tau[5] = 0.2;
    let dt = 1e-3;
    for _ in 0..2000 {
        s = rk4_step(&s, dt, |x| plant.multibody_derivative(x, &tau, &[]).unwrap());
    }
    let t: f64 = 2.0;
    let z = 0.5 * (30.0 / m - 9.81) * t * t;
    let yaw = 0.2 * t * t / (2.0 * izz);
    let (_, _, got_yaw) = s.attitude().euler_angles();
    let wrapped = (got_yaw - yaw).rem_euclid(2.0 * std::f64::consts::PI);
    let dyaw = wrapped.min(2.0 * std::f64::consts::PI - wrapped);
    assert!(
        (s.q[2] - z).abs() < 1e-10 && s.q[0].abs() < 1e-12 && s.q[1].abs() < 1e-12,
        "z {} vs {z}",
        s.q[2]
    );
    assert!(dyaw < 1e-9, "yaw error {dyaw}");
}
