//! The runner's state estimator: turns sensor samples into the controller's measurements.
//!
//! - Attitude: the newest delivered motion-capture attitude, propagated forward to the present with
//!   the gyro samples taken after its capture (`R <- R exp(w_B dt)`), so the attitude loop sees a
//!   fresh attitude despite the motion-capture latency. The gyro bias is not removed (the plant's
//!   truth is hidden; motion capture bounds the drift).
//! - CoM and end-effector: the model's kinematics at the measured base pose and encoder angles.
//! - Contact surface: the structure's face and push target rebuilt from the motion-capture pose of
//!   the structure, with the structure's known geometry (as a motion-capture rigid-body model).
//!   The target handed to the controller is where the pad centre touches the face without
//!   penetration: the push target plus one pad radius along the outward normal.

#![allow(non_snake_case)]

use nalgebra::{UnitQuaternion, Vector3};
use uam_model::{ConfigVector, Data, RobotParams};
use uam_sim::integrator::so3_exp;
use uam_sim::sensors::{GyroMeasurement, PoseMeasurement};
use uam_sim::structures::{StructureParams, StructureState};

/// How many gyro samples the estimator keeps (covers latencies up to 64 gyro periods).
pub const GYRO_HISTORY: usize = 64;

/// Attitude estimate from delayed motion capture and the gyro.
///
/// Each gyro sample's rate is held (zero-order hold) from its sample time until the next sample's;
/// the estimate is the attitude at the newest gyro sample's time (or at the capture time if no
/// sample is newer). The newest sample's rate is not integrated until the next sample arrives:
/// integrating it at once would put the estimate one gyro period ahead of the present.
#[derive(Debug, Clone)]
pub struct AttitudeEstimator {
    history: [GyroMeasurement; GYRO_HISTORY],
    head: usize,
    len: usize,
    base: Option<PoseMeasurement>,
    estimate: Option<UnitQuaternion<f64>>,
    /// The time the estimate refers to \[s\].
    estimate_t_s: f64,
}

impl AttitudeEstimator {
    /// An estimator for a gyro sampled every `gyro_dt_s` (the sample times themselves set the
    /// integration intervals; the period is kept for the interface).
    pub fn new(gyro_dt_s: f64) -> Self {
        let _ = gyro_dt_s;
        let zero = GyroMeasurement { t_s: f64::NEG_INFINITY, w_B: Vector3::zeros() };
        Self {
            history: [zero; GYRO_HISTORY],
            head: 0,
            len: 0,
            base: None,
            estimate: None,
            estimate_t_s: f64::NEG_INFINITY,
        }
    }

    /// The `k`-th newest gyro sample (`k = 1` is the newest), `k <= len`.
    fn nth_newest(&self, k: usize) -> GyroMeasurement {
        self.history[(self.head + GYRO_HISTORY - k) % GYRO_HISTORY]
    }

    /// Adds a gyro sample (times increasing) and propagates the estimate to its time with the
    /// previous sample's rate.
    pub fn add_gyro(&mut self, m: GyroMeasurement) {
        let prev = self.gyro();
        self.history[self.head] = m;
        self.head = (self.head + 1) % GYRO_HISTORY;
        self.len = (self.len + 1).min(GYRO_HISTORY);
        if let (Some(q), Some(p)) = (self.estimate, prev) {
            let h = m.t_s - self.estimate_t_s.max(p.t_s);
            if h > 0.0 {
                self.estimate = Some(q * so3_exp(&(p.w_B * h)));
                self.estimate_t_s = m.t_s;
            }
        }
    }

    /// Sets the newest delivered motion-capture sample (if it is new) and re-propagates from it to
    /// the newest gyro sample's time.
    pub fn set_mocap(&mut self, m: PoseMeasurement) {
        if self.base.is_some_and(|b| b.t_capture_s == m.t_capture_s) {
            return;
        }
        self.base = Some(m);
        let mut q = m.q_WB;
        let mut t = m.t_capture_s;
        // Sample k holds from its time to the next (newer) sample's time; the newest holds nothing.
        for k in (2..=self.len).rev() {
            let (g, next) = (self.nth_newest(k), self.nth_newest(k - 1));
            let h = next.t_s - g.t_s.max(t);
            if h > 0.0 {
                q *= so3_exp(&(g.w_B * h));
                t = next.t_s;
            }
        }
        self.estimate = Some(q);
        self.estimate_t_s = t;
    }

    /// The attitude estimate `R_WB`, once motion capture has delivered.
    pub fn attitude(&self) -> Option<UnitQuaternion<f64>> {
        self.estimate
    }

    /// The newest motion-capture sample.
    pub fn mocap(&self) -> Option<PoseMeasurement> {
        self.base
    }

    /// The newest gyro sample.
    pub fn gyro(&self) -> Option<GyroMeasurement> {
        (self.len > 0).then(|| self.nth_newest(1))
    }

    /// The time the attitude estimate refers to \[s\]: the newest gyro sample's (or the capture
    /// time if no gyro sample is newer).
    pub fn attitude_time_s(&self) -> Option<f64> {
        self.estimate.map(|_| self.estimate_t_s)
    }
}

/// ZYX Euler angles `[roll, pitch, yaw]` of `R = Rz(yaw) Ry(pitch) Rx(roll)` \[rad\].
pub fn euler_zyx(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (r, p, y) = q.euler_angles();
    [r, p, y]
}

