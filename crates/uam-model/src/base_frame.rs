//! Forward dynamics of the floating base plus a serial arm of revolute joints in one pass, with
//! every spatial quantity expressed in the base frame B (Featherstone 2008, sec. 5.3 and 6.2, in a
//! common frame): `M(q) v_dot = tau - h(q, v) + sum_i J_i^T f_i` (docs/MODEL.md,
//! `M v_dot + h = S^T tau + J_c^T F_c`), the same equation as CRBA + RNEA + `L D L^T`
//! ([`crate::crba`], [`crate::rnea`], [`crate::forward_dynamics::ldlt_solve`]), which stay the
//! reference it is tested against.
//!
//! Why it is cheaper:
//! - In one frame the recursions are additions: twists `v_i = v_{i-1} + S_i qd_i`, spatial
//!   accelerations `a_i = a_{i-1} + v_{i-1} x S_i qd_i`, forces and composite inertias summed
//!   leaf to root without transforms; each body's inertia is moved to B once and shared by the
//!   bias (RNEA) and the mass matrix (CRBA); the mass matrix's joint entries are `S_j . (C_i S_i)`.
//! - The first arm body's inertia in B is evaluated from its joint angle's `(sin, cos)` in a form
//!   split once per robot (`joint_inertia.rs`) instead of being rotated and shifted.
//! - The mass matrix is solved by its structure `M = [[A, B], [B^T, D]]` (Schur complement of the
//!   joint block): `A` is the whole robot's composite rigid-body inertia in B, inverted in closed
//!   form through its centre of mass (`A [v; w] = [f; n]` gives `I_c w = n - c x f`,
//!   `v = f / m + c x w`), and only the `n x n` complement `D - B^T A^-1 B` is factorized.
//!
//! `M` is positive definite exactly when `A` and the complement are, so the pivots' signs decide
//! `None` as the dense factorization did.
//!
//! A robot whose arm is two joints about coordinate axes with identity origin rotations (the
//! shipped robot) takes the written-out pass of `elementary_arm.rs` instead, tested equal
//! to this one.

use nalgebra::Vector3;

use crate::data::{Data, VelocityVector};
use crate::dispatch::with_joint_count;
use crate::elementary_arm::forward_dynamics_elementary;
use crate::error::{DynamicsError, check_links};
use crate::params::RobotParams;
use crate::rnea::ExternalForce;
use crate::spatial::{Force, Inertia, Motion, Placement};

/// Forward dynamics on the kinematics in `data` (after [`crate::forward_kinematics`]); see
/// [`crate::forward_dynamics_on_kinematics`].
#[inline]
pub(crate) fn forward_dynamics_base_frame(
    robot: &RobotParams,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    check_links(ext, robot.n_bodies())?;
    match robot.elementary_arm() {
        Some(arm) => forward_dynamics_elementary(arm, data, v, tau, ext, g_m_s2),
        None => forward_dynamics_any(robot, data, v, tau, ext, g_m_s2),
    }
}

/// [`forward_dynamics_base_frame`] by the pass for any robot (the reference of the written-out
/// two-joint pass, `elementary_arm.rs`).
#[cfg(test)]
pub(crate) fn forward_dynamics_generic(
    robot: &RobotParams,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    check_links(ext, robot.n_bodies())?;
    forward_dynamics_any(robot, data, v, tau, ext, g_m_s2)
}

/// The pass for any robot, after the caller's check of the external forces' links.
#[inline]
fn forward_dynamics_any(
    robot: &RobotParams,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    with_joint_count!(robot.n_joints(), forward_dynamics_n(robot, data, v, tau, ext, g_m_s2))
        .ok_or(DynamicsError::NotPositiveDefinite)
}

/// `a + b` for spatial motions.
#[inline(always)]
fn add_motion(a: &Motion, b: &Motion) -> Motion {
    Motion { lin: a.lin + b.lin, ang: a.ang + b.ang }
}

/// `a + b` for spatial forces.
#[inline(always)]
fn add_force(a: &Force, b: &Force) -> Force {
    Force { lin: a.lin + b.lin, ang: a.ang + b.ang }
}

/// The power pairing `m . f`.
#[inline(always)]
fn dot(m: &Motion, f: &Force) -> f64 {
    m.lin.dot(&f.lin) + m.ang.dot(&f.ang)
}

/// `x > 0` and finite (false for NaN), without branches.
#[inline(always)]
fn positive_finite(x: f64) -> bool {
    (x > 0.0) & (x < f64::INFINITY)
}

