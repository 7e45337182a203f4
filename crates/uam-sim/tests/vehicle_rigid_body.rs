//! With no arm, the multibody vehicle plant is a rigid body: it must follow a hand-written
//! Newton-Euler model (m a_W = R_WB f_B + m g, J w_dot + w x J w = tau) for the same rotor-thrust
//! history, and closed-form solutions for constant wrenches.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use uam_model::{MAX_ROTORS, RobotParams, VelocityVector};
use uam_sim::integrator::{LieState, Tangent, rk4_step, so3_dexp_inv, so3_retract};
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

/// Hand-written rigid body: position, world velocity, attitude, body rate, rotor speeds.
#[derive(Clone)]
struct Rigid {
    p_W: Vector3<f64>,
    v_W: Vector3<f64>,
    R_WB: UnitQuaternion<f64>,
    w_B: Vector3<f64>,
    rotor: [f64; 4],
}

#[derive(Clone, Copy)]
struct RigidTangent([Vector3<f64>; 4], [f64; 4]);

impl Tangent for RigidTangent {
    fn zero() -> Self {
        RigidTangent([Vector3::zeros(); 4], [0.0; 4])
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        for k in 0..4 {
            self.0[k] += x.0[k] * a;
            self.1[k] += x.1[k] * a;
        }
    }
}

impl LieState for Rigid {
    type Tangent = RigidTangent;
    fn retract(&self, d: &RigidTangent) -> Self {
        let mut r = self.clone();
        r.p_W += d.0[0];
        r.v_W += d.0[1];
        r.R_WB = so3_retract(&self.R_WB, &d.0[2]);
        r.w_B += d.0[3];
        for k in 0..4 {
            r.rotor[k] += d.1[k];
        }
        r
    }
    fn dexp_inv(theta: &RigidTangent, rate: &RigidTangent) -> RigidTangent {
        let mut r = *rate;
        r.0[2] = so3_dexp_inv(&theta.0[2], &rate.0[2]);
        r
    }
}

fn newton_euler(robot: &RobotParams, s: &Rigid, cmd: &[f64; 4]) -> RigidTangent {
    let m = robot.total_mass_kg();
    let j: Matrix3<f64> = robot.base_inertia_kg_m2();
    let mut f = Vector3::zeros();
    let mut tau = Vector3::zeros();
    let mut dr = [0.0; 4];
    for (k, r) in robot.rotors().iter().enumerate() {
        let t = r.k_f * s.rotor[k] * s.rotor[k];
        f.z += t;
        tau += r.position_B_m.cross(&Vector3::new(0.0, 0.0, t));
        tau.z += r.spin.drag_sign() * r.drag_to_thrust_m * t;
        let wc = (cmd[k].clamp(r.thrust_min_n, r.thrust_max_n) / r.k_f).sqrt();
        dr[k] = (wc - s.rotor[k]) / r.time_constant_s;
    }
    let a_W = s.R_WB * f / m - Vector3::new(0.0, 0.0, 9.81);
    let w_dot = j.try_inverse().unwrap() * (tau - s.w_B.cross(&(j * s.w_B)));
    RigidTangent([s.v_W, a_W, s.w_B, w_dot], dr)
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

/// Runs both models for 3 s at step `dt`; returns the differences (position, velocity,
/// attitude, body rate) and the hand model's final state.
fn compare(dt: f64) -> ([f64; 4], Rigid) {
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
    let mut h = Rigid {
        p_W: Vector3::new(0.0, 0.0, 1.0),
        v_W: Vector3::zeros(),
        R_WB: UnitQuaternion::identity(),
        w_B: Vector3::new(0.2, 0.0, -0.4),
        rotor: [w0; 4],
    };
    let mut u = VehicleInput::default();
    for k in 0..(3.0 / dt).round() as usize {
        let t = k as f64 * dt;
        let cmd = command((t / 0.02).floor() * 0.02);
        u.rotor_thrust_cmd_n[..4].copy_from_slice(&cmd);
        s = rk4_step(&s, dt, |x| plant.derivative(x, &u, &[]).unwrap());
        h = rk4_step(&h, dt, |x| newton_euler(&robot, x, &cmd));
    }
    let dp = (s.position_W() - h.p_W).norm();
    let v_W = s.attitude() * Vector3::new(s.v[0], s.v[1], s.v[2]);
    let dv = (v_W - h.v_W).norm();
    let da = s.attitude().angle_to(&h.R_WB);
    let dw = (Vector3::new(s.v[3], s.v[4], s.v[5]) - h.w_B).norm();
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
    println!("after 3 s at 0.5 ms: |dp| {:.2e} m, |dv| {:.2e} m/s", e2[0], e2[1]);
    // The trajectory really moved (tilted and travelled) ...
    assert!(h.R_WB.angle() > 0.3 && (h.p_W - Vector3::new(0.0, 0.0, 1.0)).norm() > 0.5);
    // ... and both models agree: body- vs world-frame velocity coordinates of the same ODE differ
    // only by the RK4 truncation error, which falls ~16x when the step halves.
    assert!(e1.iter().all(|e| *e < 1e-7), "{e1:?}");
    assert!(e1[0] / e2[0] > 10.0 && e1[1] / e2[1] > 10.0, "{e1:?} vs {e2:?}");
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