/// Whole-system CoM and pad centre in W from a base pose and joint angles (the model's kinematics).
pub fn com_and_pad_W(
    robot: &RobotParams,
    data: &mut Data,
    p_WB: &Vector3<f64>,
    q_WB: &UnitQuaternion<f64>,
    joints_rad: &[f64],
) -> (Vector3<f64>, Vector3<f64>) {
    let mut q = ConfigVector::zeros();
    q[0] = p_WB.x;
    q[1] = p_WB.y;
    q[2] = p_WB.z;
    q[3] = q_WB.i;
    q[4] = q_WB.j;
    q[5] = q_WB.k;
    q[6] = q_WB.w;
    for (j, a) in joints_rad.iter().take(robot.n_joints()).enumerate() {
        q[7 + j] = *a;
    }
    uam_model::forward_kinematics(robot, data, &q);
    let ee = robot.end_effector();
    let x = data.link_pose_W(ee.link);
    (uam_model::com_position_W(robot, data), x.pos + x.rot * ee.offset_m)
}

/// The structure state implied by a motion-capture pose of its body frame (see
/// [`StructureParams::pose_W`]): cart `[x, y, yaw]`, door opening angle, wall nothing.
pub fn structure_state_from_pose(params: &StructureParams, m: &PoseMeasurement) -> StructureState {
    let yaw = euler_zyx(&m.q_WB)[2];
    let mut s = StructureState::default();
    match params {
        StructureParams::Wall(_) => {}
        StructureParams::Cart(_) => s.q = [m.p_W.x, m.p_W.y, yaw],
        StructureParams::Door(d) => s.q[0] = wrap(yaw - d.closed_yaw_rad),
    }
    s
}

/// The controller's view of the surface from a structure state: the point where the pad centre
/// touches the face at zero penetration [m, W] and the yaw of the face's inward normal \[rad\].
pub fn surface_target(
    params: &StructureParams,
    s: &StructureState,
    pad_radius_m: f64,
) -> (Vector3<f64>, f64) {
    let face = params.face(s);
    let n = face.normal_W;
    (params.push_target_W(s) + n * pad_radius_m, (-n.y).atan2(-n.x))
}

/// Wraps an angle to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a - t * (a / t).round();
    if r <= -std::f64::consts::PI { r + t } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagation_recovers_a_constant_rotation_despite_latency() {
        // True attitude: yaw rate 1 rad/s from identity. Gyro at 1 kHz; mocap captured at t = 0.
        let w = Vector3::new(0.0, 0.0, 1.0);
        let mut e = AttitudeEstimator::new(0.001);
        for k in 0..10 {
            e.add_gyro(GyroMeasurement { t_s: k as f64 * 0.001, w_B: w });
        }
        e.set_mocap(PoseMeasurement {
            t_capture_s: 0.0,
            p_W: Vector3::zeros(),
            q_WB: UnitQuaternion::identity(),
        });
        // The newest gyro sample is at 9 ms: the estimate is the attitude at 9 ms, yaw 0.009 rad.
        let yaw = euler_zyx(&e.attitude().unwrap())[2];
        assert!((yaw - 0.009).abs() < 1e-12, "{yaw}");
        assert!((e.attitude_time_s().unwrap() - 0.009).abs() < 1e-15);
        e.add_gyro(GyroMeasurement { t_s: 0.010, w_B: w });
        assert!((euler_zyx(&e.attitude().unwrap())[2] - 0.010).abs() < 1e-12);
    }

    /// The estimate is the attitude at the present (the newest gyro sample's time), not one gyro
    /// period ahead: with a varying rate `w(t) = a t` the true yaw is `a t^2 / 2`, and the
    /// zero-order-hold estimate at `t` is `a dt^2 n (n - 1) / 2` (samples `0..n-1` each held one
    /// period), for every latency and for captures between gyro samples.
    #[test]
    fn estimate_is_at_the_newest_gyro_time_not_one_period_ahead() {
        let (a, dt) = (2.0, 0.001);
        for n in [5usize, 12, 40] {
            for capture_k in [0.0, 1.0, 2.5] {
                let mut e = AttitudeEstimator::new(dt);
                for k in 0..=n {
                    let t = k as f64 * dt;
                    e.add_gyro(GyroMeasurement { t_s: t, w_B: Vector3::new(0.0, 0.0, a * t) });
                }
                // The capture's attitude is the truth under the same hold at its time.
                let t_c = capture_k * dt;
                let k_c = capture_k.floor();
                let yaw_c = a * dt * dt * k_c * (k_c - 1.0) / 2.0 + a * k_c * dt * (t_c - k_c * dt);
                e.set_mocap(PoseMeasurement {
                    t_capture_s: t_c,
                    p_W: Vector3::zeros(),
                    q_WB: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_c),
                });
                let t_now = n as f64 * dt;
                let expect = a * dt * dt * (n * (n - 1)) as f64 / 2.0;
                let yaw = euler_zyx(&e.attitude().unwrap())[2];
                assert!((yaw - expect).abs() < 1e-12, "n {n}, t_c {t_c}: {yaw} vs {expect}");
                assert!((e.attitude_time_s().unwrap() - t_now).abs() < 1e-15);
                // One more sample: the estimate follows it to its time.
                let t1 = t_now + dt;
                e.add_gyro(GyroMeasurement { t_s: t1, w_B: Vector3::new(0.0, 0.0, a * t1) });
                let expect1 = expect + a * t_now * dt;
                let yaw1 = euler_zyx(&e.attitude().unwrap())[2];
                assert!((yaw1 - expect1).abs() < 1e-12, "{yaw1} vs {expect1}");
            }
        }
    }

    #[test]
    fn euler_matches_zyx_convention() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let e = euler_zyx(&q);
        assert!(
            (e[0] - 0.1).abs() < 1e-12 && (e[1] + 0.2).abs() < 1e-12 && (e[2] - 0.3).abs() < 1e-12
        );
        // R = Rz Ry Rx: the body x axis has world z component -sin(pitch).
        let x_B = q * Vector3::x();
        assert!((x_B.z - 0.2f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn wrap_is_into_minus_pi_pi() {
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
