//! Frame conversions between the project's frames and PX4's (pure functions, no I/O).
//!
//! - World: the project's W is ENU (x east, y north, z up); PX4's local frame is NED (x north,
//!   y east, z down). `p_NED = (p_ENU.y, p_ENU.x, -p_ENU.z)`, the same for velocities and
//!   accelerations; the map is its own inverse.
//! - Body: the project's B is FLU (x forward, y left, z up); PX4's is FRD (x forward, y right,
//!   z down). `v_FRD = (v_FLU.x, -v_FLU.y, -v_FLU.z)`, for body rates too; its own inverse.
//! - Attitude: `q_NED_FRD = q_NED_ENU * q_ENU_FLU * q_FLU_FRD`, with the constant rotations
//!   `q_NED_ENU` (180 deg about `(x + y)/sqrt 2`) and `q_FLU_FRD` (180 deg about x). MAVLink orders
//!   quaternions `[w, x, y, z]`.
//! - Yaw: ENU yaw (from east, counter-clockwise) `psi` is NED yaw (from north, clockwise)
//!   `pi/2 - psi`.
//! - Thrust: PX4's normalized collective thrust `u` in `[0, 1]` maps to newtons through the hover
//!   thrust estimate `u_hover` (MPC_THR_HOVER): `T = u m g / u_hover`, as PX4's multicopter
//!   position controller assumes thrust linear in `u` (`T(u_hover) = m g`).
//! - Time: MAVLink's `time_boot_ms` (u32 ms) and `time_usec` (u64 us) from seconds, saturating.

#![allow(non_snake_case)]

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// A vector in ENU world coordinates to NED (and back: the map is an involution).
pub fn enu_to_ned(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.x, -v.z)
}

/// A vector in NED world coordinates to ENU.
pub fn ned_to_enu(v: &Vector3<f64>) -> Vector3<f64> {
    enu_to_ned(v)
}

/// A body vector (velocity, rate, force) in FLU to FRD (and back).
pub fn flu_to_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// A body vector in FRD to FLU.
pub fn frd_to_flu(v: &Vector3<f64>) -> Vector3<f64> {
    flu_to_frd(v)
}

/// The rotation taking ENU coordinates to NED coordinates.
pub fn q_NED_ENU() -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 1.0, 0.0, //
        1.0, 0.0, 0.0, //
        0.0, 0.0, -1.0,
    )))
}

/// The rotation taking FRD body coordinates to FLU body coordinates.
pub fn q_FLU_FRD() -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0, //
        0.0, 0.0, -1.0,
    )))
}

/// The attitude `R_WB` (body FLU to world ENU) as PX4's `q_NED_FRD`.
pub fn attitude_enu_flu_to_ned_frd(q_WB: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_NED_ENU() * q_WB * q_FLU_FRD()
}

/// PX4's attitude `q_NED_FRD` as `R_WB` (body FLU to world ENU).
pub fn attitude_ned_frd_to_enu_flu(q_NF: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_NED_ENU().inverse() * q_NF * q_FLU_FRD().inverse()
}

/// A unit quaternion as MAVLink's `[w, x, y, z]` (f32).
pub fn quat_to_mavlink(q: &UnitQuaternion<f64>) -> [f32; 4] {
    let c = q.coords; // x, y, z, w
    [c.w as f32, c.x as f32, c.y as f32, c.z as f32]
}

/// MAVLink's `[w, x, y, z]` as a unit quaternion; `None` unless finite with a norm within 10 % of 1
/// (a malformed attitude is refused, not normalized into something else).
pub fn quat_from_mavlink(q: &[f32; 4]) -> Option<UnitQuaternion<f64>> {
    let [w, x, y, z] = q.map(f64::from);
    let n = (w * w + x * x + y * y + z * z).sqrt();
    if !n.is_finite() || (n - 1.0).abs() > 0.1 {
        return None;
    }
    Some(UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}

/// ENU yaw \[rad\] to NED yaw \[rad\], wrapped to `(-pi, pi]`.
pub fn yaw_enu_to_ned(yaw_enu_rad: f64) -> f64 {
    wrap_pi(core::f64::consts::FRAC_PI_2 - yaw_enu_rad)
}

/// NED yaw \[rad\] to ENU yaw \[rad\], wrapped to `(-pi, pi]`.
pub fn yaw_ned_to_enu(yaw_ned_rad: f64) -> f64 {
    wrap_pi(core::f64::consts::FRAC_PI_2 - yaw_ned_rad)
}

/// An angle wrapped to `(-pi, pi]`.
pub fn wrap_pi(a: f64) -> f64 {
    let t = core::f64::consts::TAU;
    let mut r = a.rem_euclid(t);
    if r > core::f64::consts::PI {
        r -= t;
    }
    r
}

/// Thrust normalization through the hover thrust estimate (PX4's MPC_THR_HOVER).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustScale {
    /// Vehicle mass \[kg\].
    pub mass_kg: f64,
    /// Gravity \[m/s^2\].
    pub gravity_m_s2: f64,
    /// Normalized thrust that hovers, in `(0, 1)`.
    pub hover_normalized: f64,
}

