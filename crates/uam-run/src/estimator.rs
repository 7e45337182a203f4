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
#[derive(Debug, Clone)]
pub struct AttitudeEstimator {
    history: [GyroMeasurement; GYRO_HISTORY],
    head: usize,
    len: usize,
    gyro_dt_s: f64,
    base: Option<PoseMeasurement>,
    estimate: Option<UnitQuaternion<f64>>,
}

impl AttitudeEstimator {
    /// An estimator for a gyro sampled every `gyro_dt_s`.
    pub fn new(gyro_dt_s: f64) -> Self {
        let zero = GyroMeasurement { t_s: f64::NEG_INFINITY, w_B: Vector3::zeros() };
        Self {
            history: [zero; GYRO_HISTORY],
            head: 0,
            len: 0,
            gyro_dt_s,
            base: None,
            estimate: None,
        }
    }

    /// Adds a gyro sample (times increasing) and propagates the estimate by one gyro period.
    pub fn add_gyro(&mut self, m: GyroMeasurement) {
        self.history[self.head] = m;
        self.head = (self.head + 1) % GYRO_HISTORY;
        self.len = (self.len + 1).min(GYRO_HISTORY);
        if let Some(q) = self.estimate {
            self.estimate = Some(q * so3_exp(&(m.w_B * self.gyro_dt_s)));
        }
    }

    /// Sets the newest delivered motion-capture sample (if it is new) and re-propagates from it.
    pub fn set_mocap(&mut self, m: PoseMeasurement) {
        if self.base.is_some_and(|b| b.t_capture_s == m.t_capture_s) {
            return;
        }
        self.base = Some(m);
        let mut q = m.q_WB;
        for k in (1..=self.len).rev() {
            let g = self.history[(self.head + GYRO_HISTORY - k) % GYRO_HISTORY];
            if g.t_s >= m.t_capture_s {
                q *= so3_exp(&(g.w_B * self.gyro_dt_s));
            }
        }
        self.estimate = Some(q);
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
        (self.len > 0).then(|| self.history[(self.head + GYRO_HISTORY - 1) % GYRO_HISTORY])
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
        // Ten gyro periods after the capture: yaw 0.01 rad.
        let yaw = euler_zyx(&e.attitude().unwrap())[2];
        assert!((yaw - 0.01).abs() < 1e-12, "{yaw}");
        e.add_gyro(GyroMeasurement { t_s: 0.010, w_B: w });
        assert!((euler_zyx(&e.attitude().unwrap())[2] - 0.011).abs() < 1e-12);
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
