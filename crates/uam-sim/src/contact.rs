//! Contact between the end-effector pad and a bounded rectangular face of a structure.
//!
//! Model (docs/MODEL.md, "Contact"): a compliant, unilateral normal force and regularized Coulomb
//! friction, applied to the pad; the structure receives the equal and opposite force at the
//! contact point.
//!
//! - Penetration `d = r - s`, with `s = n . (p_pad - c)` the signed distance of the pad centre from
//!   the face plane (`n` the outward unit normal, `c` the face centre) and `r` the pad radius.
//! - Normal force `F_n = max(0, k d + c_d d_dot)`, `d_dot = -n . (v_pad - v_face)`.
//! - Friction `F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_eps^2)`, with `v_t` the tangential part of
//!   the relative velocity `v_pad - v_face`. Its power on the relative motion, `F_t . v_t`, is
//!   never positive.
//!
//! A contact exists only while `0 < d < 2 r` (the pad touches the face from the front; a pad whose
//! centre is more than one radius behind the plane has gone around the structure, not into it)
//! and the projection of the pad centre on the plane lies inside the rectangle.
//!
//! Frames: everything is in the world frame W (ENU); the paper's contact force on the vehicle is
//! `force_on_pad_W`.
//!
//! ```
//! use nalgebra::Vector3;
//! use uam_sim::contact::{pad_contact, ContactParams, Face};
//! // A vertical face at x = 1 facing -x; a 3 cm pad pressed 2 mm into it, at rest.
//! let face = Face {
//!     center_W: Vector3::new(1.0, 0.0, 1.0),
//!     normal_W: -Vector3::x(),
//!     tangent_W: -Vector3::y(),
//!     half_width_m: 0.3,
//!     half_height_m: 0.4,
//! };
//! let p = ContactParams::default();
//! let pad = Vector3::new(1.0 - 0.03 + 0.002, 0.0, 1.0);
//! let c = pad_contact(&p, &face, &pad, &Vector3::zeros(), &Vector3::zeros(), 0.03);
//! // Hooke's law, 5000 N/m x 2 mm = 10 N, pushing the pad back toward -x.
//! assert!((c.force_on_pad_W - Vector3::new(-10.0, 0.0, 0.0)).norm() < 1e-9);
//! assert_eq!(face.approach_yaw_rad(), Some(0.0));
//! ```

// Frame-annotated names (`p_WE`, `normal_W`) are the house style (docs/MODEL.md, "Conventions").
#![allow(non_snake_case)]

use nalgebra::Vector3;
use serde::Deserialize;

pub use crate::error::ParamError;
use crate::error::check_range;

/// Contact law parameters (read-only, validated once).
///
/// Calibration (set once, shared by every experiment; docs/MODEL.md, "Calibration"):
/// - `stiffness_n_per_m = 5000`: the estimated "about 5 kN/m" (a rubber pad on a rigid face); a 15 N
///   push then penetrates 3 mm, well below the 0.03 m pad radius.
/// - `damping_n_s_per_m = 100`: the estimated "about 100 N s/m"; with the robot file's 2.51 kg this
///   is a damping ratio `c / (2 sqrt(k m))` of about 0.45 for the pad-on-face mode
///   (`sqrt(k / m)` about 45 rad/s).
/// - `friction_mu = 0.5`: rubber pad on painted wood or metal, the estimated "about 0.5".
/// - `v_eps_m_s = 0.12`: friction reaches 71 % of `mu F_n` at 12 cm/s of sliding. The law's slope
///   at zero slip, `mu F_n / v_eps`, acts on the pad's small effective mass (the light arm, 85 g
///   tangentially); at 0.01 m/s (the first calibration) the 1 ms RK4 step did not resolve it and
///   a run's answer depended on the step (cart-42kg 86 mm from its 1/16 ms run; at 0.05 m/s
///   1.2 mm and the wall 1.6 deg; at 0.08 m/s 0.01 mm and 0.01 deg at 1 ms). At the default 2 ms
///   step 0.08 m/s gives `h lambda` 3.7 at 25 N, outside RK4's stability limit 2.785 (cart-42kg
///   19 mm off); 0.12 m/s gives 2.47 (0.02 mm). docs/ACCURACY.md has the measurements and the
///   change's effect on every paper observation.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// Normal stiffness k \[N/m\].
    pub stiffness_n_per_m: f64,
    /// Normal damping c \[N s/m\].
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient mu \[-\].
    pub friction_mu: f64,
    /// Regularization speed of the friction law v_eps \[m/s\].
    pub v_eps_m_s: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 5000.0,
            damping_n_s_per_m: 100.0,
            friction_mu: 0.5,
            v_eps_m_s: 0.12,
        }
    }
}

