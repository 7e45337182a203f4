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

/// ZYX Euler angles `[roll, pitch, yaw]` of `R = Rz(yaw) Ry(pitch) Rx(roll)` \[rad\]: nalgebra's
/// `UnitQuaternion::euler_angles`, bit for bit ([`euler_zyx_cos_pitch`]).
#[inline]
pub fn euler_zyx(q: &UnitQuaternion<f64>) -> [f64; 3] {
    euler_zyx_cos_pitch(q).0
}

/// The rotation matrix entries the ZYX angles read, `[r00, r01, r02, r10, r20, r21, r22]`, by
/// nalgebra's `to_rotation_matrix` operations (the same products and sums in the same order).
#[inline]
fn zyx_entries(q: &UnitQuaternion<f64>) -> [f64; 7] {
    let (i, j, k, w) = (q.i, q.j, q.k, q.w);
    let (ww, ii, jj, kk) = (w * w, i * i, j * j, k * k);
    let ij = i * j * 2.0;
    let wk = w * k * 2.0;
    let wj = w * j * 2.0;
    let ik = i * k * 2.0;
    let jk = j * k * 2.0;
    let wi = w * i * 2.0;
    [ww + ii - jj - kk, ij - wk, wj + ik, wk + ij, ik - wj, wi + jk, ww - ii - jj + kk]
}

/// [`euler_zyx`] and the cosine of its pitch (`pitch.cos()` bit for bit, which the conversion
/// computes anyway): nalgebra's `Rotation3::euler_angles` on the entries of its `to_rotation_matrix`,
/// the same operations in the same order (the unused four entries and the matrix not built), so
/// the same numbers bit for bit. A rotation about the vertical alone (`r20 = +-0`, the planar
/// structures) skips the arc sine and the cosine: `asin(+-0) = +-0` and `cos(-+0) = 1` exactly,
/// so dividing by it changes nothing and the angles are the same numbers.
#[inline]
pub fn euler_zyx_cos_pitch(q: &UnitQuaternion<f64>) -> ([f64; 3], f64) {
    let [r00, r01, r02, r10, r20, r21, r22] = zyx_entries(q);
    if r20 == 0.0 {
        return ([r21.atan2(r22), -r20, r10.atan2(r00)], 1.0);
    }
    if r20.abs() < 1.0 {
        let pitch = -r20.asin();
        let c = pitch.cos();
        let roll = (r21 / c).atan2(r22 / c);
        let yaw = (r10 / c).atan2(r00 / c);
        ([roll, pitch, yaw], c)
    } else if r20 <= -1.0 {
        let pitch = std::f64::consts::FRAC_PI_2;
        ([r01.atan2(r02), pitch, 0.0], pitch.cos())
    } else {
        let pitch = -std::f64::consts::FRAC_PI_2;
        ([-(r01.atan2(-r02)), pitch, 0.0], pitch.cos())
    }
}

/// The yaw of [`euler_zyx`] alone (the same number bit for bit; the roll's arc tangent not taken).
#[inline]
pub fn yaw_zyx(q: &UnitQuaternion<f64>) -> f64 {
    let [r00, _, _, r10, r20, _, _] = zyx_entries(q);
    if r20 == 0.0 {
        r10.atan2(r00)
    } else if r20.abs() < 1.0 {
        let c = (-r20.asin()).cos();
        (r10 / c).atan2(r00 / c)
    } else {
        0.0
    }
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

    /// The same number, or both NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// `euler_zyx`, its pitch cosine and `yaw_zyx` are nalgebra's `euler_angles` (and
    /// `pitch.cos()`) bit for bit: random unit quaternions, quaternions off unit length by up to
    /// 1e-6 (an estimate's), attitudes within 1e-12..1e-3 rad of gimbal lock and at it (`|r20| >=
    /// 1`), rotations about the vertical alone (the `r20 = 0` shortcut) and non-finite ones.
    #[test]
    fn euler_is_nalgebras_bit_for_bit() {
        let mut rng = uam_sim::noise::NoiseRng::new(27, 0);
        let mut quats = Vec::new();
        for k in 0..200_000 {
            let c = [
                rng.standard_normal(),
                rng.standard_normal(),
                rng.standard_normal(),
                rng.standard_normal(),
            ];
            let q = match k % 5 {
                0 => UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3])),
                1 => {
                    let q =
                        UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3]));
                    let s = 1.0 + 1e-6 * (2.0 * rng.uniform() - 1.0);
                    UnitQuaternion::new_unchecked(q.into_inner() * s)
                }
                2 => {
                    // Near gimbal lock: pitch within 10^-(3..12) rad of +-90 deg.
                    let off = 10f64.powf(-3.0 - 9.0 * rng.uniform()) * c[3].signum();
                    let p = std::f64::consts::FRAC_PI_2.copysign(c[1]) - off;
                    UnitQuaternion::from_euler_angles(3.0 * c[0], p, 3.0 * c[2])
                }
                3 => UnitQuaternion::from_euler_angles(
                    3.0 * c[0],
                    std::f64::consts::FRAC_PI_2.copysign(c[1]),
                    3.0 * c[2],
                ),
                _ => UnitQuaternion::from_euler_angles(0.0, 0.0, 4.0 * c[0]),
            };
            quats.push(q);
        }
        let n = f64::NAN;
        quats.push(UnitQuaternion::new_unchecked(Quaternion::new(n, 0.0, 0.0, 0.0)));
        quats.push(UnitQuaternion::new_unchecked(Quaternion::new(1.0, f64::INFINITY, 0.0, 0.0)));
        // A yaw-only quaternion has r20 = 0 exactly; gimbal lock reached |r20| >= 1.
        let planar = quats.iter().filter(|q| zyx_entries(q)[4] == 0.0).count();
        let locked = quats.iter().filter(|q| zyx_entries(q)[4].abs() >= 1.0).count();
        assert!(planar > 30_000 && locked > 1000, "{planar} {locked}");
        for q in &quats {
            let (r, p, y) = q.euler_angles();
            let (e, c) = euler_zyx_cos_pitch(q);
            assert!(same(e[0], r) && same(e[1], p) && same(e[2], y), "{q:?}: {e:?} vs {r} {p} {y}");
            assert!(same(c, p.cos()), "{q:?}");
            assert!(same(yaw_zyx(q), y), "{q:?}");
            assert_eq!(euler_zyx(q).map(f64::to_bits), e.map(f64::to_bits));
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
