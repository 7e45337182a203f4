//! The attitude loop (P on a quaternion error -> rate PID -> tau_0 through the nominal model (6)) and
//! the attitude channels of the fully-actuated DOB (22), on a rigid-body toy plant.

mod common;

use common::rigid_body::{RigidBody, angle_between};
use uam_control::attitude::{AttitudeGains, AttitudeLoop, torque_from_angular_acceleration};
use uam_control::dob_fully_actuated::{
    AttitudeDob, AttitudeDobParams, FullyActuatedChannelParams, NominalAttitudeModel,
};
use uam_control::math::{
    Vec3, euler_rate_matrix, euler_rate_matrix_dot, mat3_mul_vec, quat_from_euler,
};
use uam_control::q_filter::QFilterParams;
use uam_control::saturation::SmoothSaturation;

const J_NOM: Vec3 = [0.03, 0.03, 0.05];
const SUBSTEPS: usize = 4;

fn gains(ki: f64) -> AttitudeGains {
    AttitudeGains {
        kp_per_s: [6.0, 6.0, 3.0],
        rate_kp_per_s: [20.0, 20.0, 8.0],
        rate_ki_per_s2: [ki, ki, ki],
        rate_kd: [0.0; 3],
        rate_integral_limit_rad_s2: 10.0,
        max_rate_rad_s: [4.0, 4.0, 2.0],
    }
}

/// Runs the loop on a body of inertia `j_true` with disturbance torque `tau_d`, returning the Euler
/// trajectory, the final body and the final DOB estimate (Euler-acceleration units).
fn run(
    start: Vec3,
    goal: Vec3,
    j_true: Vec3,
    tau_d: Vec3,
    eps_f: Option<f64>,
    ki: f64,
    h: f64,
    t_end: f64,
) -> (Vec<Vec3>, RigidBody, Vec3) {
    let g = gains(ki);
    let lambda = J_NOM[0].min(J_NOM[1]).min(J_NOM[2]).sqrt();
    let dob_p = eps_f.map(|eps| AttitudeDobParams {
        channel: FullyActuatedChannelParams {
            filter: QFilterParams::new(1.0, 2.0, eps, h).unwrap(),
            saturation: SmoothSaturation::new(40.0 * lambda, 60.0 * lambda).unwrap(),
            lambda,
        },
        inertia_kg_m2: J_NOM,
        rate_from_gyro: false,
    });
    let mut dob = AttitudeDob::new();
    let mut lp = AttitudeLoop::new();
    let mut body = RigidBody { q: quat_from_euler(&start), w: [0.0; 3], j: j_true };
    let q_r = quat_from_euler(&goal);
    let mut traj = Vec::new();
    let mut d_hat = [0.0; 3];
    for _ in 0..((t_end / h) as usize) {
        let e = body.euler();
        traj.push(e);
        let out = lp.update(&g, h, &body.q, &q_r, &body.w);
        let mut tau = torque_from_angular_acceleration(&J_NOM, &body.w, &out.alpha_B_rad_s2);
        if let Some(p) = &dob_p {
            let model = NominalAttitudeModel::new(&J_NOM, &e, &body.w);
            let c = dob.update(p, &e, &model);
            for i in 0..3 {
                tau[i] += c.torque_correction_n_m[i];
                d_hat[i] = -c.channels[i].u / lambda;
            }
            dob.commit(p, &model, &tau);
        }
        let total = [tau[0] + tau_d[0], tau[1] + tau_d[1], tau[2] + tau_d[2]];
        for _ in 0..SUBSTEPS {
            body.step(&total, h / SUBSTEPS as f64);
        }
    }
    (traj, body, d_hat)
}

/// The identity behind `tau_0`: `G_f_bar^-1 (v - F_f_bar)` with `v = Q^-1 (alpha - Q_dot phi_dot)`
/// equals `J alpha + w x J w` (checked through the DOB's nominal-model pieces).
#[test]
fn nominal_torque_identity() {
    let e = [0.4, -0.3, 1.2];
    let w = [0.7, -1.3, 0.4];
    let alpha = [2.0, -5.0, 1.5];
    let m = NominalAttitudeModel::new(&J_NOM, &e, &w);
    let qdot = euler_rate_matrix_dot(&e, &m.euler_rate_rad_s);
    let qd_ed = mat3_mul_vec(&qdot, &m.euler_rate_rad_s);
    let v =
        mat3_mul_vec(&m.q_inv, &[alpha[0] - qd_ed[0], alpha[1] - qd_ed[1], alpha[2] - qd_ed[2]]);
    let tau_paper = m.g_inv_times(
        &J_NOM,
        &[v[0] - m.f_bar_rad_s2[0], v[1] - m.f_bar_rad_s2[1], v[2] - m.f_bar_rad_s2[2]],
    );
    let tau = torque_from_angular_acceleration(&J_NOM, &w, &alpha);
    for i in 0..3 {
        assert!((tau[i] - tau_paper[i]).abs() < 1e-12, "{tau:?} vs {tau_paper:?}");
    }
    // And omega = Q phi_dot.
    let back = mat3_mul_vec(&euler_rate_matrix(&e), &m.euler_rate_rad_s);
    for i in 0..3 {
        assert!((back[i] - w[i]).abs() < 1e-12);
    }
}

