//! Small no_std maths shared by the blocks: libm wrappers, 3-vectors, unit quaternions, ZYX Euler
//! angles and the Euler-rate matrix `Q(phi)` of the paper (`omega_B = Q(phi) phi_dot`).
//!
//! Conventions (docs/CONTROLLER.md, "Frames and symbols"): world frame W is ENU, body frame B is FLU, `phi = [roll, pitch, yaw]`
//! are ZYX Euler angles with `R_WB = Rz(yaw) Ry(pitch) Rx(roll)`. Quaternions are `[w, x, y, z]`.

/// A 3-vector `[x, y, z]`.
pub type Vec3 = [f64; 3];
/// A 3x3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];
/// A unit quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// Standard gravity [m/s^2] (docs/CONTROLLER.md).
pub const GRAVITY_M_S2: f64 = 9.81;

/// Smallest `|cos(pitch)|` used when inverting `Q(phi)`: keeps `Q^-1` finite near the Euler
/// singularity (pitch = +-90 deg), far outside the tilt limit (at most 60 deg).
pub const MIN_COS_PITCH: f64 = 0.05;

#[inline]
pub(crate) fn sin(x: f64) -> f64 {
    libm::sin(x)
}
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    libm::cos(x)
}
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}
#[inline]
pub(crate) fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}
#[inline]
pub(crate) fn abs(x: f64) -> f64 {
    libm::fabs(x)
}

/// `asin` with its argument clamped to `[-1, 1]` (never NaN for a finite or infinite argument;
/// NaN maps to 0).
#[inline]
pub fn asin_clamped(x: f64) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    libm::asin(x.clamp(-1.0, 1.0))
}

/// Wraps an angle into `[-pi, pi]` \[rad\]. Non-finite input gives 0.
#[inline]
pub fn wrap_angle(a_rad: f64) -> f64 {
    if abs(a_rad) <= core::f64::consts::PI {
        return a_rad;
    }
    if !a_rad.is_finite() {
        return 0.0;
    }
    libm::remainder(a_rad, 2.0 * core::f64::consts::PI)
}

/// Sines and cosines of the Euler angles, computed once per tick and shared by every block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    /// `[sin roll, sin pitch, sin yaw]`.
    pub s: Vec3,
    /// `[cos roll, cos pitch, cos yaw]`.
    pub c: Vec3,
}

impl EulerTrig {
    /// From the angles \[rad\].
    #[inline]
    pub fn new(e_rad: &Vec3) -> Self {
        let (s0, c0) = libm::sincos(e_rad[0]);
        let (s1, c1) = libm::sincos(e_rad[1]);
        let (s2, c2) = libm::sincos(e_rad[2]);
        Self { s: [s0, s1, s2], c: [c0, c1, c2] }
    }

    /// The unit quaternion `qz(yaw) qy(pitch) qx(roll)` from the full-angle sines and cosines
    /// (half angles by the half-angle formulas, assuming angles in `[-pi, pi]`).
    pub fn quat(&self) -> Quat {
        // The half angle's cosine (>= 0) or sine from the better-conditioned of (1 + c) and (1 - c),
        // the other from sin a = 2 sin(a/2) cos(a/2): accurate to rounding for every angle.
        let half = |s: f64, c: f64| -> (f64, f64) {
            if c > -0.5 {
                let ch = sqrt(0.5 * (1.0 + c));
                (0.5 * s / ch, ch)
            } else {
                let sh = sqrt(0.5 * (1.0 - c)).copysign(s);
                (sh, 0.5 * s / sh)
            }
        };
        let (sr, cr) = half(self.s[0], self.c[0]);
        let (sp, cp) = half(self.s[1], self.c[1]);
        let (sy, cy) = half(self.s[2], self.c[2]);
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    }
}