/// The Newton-Euler force `I a + v x* (I v) - f_ext` of one body (all in one frame).
#[inline(always)]
fn body_force(i: &Inertia, v: &Motion, a: &Motion, f_ext: &Force) -> Force {
    let ia = i.mul_motion(a);
    let vxh = v.cross_force(&i.mul_motion(v));
    Force { lin: ia.lin + vxh.lin - f_ext.lin, ang: ia.ang + vxh.ang - f_ext.ang }
}

/// The solve `A x = f` of a rigid-body spatial inertia `A` (mass `m`, first moment `h = m c`,
/// rotational inertia `I_o` about the frame origin), through its centre of mass:
/// `I_c w = n - c x f`, `v = f / m + c x w` with `I_c = I_o - m (|c|^2 1 - c c^T)`, `I_c`
/// factorized as `L D L^T` (3 x 3).
struct RigidBodySolve {
    inv_mass: f64,
    c: Vector3<f64>,
    l10: f64,
    l20: f64,
    l21: f64,
    d_inv: [f64; 3],
}

impl RigidBodySolve {
    /// `None` unless the mass and the pivots of `I_c` are positive and finite.
    #[inline(always)]
    fn new(a: &Inertia) -> Option<Self> {
        let m = a.mass_kg;
        let inv_mass = 1.0 / m;
        let c = a.h * inv_mass;
        let hc = a.h.dot(&c);
        let i = &a.rot_o;
        // I_c = I_o + h c^T - (h . c) 1 (symmetric; lower triangle used).
        let i00 = i[(0, 0)] + a.h.x * c.x - hc;
        let i10 = i[(1, 0)] + a.h.y * c.x;
        let i11 = i[(1, 1)] + a.h.y * c.y - hc;
        let i20 = i[(2, 0)] + a.h.z * c.x;
        let i21 = i[(2, 1)] + a.h.z * c.y;
        let i22 = i[(2, 2)] + a.h.z * c.z - hc;
        let d0 = i00;
        let d0_inv = 1.0 / d0;
        let l10 = i10 * d0_inv;
        let l20 = i20 * d0_inv;
        let d1 = i11 - l10 * i10;
        let d1_inv = 1.0 / d1;
        let w21 = i21 - l20 * i10;
        let l21 = w21 * d1_inv;
        let d2 = i22 - l20 * i20 - l21 * w21;
        // One branch for all pivots (a bad pivot only spoils numbers computed after it).
        if !(positive_finite(m) & positive_finite(d0) & positive_finite(d1) & positive_finite(d2)) {
            return None;
        }
        Some(Self { inv_mass, c, l10, l20, l21, d_inv: [d0_inv, d1_inv, 1.0 / d2] })
    }

    /// The motion `x` with `A x = f`.
    #[inline(always)]
    fn solve(&self, f: &Force) -> Motion {
        let r = f.ang - self.c.cross(&f.lin);
        let y0 = r.x;
        let y1 = r.y - self.l10 * y0;
        let y2 = r.z - self.l20 * y0 - self.l21 * y1;
        let z2 = y2 * self.d_inv[2];
        let z1 = y1 * self.d_inv[1] - self.l21 * z2;
        let z0 = y0 * self.d_inv[0] - self.l10 * z1 - self.l20 * z2;
        let w = Vector3::new(z0, z1, z2);
        Motion { lin: f.lin * self.inv_mass + self.c.cross(&w), ang: w }
    }
}

/// Solves `S x = r` for a symmetric positive definite `N x N` matrix given by its lower triangle
/// (`s[i][j]`, `j <= i`) by `L D L^T`; `None` on a non-positive or non-finite pivot.
#[inline(always)]
fn ldlt_solve_lower<const N: usize>(s: &[[f64; N]; N], r: &[f64; N]) -> Option<[f64; N]> {
    let mut l = [[0.0_f64; N]; N];
    let mut d_inv = [0.0_f64; N];
    let mut w = [0.0_f64; N];
    let mut pivots_ok = true;
    for i in 0..N {
        for j in 0..i {
            let mut x = s[i][j];
            for k in 0..j {
                x -= w[k] * l[j][k];
            }
            w[j] = x;
            l[i][j] = x * d_inv[j];
        }
        let mut d = s[i][i];
        for k in 0..i {
            d -= w[k] * l[i][k];
        }
        pivots_ok &= positive_finite(d);
        d_inv[i] = 1.0 / d;
    }
    if !pivots_ok {
        return None;
    }
    let mut x = *r;
    for i in 0..N {
        for k in 0..i {
            x[i] -= l[i][k] * x[k];
        }
    }
    for i in 0..N {
        x[i] *= d_inv[i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            x[i] -= l[k][i] * x[k];
        }
    }
    Some(x)
}