impl ContactParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range(
            "stiffness_n_per_m",
            self.stiffness_n_per_m,
            10.0,
            1.0e6,
            "finite, in [10, 1e6] N/m",
        )?;
        check_range(
            "damping_n_s_per_m",
            self.damping_n_s_per_m,
            0.0,
            1.0e4,
            "finite, in [0, 1e4] N s/m",
        )?;
        check_range("friction_mu", self.friction_mu, 0.0, 2.0, "finite, in [0, 2]")?;
        check_range("v_eps_m_s", self.v_eps_m_s, 1.0e-6, 1.0, "finite, in [1e-6, 1] m/s")
    }
}

/// A bounded rectangular contact face of a structure, in the world frame.
///
/// The rectangle's axes are `tangent_W` (horizontal, in the face) and
/// `binormal_W() = normal_W x tangent_W`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Centre of the rectangle, world frame \[m\].
    pub center_W: Vector3<f64>,
    /// Unit normal, pointing OUT of the structure (toward the vehicle), world frame.
    pub normal_W: Vector3<f64>,
    /// Unit tangent, horizontal, in the face plane, world frame.
    pub tangent_W: Vector3<f64>,
    /// Half extent of the rectangle along `tangent_W` \[m\].
    pub half_width_m: f64,
    /// Half extent of the rectangle along `binormal_W()` \[m\].
    pub half_height_m: f64,
}

impl Face {
    /// Second in-plane axis, `normal_W x tangent_W` (upward for a vertical face).
    #[inline]
    pub fn binormal_W(&self) -> Vector3<f64> {
        self.normal_W.cross(&self.tangent_W)
    }

    /// Signed distance of `p_W` from the face plane, positive on the normal's side \[m\].
    #[inline]
    pub fn signed_distance_m(&self, p_W: &Vector3<f64>) -> f64 {
        self.normal_W.dot(&(p_W - self.center_W))
    }

    /// Whether the projection of `p_W` on the face plane lies inside the rectangle (edges included).
    #[inline]
    pub fn contains_projection(&self, p_W: &Vector3<f64>) -> bool {
        let r = p_W - self.center_W;
        self.tangent_W.dot(&r).abs() <= self.half_width_m
            && self.binormal_W().dot(&r).abs() <= self.half_height_m
    }

    /// Yaw \[rad\] of the horizontal direction into the face (`-normal_W`): the heading a vehicle
    /// pushing the face straight on must hold. `None` for a horizontal face.
    pub fn approach_yaw_rad(&self) -> Option<f64> {
        let (x, y) = (-self.normal_W.x, -self.normal_W.y);
        (x.hypot(y) > 1e-9).then(|| y.atan2(x))
    }

    /// Projection of `p_W` on the face plane \[m\].
    #[inline]
    pub fn project(&self, p_W: &Vector3<f64>) -> Vector3<f64> {
        p_W - self.normal_W * self.signed_distance_m(p_W)
    }
}

/// What the contact law computed, for the dynamics and for the logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactResult {
    /// Geometric contact: `0 < d < 2 r` and the pad's projection inside the face.
    pub active: bool,
    /// Penetration d \[m\] (0 when not active).
    pub penetration_m: f64,
    /// Penetration rate d_dot \[m/s\] (0 when not active).
    pub penetration_rate_m_s: f64,
    /// Normal force magnitude F_n >= 0 \[N\].
    pub normal_force_n: f64,
    /// Friction force on the pad, world frame \[N\] (tangent to the face).
    pub friction_force_W: Vector3<f64>,
    /// Total force on the pad, `F_n n + F_t`, world frame \[N\]. The structure receives its negative.
    pub force_on_pad_W: Vector3<f64>,
    /// Point where both forces act: the pad centre projected on the face plane, world frame \[m\].
    pub contact_point_W: Vector3<f64>,
}

impl ContactResult {
    /// Moment of the contact force on the pad about the point `p_W` (e.g. the vehicle's centre of
    /// mass), `(contact_point - p) x force_on_pad`, world frame \[N m\]: with `force_on_pad_W`,
    /// the true contact wrench that the logs set beside the DOB's estimate.
    pub fn moment_on_pad_about_W(&self, p_W: &Vector3<f64>) -> Vector3<f64> {
        (self.contact_point_W - p_W).cross(&self.force_on_pad_W)
    }