/// Dot product.
#[inline]
pub fn dot3(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product `a x b`.
#[inline]
pub fn cross3(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Euclidean norm of a 2-vector (overflow-safe: falls back to `hypot` only for huge entries).
#[inline]
pub fn norm2(a: &[f64; 2]) -> f64 {
    let n2 = a[0] * a[0] + a[1] * a[1];
    if n2 < 1e300 { sqrt(n2) } else { libm::hypot(a[0], a[1]) }
}

/// Matrix-vector product.
#[inline]
pub fn mat3_mul_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    [dot3(&m[0], v), dot3(&m[1], v), dot3(&m[2], v)]
}

/// True if every entry is finite.
#[inline]
pub fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Clamps every entry to `[-limit, limit]`; returns whether anything was clamped.
#[inline]
pub fn clamp_abs<const N: usize>(v: &mut [f64; N], limit: f64) -> bool {
    let mut clamped = false;
    for x in v.iter_mut() {
        if abs(*x) > limit {
            *x = x.clamp(-limit, limit);
            clamped = true;
        }
    }
    clamped
}

/// Unit quaternion of the ZYX Euler angles `[roll, pitch, yaw]` \[rad\]: `q = qz(yaw) qy(pitch) qx(roll)`.
pub fn quat_from_euler(e_rad: &Vec3) -> Quat {
    let (sr, cr) = (sin(0.5 * e_rad[0]), cos(0.5 * e_rad[0]));
    let (sp, cp) = (sin(0.5 * e_rad[1]), cos(0.5 * e_rad[1]));
    let (sy, cy) = (sin(0.5 * e_rad[2]), cos(0.5 * e_rad[2]));
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// ZYX Euler angles `[roll, pitch, yaw]` \[rad\] of a unit quaternion (normalized first; the zero
/// quaternion gives zero angles).
pub fn euler_from_quat(q: &Quat) -> Vec3 {
    let n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if !(n > 0.0) || !n.is_finite() {
        return [0.0; 3];
    }
    let [w, x, y, z] = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    let roll = libm::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = asin_clamped(2.0 * (w * y - z * x));
    let yaw = libm::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// Hamilton product `a b`.
#[inline]
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Conjugate (the inverse of a unit quaternion).
#[inline]
pub fn quat_conj(q: &Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// The Euler-rate matrix `Q(phi)` of the paper: `omega_B = Q(phi) phi_dot`.
pub fn euler_rate_matrix(e_rad: &Vec3) -> Mat3 {
    euler_rate_matrix_trig(&EulerTrig::new(e_rad))
}

/// [`euler_rate_matrix`] from precomputed sines and cosines.
pub fn euler_rate_matrix_trig(t: &EulerTrig) -> Mat3 {
    let (sx, cx, sy, cy) = (t.s[0], t.c[0], t.s[1], t.c[1]);
    [[1.0, 0.0, -sy], [0.0, cx, sx * cy], [0.0, -sx, cx * cy]]
}

/// Time derivative `Q_dot(phi, phi_dot)` of the Euler-rate matrix.
pub fn euler_rate_matrix_dot(e_rad: &Vec3, e_dot_rad_s: &Vec3) -> Mat3 {
    euler_rate_matrix_dot_trig(&EulerTrig::new(e_rad), e_dot_rad_s)
}

/// [`euler_rate_matrix_dot`] from precomputed sines and cosines.
pub fn euler_rate_matrix_dot_trig(t: &EulerTrig, e_dot_rad_s: &Vec3) -> Mat3 {
    let (sx, cx, sy, cy) = (t.s[0], t.c[0], t.s[1], t.c[1]);
    let (dx, dy) = (e_dot_rad_s[0], e_dot_rad_s[1]);
    [
        [0.0, 0.0, -cy * dy],
        [0.0, -sx * dx, cx * cy * dx - sx * sy * dy],
        [0.0, -cx * dx, -sx * cy * dx - cx * sy * dy],
    ]
}

/// `Q(phi)^-1` in closed form (`det Q = cos(pitch)`), with `|cos(pitch)|` kept at least
/// [`MIN_COS_PITCH`] so the result is always finite.
pub fn euler_rate_matrix_inv(e_rad: &Vec3) -> Mat3 {
    euler_rate_matrix_inv_trig(&EulerTrig::new(e_rad))
}

/// [`euler_rate_matrix_inv`] from precomputed sines and cosines.
pub fn euler_rate_matrix_inv_trig(t: &EulerTrig) -> Mat3 {
    let (sx, cx, sy) = (t.s[0], t.c[0], t.s[1]);
    let mut cy = t.c[1];
    if abs(cy) < MIN_COS_PITCH {
        cy = if cy < 0.0 { -MIN_COS_PITCH } else { MIN_COS_PITCH };
    }
    [[1.0, sx * sy / cy, cx * sy / cy], [0.0, cx, -sx], [0.0, sx / cy, cx / cy]]
}

/// `Psi(yaw) = [[c, s], [s, -c]]` of the underactuated model (4); `Psi^-1 = Psi`.
#[inline]
pub fn psi_times(yaw_rad: f64, v: &[f64; 2]) -> [f64; 2] {
    let (s, c) = libm::sincos(yaw_rad);
    psi_times_sc(s, c, v)
}

/// [`psi_times`] from `sin(yaw)`, `cos(yaw)`.
#[inline]
pub fn psi_times_sc(sin_yaw: f64, cos_yaw: f64, v: &[f64; 2]) -> [f64; 2] {
    [cos_yaw * v[0] + sin_yaw * v[1], sin_yaw * v[0] - cos_yaw * v[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_quaternion_round_trip_and_q_inverse() {
        let e = [0.3, -0.7, 2.5];
        let back = euler_from_quat(&quat_from_euler(&e));
        for i in 0..3 {
            assert!((back[i] - e[i]).abs() < 1e-12);
        }
        // The half-angle quaternion from full-angle trig equals the direct one, small to +-pi angles.
        for e in [
            [0.3, -0.7, 2.5],
            [1e-9, -2e-9, 3.1],
            [core::f64::consts::PI - 1e-6, -1.5, 1e-6 - core::f64::consts::PI],
            [-2.9, 0.0, 0.0],
        ] {
            let a = quat_from_euler(&e);
            let b = EulerTrig::new(&e).quat();
            let d: f64 = (0..4).map(|i| a[i] * b[i]).sum();
            assert!((d.abs() - 1.0).abs() < 1e-14, "{e:?}: {a:?} vs {b:?}");
            for i in 0..4 {
                assert!((a[i] - b[i]).abs() < 1e-12, "{e:?}: {a:?} vs {b:?}");
            }
        }
        let q = euler_rate_matrix(&e);
        let qi = euler_rate_matrix_inv(&e);
        for r in 0..3 {
            for c in 0..3 {
                let v: f64 = (0..3).map(|k| q[r][k] * qi[k][c]).sum();
                assert!((v - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn q_dot_matches_finite_difference() {
        let e = [0.4, 0.3, -1.0];
        let ed = [0.7, -1.1, 0.5];
        let h = 1e-6;
        let ep: Vec3 = core::array::from_fn(|i| e[i] + h * ed[i]);
        let em: Vec3 = core::array::from_fn(|i| e[i] - h * ed[i]);
        let (qp, qm) = (euler_rate_matrix(&ep), euler_rate_matrix(&em));
        let qd = euler_rate_matrix_dot(&e, &ed);
        for r in 0..3 {
            for c in 0..3 {
                assert!(((qp[r][c] - qm[r][c]) / (2.0 * h) - qd[r][c]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn psi_is_horizontal_part_of_thrust_direction() {
        // Horizontal rows of R e3 equal Psi Phi with Phi = [c(roll) s(pitch); s(roll)].
        let e: Vec3 = [0.2, -0.4, 0.9];
        let (sx, cx, sy, cy, sz, cz) =
            (e[0].sin(), e[0].cos(), e[1].sin(), e[1].cos(), e[2].sin(), e[2].cos());
        let r_e3 = [cz * sy * cx + sz * sx, sz * sy * cx - cz * sx];
        let _ = cy;
        let p = psi_times(e[2], &[cx * sy, sx]);
        assert!((p[0] - r_e3[0]).abs() < 1e-14 && (p[1] - r_e3[1]).abs() < 1e-14);
    }
}