/// [`forward_dynamics_base_frame`] for a robot of `N` joints.
#[inline]
fn forward_dynamics_n<const N: usize>(
    robot: &RobotParams,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Option<VelocityVector> {
    let axes = robot.axes();
    let x_WB = &data.x_world[0];
    // Body i+1's pose in B, its joint's motion subspace S (a unit twist) and its inertia, in B.
    let mut s_B = [Motion::default(); N];
    let mut inertia_B = [Inertia::default(); N];
    let mut x_Bi = Placement::default();
    for i in 0..N {
        x_Bi = if i == 0 {
            data.x_parent[1]
        } else {
            // `x_Bi.compose(&data.x_parent[i + 1])`, by the joint's structure.
            let (sin_q, cos_q) = data.joint_sin_cos[i + 1];
            let x = &data.x_parent[i + 1];
            robot.joint_rotations()[i].compose_onto(&x_Bi, &x.rot, &x.pos, sin_q, cos_q)
        };
        let a = robot.joint_rotations()[i].axis_in(&x_Bi.rot, &axes[i]);
        s_B[i] = Motion { lin: x_Bi.pos.cross(&a), ang: a };
        inertia_B[i] = if i == 0 {
            // Body 1 is on the base: its inertia in B from the joint angle's (sin, cos).
            let (sin_q, cos_q) = data.joint_sin_cos[1];
            robot.joint_inertias()[0].at(sin_q, cos_q)
        } else {
            robot.body_inertia(i + 1).to_parent(&x_Bi)
        };
    }
    // External forces as wrenches about B's origin, in B.
    let mut f_ext_base = Force::default();
    let mut f_ext = [Force::default(); N];
    // (The caller checked every `e.link <= N`.)
    for e in ext {
        let torque_W = (e.point_W - x_WB.pos).cross(&e.force_W) + e.torque_W;
        let f = Force { lin: x_WB.rot.tr_mul(&e.force_W), ang: x_WB.rot.tr_mul(&torque_W) };
        let slot = if e.link == 0 { &mut f_ext_base } else { &mut f_ext[e.link - 1] };
        *slot = add_force(slot, &f);
    }
    // Bias h = C v + g (RNEA with v_dot = 0): gravity as an upward acceleration of the base.
    // a_0 = -g_B = g R_WB^T z_W (g times the third row of R_WB).
    let r = &x_WB.rot;
    let a_base = Motion {
        lin: Vector3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]) * g_m_s2,
        ang: Vector3::zeros(),
    };
    let v_base =
        Motion { lin: Vector3::new(v[0], v[1], v[2]), ang: Vector3::new(v[3], v[4], v[5]) };
    let body0 = robot.body_inertia(0);
    // The base's I a_0 with a_0 purely linear is (m a, h x a).
    let h0 = body0.mul_motion(&v_base);
    let vxh0 = v_base.cross_force(&h0);
    let mut f_base = Force {
        lin: a_base.lin * body0.mass_kg + vxh0.lin - f_ext_base.lin,
        ang: body0.h.cross(&a_base.lin) + vxh0.ang - f_ext_base.ang,
    };
    let mut f = [Force::default(); N];
    let (mut v_i, mut a_i) = (v_base, a_base);
    for i in 0..N {
        let s_qd = Motion { lin: s_B[i].lin * v[6 + i], ang: s_B[i].ang * v[6 + i] };
        a_i = add_motion(&a_i, &v_i.cross_motion(&s_qd));
        v_i = add_motion(&v_i, &s_qd);
        f[i] = body_force(&inertia_B[i], &v_i, &a_i, &f_ext[i]);
    }
    // Leaf to root: subtree forces (the joint rows of the bias) and composite inertias (in
    // place: `composite[i]` becomes the inertia of bodies i+1..=N).
    let mut rhs_joint = [0.0_f64; N];
    let mut composite = inertia_B;
    for i in (0..N).rev() {
        if i + 1 < N {
            f[i] = add_force(&f[i], &f[i + 1]);
            composite[i] = composite[i].add(&composite[i + 1]);
        }
        rhs_joint[i] = tau[6 + i] - dot(&s_B[i], &f[i]);
    }
    let mut composite_base = *body0;
    if N > 0 {
        f_base = add_force(&f_base, &f[0]);
        composite_base = composite_base.add(&composite[0]);
    }
    let rhs_base = Force {
        lin: Vector3::new(tau[0], tau[1], tau[2]) - f_base.lin,
        ang: Vector3::new(tau[3], tau[4], tau[5]) - f_base.ang,
    };
    // Mass matrix blocks: B's column i is F_i = C_i S_i, D_ji = S_j . F_i (j <= i) + armature.
    let mut col_B = [Force::default(); N];
    let mut d = [[0.0_f64; N]; N];
    for i in 0..N {
        let fi = composite[i].mul_motion(&s_B[i]);
        col_B[i] = fi;
        for j in 0..i {
            d[i][j] = dot(&s_B[j], &fi);
        }
        d[i][i] = dot(&s_B[i], &fi) + robot.armature_kg_m2(i);
    }
    // Schur complement of the joint block: (D - B^T A^-1 B) x_j = r_j - B^T A^-1 r_b,
    // x_b = A^-1 (r_b - B x_j).
    let a_solve = RigidBodySolve::new(&composite_base)?;
    let z = a_solve.solve(&rhs_base);
    let mut y = [Motion::default(); N];
    for i in 0..N {
        y[i] = a_solve.solve(&col_B[i]);
    }
    let mut x_base = z;
    let mut out = VelocityVector::zeros();
    if N > 0 {
        for i in 0..N {
            for j in 0..=i {
                d[i][j] -= dot(&y[j], &col_B[i]);
            }
            rhs_joint[i] -= dot(&z, &col_B[i]);
        }
        let x_joint = ldlt_solve_lower(&d, &rhs_joint)?;
        for i in 0..N {
            x_base.lin -= y[i].lin * x_joint[i];
            x_base.ang -= y[i].ang * x_joint[i];
            out[6 + i] = x_joint[i];
        }
    }
    for k in 0..3 {
        out[k] = x_base.lin[k];
        out[3 + k] = x_base.ang[k];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3};

    fn body() -> Inertia {
        let ic = Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.02, 0.003, -0.002, 0.003, 0.05);
        let r = Rotation3::from_euler_angles(0.3, -0.2, 0.9).into_inner();
        Inertia::from_com(2.4, Vector3::new(0.05, -0.03, 0.08), r * ic * r.transpose())
    }

    /// The closed-form solve inverts `I x` (the spatial inertia's product) for several wrenches.
    #[test]
    fn rigid_body_solve_inverts_the_spatial_inertia() {
        let a = body();
        let solver = RigidBodySolve::new(&a).unwrap();
        for f in [
            Force { lin: Vector3::new(1.0, -2.0, 0.5), ang: Vector3::new(0.1, 0.3, -0.2) },
            Force { lin: Vector3::zeros(), ang: Vector3::new(0.0, 0.0, 1.0) },
            Force { lin: Vector3::new(0.0, 30.0, 0.0), ang: Vector3::zeros() },
        ] {
            let x = solver.solve(&f);
            let back = a.mul_motion(&x);
            let err = (back.lin - f.lin).norm() + (back.ang - f.ang).norm();
            assert!(err < 1e-14 * (1.0 + f.lin.norm() + f.ang.norm()), "{err:e}");
        }
    }

    /// A massless, non-finite or rotationally indefinite inertia is rejected.
    #[test]
    fn rigid_body_solve_rejects_bad_inertias() {
        let good = body();
        let mut zero_mass = good;
        zero_mass.mass_kg = 0.0;
        let mut nan = good;
        nan.rot_o[(1, 1)] = f64::NAN;
        let mut inf = good;
        inf.rot_o[(2, 2)] = f64::INFINITY;
        // Rotational inertia about the CoM with a negative principal value.
        let c = good.com_m().unwrap();
        let bad_ic = Matrix3::from_diagonal(&Vector3::new(0.03, -0.01, 0.05));
        let indefinite = Inertia::from_com(good.mass_kg, c, bad_ic);
        for (name, i) in [("mass", zero_mass), ("nan", nan), ("inf", inf), ("indef", indefinite)] {
            assert!(RigidBodySolve::new(&i).is_none(), "{name}");
        }
    }

    /// The small `L D L^T` solves every size from 1 to 6 and rejects a non-positive pivot.
    #[test]
    fn lower_ldlt_solves_and_rejects() {
        fn check<const N: usize>() {
            let mut s = [[0.0; N]; N];
            let mut r = [0.0; N];
            for i in 0..N {
                for j in 0..=i {
                    s[i][j] = 1.0 / (1.0 + (i + j) as f64) + if i == j { 0.5 } else { 0.0 };
                }
                r[i] = i as f64 - 1.5;
            }
            let x = ldlt_solve_lower(&s, &r).unwrap();
            for i in 0..N {
                let row: f64 = (0..N).map(|j| s[i.max(j)][i.min(j)] * x[j]).sum();
                assert!((row - r[i]).abs() < 1e-13, "N = {N}, row {i}");
            }
            let mut bad = s;
            bad[N - 1][N - 1] = -1.0;
            assert!(ldlt_solve_lower(&bad, &r).is_none(), "N = {N}");
            bad[N - 1][N - 1] = f64::NAN;
            assert!(ldlt_solve_lower(&bad, &r).is_none(), "N = {N}");
        }
        check::<1>();
        check::<2>();
        check::<3>();
        check::<4>();
        check::<5>();
        check::<6>();
    }
}
