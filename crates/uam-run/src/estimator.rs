//! The runner's side of the estimator: turns the simulator's sensor samples into the controller's
//! measurements.
//!
//! - Attitude: [`uam_control::AttitudeEstimator`] (flight software, its own sample types) on the
//!   samples converted by [`gyro_sample`] and [`mocap_sample`].
//! - CoM and end-effector: the model's kinematics at the measured base pose and encoder angles.
//! - Contact surface: the structure's face and push target rebuilt from the motion-capture pose of
//!   the structure, with the structure's known geometry (as a motion-capture rigid-body model).
//!   The target handed to the controller is where the pad centre touches the face without
//!   penetration: the push target plus one pad radius along the outward normal.

#![allow(non_snake_case)]

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use uam_control::math::Quat;
use uam_control::{GyroSample, MocapSample};
use uam_model::{ConfigVector, Data, RobotParams};
use uam_sim::sensors::{GyroMeasurement, PoseMeasurement};
use uam_sim::structures::{StructureParams, StructureState};

/// The flight software's gyro sample from the simulator's.
#[inline]
pub fn gyro_sample(m: &GyroMeasurement) -> GyroSample {
    GyroSample { t_s: m.t_s, omega_B_rad_s: m.w_B.into() }
}

/// The flight software's motion-capture sample from the simulator's.
#[inline]
pub fn mocap_sample(m: &PoseMeasurement) -> MocapSample {
    let q = m.q_WB;
    MocapSample { t_capture_s: m.t_capture_s, p_W_m: m.p_W.into(), q_WB: [q.w, q.i, q.j, q.k] }
}

/// A `[w, x, y, z]` quaternion of the flight software as nalgebra's (the same numbers).
#[inline]
pub fn unit_quaternion(q: &Quat) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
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

    /// The flight software's `exp` and product give nalgebra's (and the simulator's `so3_exp`)
    /// bit for bit on the series side of the switch (`|theta| < 0.05 rad`: every gyro step below
    /// 50 rad/s at 1 kHz, so the logs from before the estimator moved into uam-control are
    /// reproduced exactly), and to rounding (libm's `sin`/`cos` against std's) above it.
    #[test]
    fn flight_software_exp_is_the_simulators_bit_for_bit() {
        use uam_sim::integrator::so3_exp;
        let q0 = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        for k in 0..4000 {
            let a = k as f64;
            let large = k % 2 == 1;
            let w = Vector3::new((0.37 * a).sin(), (0.11 * a).cos() * 2.0, (0.05 * a).sin() * 0.5)
                * (if large { 6e-2 } else { 2.2e-2 });
            let want = q0 * so3_exp(&w);
            let q = uam_control::math::quat_mul(
                &[q0.w, q0.i, q0.j, q0.k],
                &uam_control::attitude_estimator::so3_exp(&w.into()),
            );
            let got = unit_quaternion(&q);
            for (g, e) in got.coords.iter().zip(want.coords.iter()) {
                if w.norm() < 0.05 {
                    assert_eq!(g.to_bits(), e.to_bits(), "{w:?}");
                } else {
                    assert!((g - e).abs() < 4e-16, "{w:?}: {g} vs {e}");
                }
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