impl ThrustScale {
    /// A scale; `None` unless mass and gravity are positive and finite and hover is in `(0, 1)`.
    pub fn new(mass_kg: f64, gravity_m_s2: f64, hover_normalized: f64) -> Option<Self> {
        let ok = mass_kg.is_finite()
            && mass_kg > 0.0
            && gravity_m_s2.is_finite()
            && gravity_m_s2 > 0.0
            && hover_normalized > 0.0
            && hover_normalized < 1.0;
        ok.then_some(Self { mass_kg, gravity_m_s2, hover_normalized })
    }
    /// Newtons to normalized thrust, clamped to `[0, 1]` (NaN gives 0).
    pub fn normalize(&self, thrust_n: f64) -> f64 {
        let u = thrust_n * self.hover_normalized / (self.mass_kg * self.gravity_m_s2);
        if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) }
    }
    /// Normalized thrust to newtons (the input clamped to `[0, 1]`, NaN gives 0).
    pub fn newtons(&self, normalized: f64) -> f64 {
        let u = if normalized.is_nan() { 0.0 } else { normalized.clamp(0.0, 1.0) };
        u * self.mass_kg * self.gravity_m_s2 / self.hover_normalized
    }
    /// The largest thrust \[N\] normalized thrust 1 stands for.
    pub fn max_thrust_n(&self) -> f64 {
        self.newtons(1.0)
    }
}

/// Seconds to MAVLink's `time_boot_ms` (saturating; negative and NaN give 0).
pub fn time_boot_ms(t_s: f64) -> u32 {
    let ms = (t_s * 1e3).floor();
    if ms.is_nan() || ms <= 0.0 {
        0
    } else if ms >= f64::from(u32::MAX) {
        u32::MAX
    } else {
        ms as u32
    }
}

/// Seconds to microseconds (`time_usec`; saturating; negative and NaN give 0).
pub fn time_usec(t_s: f64) -> u64 {
    let us = (t_s * 1e6).floor();
    if us.is_nan() || us <= 0.0 {
        0
    } else if us >= u64::MAX as f64 {
        u64::MAX
    } else {
        us as u64
    }
}

/// Microseconds to seconds.
pub fn seconds_from_usec(t_us: u64) -> f64 {
    t_us as f64 * 1e-6
}

