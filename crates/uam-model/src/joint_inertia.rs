//! A body's spatial inertia in its parent's frame as a function of its revolute joint's angle,
//! split into constant parts (built once per robot), for the base-frame dynamics
//! ([`crate::base_frame`]): the first arm body's inertia in B is evaluated from `(sin q, cos q)`
//! in 32 multiplications instead of being rotated and shifted ([`Inertia::to_parent`]).
//!
//! With the joint rotation `R(q) = P + cos q Q + sin q W` ([`crate::kinematics`]) and the joint
//! origin `p` (constant), [`Inertia::to_parent`] gives `h' = R h + m p` and
//! `I' = R I_O R^T + shift(u)`, `u = R h + m p / 2`, `shift(u) = 2 (p . u) 1 - (u p^T + p u^T)`
//! (linear in `u`). Expanding the products, with `c = cos q`, `s = sin q`:
//! - `R I_O R^T = P I P^T + c (Q I P^T + P I Q^T) + s (W I P^T + P I W^T) + c^2 Q I Q^T
//!   + s^2 W I W^T + c s (Q I W^T + W I Q^T)`,
//! - `shift(u) = shift(P h + m p / 2) + c shift(Q h) + s shift(W h)`,
//!
//! and `c^2 = 1 - s^2` folds the `c^2` term into the constant and `s^2` ones:
//! `I' = K_0 + c K_c + s K_s + s^2 K_ss + c s K_cs`, `h' = h_0 + c h_c + s h_s`.

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{Inertia, skew};

/// A symmetric 3 x 3 matrix's entries `(0,0), (1,1), (2,2), (1,0), (2,0), (2,1)`.
type Sym = [f64; 6];

fn sym(m: &Matrix3<f64>) -> Sym {
    [m[(0, 0)], m[(1, 1)], m[(2, 2)], m[(1, 0)], m[(2, 0)], m[(2, 1)]]
}

/// A body's inertia in its parent frame as `K_0 + c K_c + s K_s + s^2 K_ss + c s K_cs` (rotational
/// part) and `h_0 + c h_c + s h_s` (first moment); see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointInertia {
    mass_kg: f64,
    k: [Sym; 5],
    h: [Vector3<f64>; 3],
}

impl Default for JointInertia {
    fn default() -> Self {
        Self { mass_kg: 0.0, k: [[0.0; 6]; 5], h: [Vector3::zeros(); 3] }
    }
}

impl JointInertia {
    /// For body inertia `body` (about its own origin, in its frame) on a joint with origin
    /// rotation `origin_rot`, origin position `origin_pos_m` and unit axis `axis`.
    pub(crate) fn new(
        body: &Inertia,
        origin_rot: &Matrix3<f64>,
        origin_pos_m: &Vector3<f64>,
        axis: &Vector3<f64>,
    ) -> Self {
        let p_rot = (origin_rot * axis) * axis.transpose();
        let q_rot = origin_rot - p_rot;
        let w_rot = origin_rot * skew(axis);
        let (m, p, i) = (body.mass_kg, *origin_pos_m, body.rot_o);
        let shift = |u: Vector3<f64>| {
            Matrix3::identity() * (2.0 * p.dot(&u)) - (u * p.transpose() + p * u.transpose())
        };
        let both =
            |a: &Matrix3<f64>, b: &Matrix3<f64>| a * i * b.transpose() + b * i * a.transpose();
        let (h0, hc, hs) = (p_rot * body.h, q_rot * body.h, w_rot * body.h);
        let a0 = p_rot * i * p_rot.transpose() + shift(h0 + p * (0.5 * m));
        let a_cc = q_rot * i * q_rot.transpose();
        let a_ss = w_rot * i * w_rot.transpose();
        Self {
            mass_kg: m,
            k: [
                sym(&(a0 + a_cc)),
                sym(&(both(&q_rot, &p_rot) + shift(hc))),
                sym(&(both(&w_rot, &p_rot) + shift(hs))),
                sym(&(a_ss - a_cc)),
                sym(&both(&q_rot, &w_rot)),
            ],
            h: [h0 + p * m, hc, hs],
        }
    }

    /// The mass, the rotational parts `K_0, K_c, K_s, K_ss, K_cs` (each `(0,0), (1,1), (2,2),
    /// (1,0), (2,0), (2,1)`) and the first-moment parts `h_0, h_c, h_s`.
    pub(crate) fn parts(&self) -> (f64, &[Sym; 5], &[Vector3<f64>; 3]) {
        (self.mass_kg, &self.k, &self.h)
    }

    /// The inertia in the parent frame at the joint angle with `(sin q, cos q)`.
    #[inline(always)]
    pub(crate) fn at(&self, sin_q: f64, cos_q: f64) -> Inertia {
        let (s, c) = (sin_q, cos_q);
        let (ss, cs) = (s * s, c * s);
        let k = &self.k;
        let e = |j: usize| k[0][j] + c * k[1][j] + s * k[2][j] + ss * k[3][j] + cs * k[4][j];
        let (d0, d1, d2, o10, o20, o21) = (e(0), e(1), e(2), e(3), e(4), e(5));
        Inertia {
            mass_kg: self.mass_kg,
            h: self.h[0] + self.h[1] * c + self.h[2] * s,
            rot_o: Matrix3::new(d0, o10, o20, o10, d1, o21, o20, o21, d2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::JointRotation;
    use crate::spatial::Placement;
    use nalgebra::Rotation3;

    /// The split form equals rotating and shifting the body's inertia into the parent
    /// ([`Inertia::to_parent`] at `R_origin Rot(a, q)`, `p`), for skewed axes, rotated and offset
    /// origins and an off-centre body, over a full turn.
    #[test]
    fn split_inertia_equals_to_parent() {
        let ic = Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.02, 0.003, -0.002, 0.003, 0.05);
        let body = Inertia::from_com(0.7, Vector3::new(0.12, -0.03, 0.05), ic);
        let origin = Rotation3::from_euler_angles(0.2, -0.7, 1.3).into_inner();
        let pos = Vector3::new(0.1, -0.05, -0.2);
        for axis in [Vector3::x(), -Vector3::y(), Vector3::new(0.3, -0.5, 0.8).normalize()] {
            let split = JointInertia::new(&body, &origin, &pos, &axis);
            let rot = JointRotation::new(&origin, &axis);
            for t in [-3.1, -1.0, 0.0, 0.4, 2.0, 3.1] {
                let (s, c) = f64::sin_cos(t);
                let want = body.to_parent(&Placement { rot: rot.at(s, c), pos });
                let got = split.at(s, c);
                assert_eq!(got.mass_kg, want.mass_kg);
                assert!((got.h - want.h).norm() < 1e-15, "{axis} {t}");
                assert!((got.rot_o - want.rot_o).norm() < 1e-15, "{axis} {t}");
                assert_eq!(got.rot_o, got.rot_o.transpose(), "symmetric");
                // The rotational part depends on the angle (the test is not vacuous).
                if t != 0.0 {
                    let at0 = split.at(0.0, 1.0);
                    assert!((got.h - at0.h).norm() + (got.rot_o - at0.rot_o).norm() > 1e-4);
                }
            }
        }
    }
}