    /// The contact law's damping `C = -dF/dv_rel` \[N s/m, W\] (3x3) at this contact: how the
    /// force on the pad changes with the pad's velocity relative to the face (0 when not active or
    /// when the normal force is clipped at 0). With the face normal `n`, `u = v_t / s`,
    /// `s = sqrt(|v_t|^2 + v_eps^2)` for the slip velocity `v_t`, and `P = I - n n^T`:
    /// `C = c n n^T - mu c u n^T + (mu F_n / s) (P - u u^T)`
    /// (the normal damping, the friction's dependence on the normal force, and the regularized
    /// friction's slope: `mu F_n / v_eps` on the tangent plane at zero slip). `n` and `u` are
    /// read back from the forces (`F_n n = F - F_t`, `u = -F_t / (mu F_n)`), `s` from `|u|`.
    pub fn damping_W(&self, p: &ContactParams) -> nalgebra::Matrix3<f64> {
        let f_n = self.normal_force_n;
        if !self.active || f_n <= 0.0 {
            return nalgebra::Matrix3::zeros();
        }
        let n = (self.force_on_pad_W - self.friction_force_W) / f_n;
        let mu = p.friction_mu;
        let u = if mu > 0.0 { -self.friction_force_W / (mu * f_n) } else { Vector3::zeros() };
        let s = p.v_eps_m_s / (1.0 - u.norm_squared()).max(1e-12).sqrt();
        let c = p.damping_n_s_per_m;
        let proj = nalgebra::Matrix3::identity() - n * n.transpose();
        n * n.transpose() * c - u * n.transpose() * (mu * c)
            + (proj - u * u.transpose()) * (mu * f_n / s)
    }

    fn inactive(contact_point_W: Vector3<f64>) -> Self {
        Self {
            active: false,
            penetration_m: 0.0,
            penetration_rate_m_s: 0.0,
            normal_force_n: 0.0,
            friction_force_W: Vector3::zeros(),
            force_on_pad_W: Vector3::zeros(),
            contact_point_W,
        }
    }
}

/// Contact force between a spherical pad of radius `pad_radius_m` and a face.
///
/// `pad_center_W` and `pad_vel_W` are the pad centre's position \[m\] and velocity \[m/s\];
/// `face_point_vel_W` is the velocity of the structure's material point under the pad \[m/s\]
/// (from the structure's `point_velocity`). All in the world frame. Returns zero force when there is
/// no contact; never NaN for finite input.
#[inline]
pub fn pad_contact(
    p: &ContactParams,
    face: &Face,
    pad_center_W: &Vector3<f64>,
    pad_vel_W: &Vector3<f64>,
    face_point_vel_W: &Vector3<f64>,
    pad_radius_m: f64,
) -> ContactResult {
    pad_contact_with(p, face, pad_center_W, pad_radius_m, |_| (*pad_vel_W, *face_point_vel_W))
}

/// [`pad_contact`] with the velocities computed only when the pad touches the face: `velocities`
/// receives the contact point (the pad centre projected on the face plane, W) and returns the pad
/// centre's velocity and the velocity of the structure's material point there \[m/s, W\]. Without
/// contact it is not called (the caller skips the kinematics of velocities); the result is
/// [`pad_contact`]'s, bit for bit.
#[inline]
pub fn pad_contact_with(
    p: &ContactParams,
    face: &Face,
    pad_center_W: &Vector3<f64>,
    pad_radius_m: f64,
    velocities: impl FnOnce(&Vector3<f64>) -> (Vector3<f64>, Vector3<f64>),
) -> ContactResult {
    let s = face.signed_distance_m(pad_center_W);
    let contact_point_W = pad_center_W - face.normal_W * s;
    let d = pad_radius_m - s;
    let touching = d > 0.0 && d < 2.0 * pad_radius_m && face.contains_projection(pad_center_W);
    if !touching {
        return ContactResult::inactive(contact_point_W);
    }
    let (pad_vel_W, face_point_vel_W) = velocities(&contact_point_W);
    let v_rel = pad_vel_W - face_point_vel_W;
    let v_n = face.normal_W.dot(&v_rel);
    let d_dot = -v_n;
    let normal_force_n = (p.stiffness_n_per_m * d + p.damping_n_s_per_m * d_dot).max(0.0);
    let v_t = v_rel - face.normal_W * v_n;
    let denom = (v_t.norm_squared() + p.v_eps_m_s * p.v_eps_m_s).sqrt();
    let friction_force_W = if denom > 0.0 {
        v_t * (-p.friction_mu * normal_force_n / denom)
    } else {
        Vector3::zeros()
    };
    ContactResult {
        active: true,
        penetration_m: d,
        penetration_rate_m_s: d_dot,
        normal_force_n,
        friction_force_W,
        force_on_pad_W: face.normal_W * normal_force_n + friction_force_W,
        contact_point_W,
    }
}