/// Milliseconds to seconds.
pub fn seconds_from_ms(t_ms: u32) -> f64 {
    f64::from(t_ms) * 1e-3
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use core::f64::consts::{FRAC_PI_2, PI};
    use proptest::prelude::*;

    #[test]
    fn known_positions() {
        // 1 m east, 2 m north, 3 m up = 2 m north, 1 m east, 3 m down.
        assert_eq!(enu_to_ned(&Vector3::new(1.0, 2.0, 3.0)), Vector3::new(2.0, 1.0, -3.0));
        // Forward-left-up 1, 2, 3 = forward 1, right -2, down -3.
        assert_eq!(flu_to_frd(&Vector3::new(1.0, 2.0, 3.0)), Vector3::new(1.0, -2.0, -3.0));
    }

    #[test]
    fn known_attitudes() {
        // Level, nose east (ENU yaw 0) = PX4 level with yaw +90 deg (NED, east of north).
        let q = attitude_enu_flu_to_ned_frd(&UnitQuaternion::identity());
        let (r, p, y) = q.euler_angles();
        assert_relative_eq!(r, 0.0, epsilon = 1e-12);
        assert_relative_eq!(p, 0.0, epsilon = 1e-12);
        assert_relative_eq!(y, FRAC_PI_2, epsilon = 1e-12);
        // Nose north (ENU yaw 90 deg) = NED yaw 0.
        let q =
            attitude_enu_flu_to_ned_frd(&UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2));
        assert_relative_eq!(q.angle(), 0.0, epsilon = 1e-12);
        // Pitched nose-down by 0.3 rad in FLU (positive pitch about y-left tips the nose down) is
        // pitched nose-down in FRD, where nose-down is negative pitch about y-right.
        let q =
            attitude_enu_flu_to_ned_frd(&UnitQuaternion::from_euler_angles(0.0, 0.3, FRAC_PI_2));
        let (r, p, y) = q.euler_angles();
        assert_relative_eq!(r, 0.0, epsilon = 1e-12);
        assert_relative_eq!(p, -0.3, epsilon = 1e-12);
        assert_relative_eq!(y, 0.0, epsilon = 1e-12);
        // Rolled by 0.2 rad: positive FLU roll (about forward) lifts the left side and lowers the
        // right one, which is positive FRD roll too (y-right turns down): roll keeps its sign.
        let q =
            attitude_enu_flu_to_ned_frd(&UnitQuaternion::from_euler_angles(0.2, 0.0, FRAC_PI_2));
        let (r, _, _) = q.euler_angles();
        assert_relative_eq!(r, 0.2, epsilon = 1e-12);
    }

    #[test]
    fn known_yaw_and_thrust() {
        assert_relative_eq!(yaw_enu_to_ned(0.0), FRAC_PI_2);
        assert_relative_eq!(yaw_enu_to_ned(FRAC_PI_2), 0.0);
        assert_relative_eq!(yaw_enu_to_ned(PI), -FRAC_PI_2);
        let s = ThrustScale::new(2.0, 9.81, 0.4).unwrap();
        assert_relative_eq!(s.normalize(2.0 * 9.81), 0.4);
        assert_relative_eq!(s.newtons(0.4), 2.0 * 9.81);
        assert_eq!(s.normalize(1e9), 1.0);
        assert_eq!(s.normalize(-3.0), 0.0);
        assert_eq!(s.normalize(f64::NAN), 0.0);
        assert!(ThrustScale::new(2.0, 9.81, 1.0).is_none());
        assert!(ThrustScale::new(f64::NAN, 9.81, 0.5).is_none());
    }

    #[test]
    fn time_stamps() {
        assert_eq!(time_boot_ms(1.2345), 1234);
        assert_eq!(time_boot_ms(-1.0), 0);
        assert_eq!(time_boot_ms(f64::NAN), 0);
        assert_eq!(time_boot_ms(1e12), u32::MAX);
        assert_eq!(time_usec(2.5), 2_500_000);
        assert_eq!(seconds_from_usec(2_500_000), 2.5);
        assert_eq!(seconds_from_ms(1234), 1.234);
    }

    #[test]
    fn malformed_quaternions_are_refused() {
        assert!(quat_from_mavlink(&[f32::NAN, 0.0, 0.0, 0.0]).is_none());
        assert!(quat_from_mavlink(&[0.0, 0.0, 0.0, 0.0]).is_none());
        assert!(quat_from_mavlink(&[2.0, 0.0, 0.0, 0.0]).is_none());
        assert!(quat_from_mavlink(&[1.0, 0.0, 0.0, 0.0]).is_some());
    }

    proptest! {
        #[test]
        fn round_trips(x in -1e3f64..1e3, y in -1e3f64..1e3, z in -1e3f64..1e3,
                       r in -3.1f64..3.1, p in -1.5f64..1.5, yaw in -3.1f64..3.1,
                       t in 0.0f64..1e5, u in 0.0f64..1.0) {
            let v = Vector3::new(x, y, z);
            prop_assert_eq!(ned_to_enu(&enu_to_ned(&v)), v);
            prop_assert_eq!(frd_to_flu(&flu_to_frd(&v)), v);
            let q = UnitQuaternion::from_euler_angles(r, p, yaw);
            let back = attitude_ned_frd_to_enu_flu(&attitude_enu_flu_to_ned_frd(&q));
            prop_assert!(back.angle_to(&q) < 1e-9);
            // Through MAVLink's f32 [w, x, y, z].
            let m = quat_from_mavlink(&quat_to_mavlink(&q)).unwrap();
            prop_assert!(m.angle_to(&q) < 1e-6);
            // A world vector seen in the body is the same physical vector either way.
            let v_B = q.inverse() * v;
            let q_nf = attitude_enu_flu_to_ned_frd(&q);
            let v_frd = q_nf.inverse() * enu_to_ned(&v);
            prop_assert!((flu_to_frd(&v_B) - v_frd).norm() < 1e-9 * (1.0 + v.norm()));
            // Yaw: the NED attitude's yaw is pi/2 - the ENU yaw (for a level attitude).
            let q_level = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            let y_ned = attitude_enu_flu_to_ned_frd(&q_level).euler_angles().2;
            prop_assert!(wrap_pi(y_ned - yaw_enu_to_ned(yaw)).abs() < 1e-9);
            prop_assert!(wrap_pi(yaw_ned_to_enu(yaw_enu_to_ned(yaw)) - yaw).abs() < 1e-9);
            // Thrust.
            let s = ThrustScale::new(2.7, 9.81, 0.33).unwrap();
            prop_assert!((s.normalize(s.newtons(u)) - u).abs() < 1e-12);
            // Time: within one tick.
            prop_assert!((seconds_from_usec(time_usec(t)) - t).abs() <= 1e-6 + 1e-12 * t);
            prop_assert!((seconds_from_ms(time_boot_ms(t)) - t).abs() <= 1e-3 + 1e-12 * t);
        }
    }
}
