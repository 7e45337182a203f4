//! Spatial algebra on 3-vectors (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2), in body
//! coordinates, with Pinocchio's ordering: a motion is (linear, angular), a force is (force, torque).
//!
//! A [`Placement`] `(R, p)` of a child frame C in a parent frame P holds `R = R_PC` and `p = p_PC`
//! (the child origin in parent coordinates).

use nalgebra::{Matrix3, Vector3};

/// A spatial motion (twist or spatial acceleration) at a frame's origin, in that frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part (velocity of the frame origin) [m/s].
    pub lin: Vector3<f64>,
    /// Angular part [rad/s].
    pub ang: Vector3<f64>,
}

/// A spatial force (wrench) about a frame's origin, in that frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force \[N\].
    pub lin: Vector3<f64>,
    /// Torque about the frame origin [N m].
    pub ang: Vector3<f64>,
}

impl Motion {
    /// Zero motion.
    pub fn zero() -> Self {
        Self::default()
    }
    /// `self x m` (motion cross product).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang), ang: self.ang.cross(&m.ang) }
    }
    /// `self x* f` (force cross product).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { lin: self.ang.cross(&f.lin), ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin) }
    }
}

/// The pose of a child frame in its parent: `R_PC`, `p_PC`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Rotation child to parent.
    pub rot: Matrix3<f64>,
    /// Child origin in the parent frame \[m\].
    pub pos: Vector3<f64>,
}

impl Default for Placement {
    #[inline]
    fn default() -> Self {
        Self { rot: Matrix3::identity(), pos: Vector3::zeros() }
    }
}

impl Placement {
    /// Composition `self * other` (other expressed in self's child frame).
    #[inline]
    pub fn compose(&self, other: &Placement) -> Placement {
        Placement { rot: self.rot * other.rot, pos: self.pos + self.rot * other.pos }
    }
    /// A parent-frame motion seen in the child frame.
    #[inline]
    pub fn motion_to_child(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin + m.ang.cross(&self.pos))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }
    /// A child-frame force seen in the parent frame (about the parent origin).
    #[inline]
    pub fn force_to_parent(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force { lin, ang: self.rot * f.ang + self.pos.cross(&lin) }
    }
}

/// A rigid-body inertia about a frame's origin, in that frame: mass, first moment `h = m c` and
/// rotational inertia about the origin `I_O = I_c - m [c]x^2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass \[kg\].
    pub mass_kg: f64,
    /// First moment of mass `m c` [kg m].
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin [kg m^2].
    pub rot_o: Matrix3<f64>,
}

impl Default for Inertia {
    #[inline]
    fn default() -> Self {
        Self { mass_kg: 0.0, h: Vector3::zeros(), rot_o: Matrix3::zeros() }
    }
}

impl Inertia {
    /// From mass, centre of mass and inertia about the centre of mass (parallel-axis theorem).
    pub fn from_com(mass_kg: f64, com_m: Vector3<f64>, inertia_com_kg_m2: Matrix3<f64>) -> Self {
        let c = com_m;
        let shift = Matrix3::identity() * c.norm_squared() - c * c.transpose();
        Self { mass_kg, h: c * mass_kg, rot_o: inertia_com_kg_m2 + shift * mass_kg }
    }
    /// Centre of mass in this frame \[m\] (`None` for a massless inertia).
    pub fn com_m(&self) -> Option<Vector3<f64>> {
        (self.mass_kg > 0.0).then(|| self.h / self.mass_kg)
    }
    /// Rotational inertia about the centre of mass [kg m^2] (`None` for a massless inertia).
    pub fn inertia_com_kg_m2(&self) -> Option<Matrix3<f64>> {
        let c = self.com_m()?;
        Some(
            self.rot_o
                - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass_kg,
        )
    }
    /// The momentum `I v` of a body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.mass_kg + v.ang.cross(&self.h),
            ang: self.rot_o * v.ang + self.h.cross(&v.lin),
        }
    }
    /// Sum of two inertias in the same frame.
    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia { mass_kg: self.mass_kg + o.mass_kg, h: self.h + o.h, rot_o: self.rot_o + o.rot_o }
    }
    /// This inertia (given in the child frame of `x`) expressed in the parent frame:
    /// `h' = R h + m p`, `I' = R I_O R^T + 2 (p . u) 1 - (u p^T + p u^T)` with `u = R h + m p / 2`
    /// (the parallel-axis shift of the rotated inertia), computed on the symmetric half.
    #[inline]
    pub fn to_parent(&self, x: &Placement) -> Inertia {
        let r = &x.rot;
        let hr = r * self.h;
        let p = x.pos;
        let m = self.mass_kg;
        // T = R I_O, then the lower half of T R^T.
        let t = r * self.rot_o;
        let rir = |i: usize, k: usize| {
            t[(i, 0)] * r[(k, 0)] + t[(i, 1)] * r[(k, 1)] + t[(i, 2)] * r[(k, 2)]
        };
        let u = hr + p * (0.5 * m);
        let s = 2.0 * p.dot(&u);
        let shift = |i: usize, k: usize| u[i] * p[k] + p[i] * u[k];
        let d0 = rir(0, 0) + s - shift(0, 0);
        let d1 = rir(1, 1) + s - shift(1, 1);
        let d2 = rir(2, 2) + s - shift(2, 2);
        let o10 = rir(1, 0) - shift(1, 0);
        let o20 = rir(2, 0) - shift(2, 0);
        let o21 = rir(2, 1) - shift(2, 1);
        Inertia {
            mass_kg: m,
            h: hr + p * m,
            rot_o: Matrix3::new(d0, o10, o20, o10, d1, o21, o20, o21, d2),
        }
    }
}

/// Skew-symmetric matrix `[v]x` with `[v]x w = v x w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_transform_matches_parallel_axis() {
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.4);
        let c = Vector3::new(0.1, -0.2, 0.3);
        let i = Inertia::from_com(1.7, c, ic);
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.5, 1.1).into_inner();
        let x = Placement { rot, pos: Vector3::new(-0.4, 0.5, 0.2) };
        let got = i.to_parent(&x);
        let want = Inertia::from_com(1.7, rot * c + x.pos, rot * ic * rot.transpose());
        assert!((got.h - want.h).norm() < 1e-14);
        assert!((got.rot_o - want.rot_o).norm() < 1e-14);
        assert!((i.inertia_com_kg_m2().unwrap() - ic).norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_invariant() {
        let x = Placement {
            rot: nalgebra::Rotation3::from_euler_angles(0.2, 0.4, -0.9).into_inner(),
            pos: Vector3::new(0.3, -0.1, 0.7),
        };
        let v = Motion { lin: Vector3::new(1.0, 2.0, -0.5), ang: Vector3::new(0.3, -1.0, 0.2) };
        let f = Force { lin: Vector3::new(-2.0, 0.5, 1.0), ang: Vector3::new(0.1, 0.2, -0.3) };
        let vc = x.motion_to_child(&v);
        let fp = x.force_to_parent(&f);
        let p_child = vc.lin.dot(&f.lin) + vc.ang.dot(&f.ang);
        let p_parent = v.lin.dot(&fp.lin) + v.ang.dot(&fp.ang);
        assert!((p_child - p_parent).abs() < 1e-14);
    }
}