/// GIVEN a constant torque disturbance and a 30 % inertia error, WHEN the attitude DOB runs with
/// eps_f = 0.08, 0.04, 0.02, 0.01 s at 1 kHz, THEN the attitude converges to the goal, the estimate to the
/// lumped disturbance `Q^-1 J^-1 tau_d`, and sup_t |phi - phi_nominal| falls monotonically with eps_f.
#[test]
fn fully_actuated_dob_recovers_nominal_response() {
    let h = 0.001;
    let start = [0.0, 0.0, 0.0];
    let goal = [0.3, -0.2, 0.5];
    let j_true = [1.3 * J_NOM[0], 1.3 * J_NOM[1], 1.3 * J_NOM[2]];
    let tau_d = [0.3, -0.2, 0.1];
    let (nominal, _, _) = run(start, goal, J_NOM, [0.0; 3], None, 0.0, h, 3.0);
    let sup = |a: &[Vec3]| {
        a.iter()
            .zip(&nominal)
            .map(|(x, y)| (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max)
    };
    let (without, _, _) = run(start, goal, j_true, tau_d, None, 0.0, h, 3.0);
    let without = sup(&without);
    println!("no DOB: sup|phi - phi_nom| = {without:.4} rad");
    let mut prev = f64::INFINITY;
    for eps in [0.08, 0.04, 0.02, 0.01] {
        let (traj, body, d_hat) = run(start, goal, j_true, tau_d, Some(eps), 0.0, h, 3.0);
        let dev = sup(&traj);
        let e = body.euler();
        let qi = uam_control::math::euler_rate_matrix_inv(&e);
        let d_true =
            mat3_mul_vec(&qi, &[tau_d[0] / J_NOM[0], tau_d[1] / J_NOM[1], tau_d[2] / J_NOM[2]]);
        let est_err = (0..3).map(|i| (d_hat[i] - d_true[i]).abs()).fold(0.0, f64::max);
        let goal_err = angle_between(&body.q, &quat_from_euler(&goal));
        println!(
            "eps_f = {eps:5} s: sup|phi - phi_nom| = {dev:.5} rad, |d_hat - d| = {est_err:.2e} rad/s^2, final error {goal_err:.1e} rad"
        );
        assert!(dev < prev, "deviation must fall with eps_f");
        assert!(dev < without, "DOB must beat no DOB");
        assert!(
            goal_err < 1e-4 && est_err < 1e-3 * d_true.iter().map(|x| x.abs()).fold(0.0, f64::max)
        );
        prev = dev;
    }
    assert!(prev < 0.2 * without, "eps_f = 0.01 s must recover the nominal response closely");
}

fn attitude_set() -> Vec<Vec3> {
    let d = std::f64::consts::PI / 180.0;
    [
        [0.0, 0.0, 0.0],
        [90.0, 0.0, 0.0],
        [0.0, 80.0, 0.0],
        [0.0, 0.0, 180.0],
        [179.0, 0.0, 0.0],
        [-45.0, 60.0, -120.0],
        [150.0, -60.0, 90.0],
        [30.0, -30.0, 45.0],
    ]
    .iter()
    .map(|e| [e[0] * d, e[1] * d, e[2] * d])
    .collect()
}

/// GIVEN every pair of 8 start/goal attitudes (including upside down, 180 deg yaw and 80 deg pitch),
/// WHEN the P-PID runs at 250 Hz on the rigid body, THEN it converges to the goal (PX4's 8x8 test).
#[test]
fn attitude_loop_converges_from_every_start_to_every_goal() {
    let set = attitude_set();
    for s in &set {
        for g in &set {
            let (_, body, _) = run(*s, *g, J_NOM, [0.0; 3], None, 5.0, 0.004, 8.0);
            let err = angle_between(&body.q, &quat_from_euler(g));
            assert!(err < 1e-3, "start {s:?} goal {g:?}: error {err} rad");
            assert!(body.w.iter().all(|w| w.abs() < 1e-2));
        }
    }
}

/// GIVEN a constant torque disturbance, WHEN the attitude DOB runs at 250 Hz (default eps_f = 0.03 s)
/// from every pair of moderate attitudes (|pitch| <= 60 deg), THEN it converges without integral action.
#[test]
fn attitude_dob_converges_from_moderate_attitudes_at_250_hz() {
    let set: Vec<Vec3> = attitude_set().into_iter().filter(|e| e[1].abs() <= 1.05).collect();
    for s in &set {
        for g in &set {
            let (_, body, _) =
                run(*s, *g, [0.039, 0.039, 0.065], [0.2, -0.1, 0.05], Some(0.03), 0.0, 0.004, 10.0);
            let err = angle_between(&body.q, &quat_from_euler(g));
            assert!(err < 1e-3, "start {s:?} goal {g:?}: error {err} rad");
        }
    }
}
