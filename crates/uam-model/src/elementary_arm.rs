//! Forward dynamics of the floating base plus two revolute joints about elementary axes (`+-e_k`)
//! with identity origin rotations (the shipped robots' arm), written out: the same equation as
//! [`crate::base_frame`] (`M v_dot = tau - h + sum_i J_i^T f_i`), computed by the same
//! algorithms (Newton-Euler for the bias, composite inertias for the mass matrix, the Schur
//! complement of the joint block for the solve), in fewer operations:
//!
//! - Every body's quantities are held in its own frame, where its inertia is a constant and its
//!   joint's motion subspace is the unit twist `(0, e_k)`: a joint's row of the bias is one
//!   entry of the body's subtree force, the mass matrix's joint entries are entries of the
//!   composite inertias and of the columns, and crossing a joint is a rotation about a
//!   coordinate axis (4 multiplications per vector, [`rot_tr`]) and a shift by a constant offset.
//!   The axis index `k` of each joint is a constant of the instance (`K1`, `K2`), so the zeros of
//!   the rotations and subspaces are skipped at compile time; a joint about `-e_k` is a joint
//!   about `+e_k` at the opposite angle, rate and torque.
//! - A body's Newton-Euler force `I a + v x* (I v)` is formed at its centre of mass
//!   (`F = m a_c`, `N_c = I_c alpha + w x (I_c w)`, then moved to the frame origin), 3 x 3
//!   inertias are held as their 6 distinct entries.
//! - The solve with the whole robot's inertia `A` (Schur complement of the joint block) works in
//!   its centre-of-mass coordinates: with `I_c = L D L^T`, `f . A^-1 g = f_lin . g_lin / m +
//!   (L^-1 f')^T D^-1 (L^-1 g')`, `f' = f_ang - c x f_lin`, so each of the three right-hand
//!   sides is shifted and forward-substituted once, the complement's entries are dot products,
//!   and the base's acceleration is one back substitution of their combination.
//!
//! [`crate::base_frame`]'s generic pass serves every other robot and is the reference this one
//! is tested equal to (and CRBA + RNEA + `L D L^T` behind it).

use nalgebra::Matrix3;

use crate::data::{Data, VelocityVector};
use crate::error::DynamicsError;
use crate::joint_inertia::JointInertia;
use crate::rnea::ExternalForce;
use crate::spatial::Inertia;

type V3 = [f64; 3];
/// A symmetric 3 x 3 matrix's entries `(0,0), (1,1), (2,2), (1,0), (2,0), (2,1)`.
type Sym = [f64; 6];

/// The index of entry `(a, b)` in a [`Sym`].
#[inline(always)]
const fn si(a: usize, b: usize) -> usize {
    if a == b { a } else { a + b + 2 }
}

/// `(I, J)` with `(K, I, J)` a cyclic permutation of `(0, 1, 2)`.
#[inline(always)]
const fn ij(k: usize) -> (usize, usize) {
    ((k + 1) % 3, (k + 2) % 3)
}

#[inline(always)]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `S x` for a symmetric `S`.
#[inline(always)]
fn sym_mul(s: &Sym, x: V3) -> V3 {
    [
        s[0] * x[0] + s[3] * x[1] + s[4] * x[2],
        s[3] * x[0] + s[1] * x[1] + s[5] * x[2],
        s[4] * x[0] + s[5] * x[1] + s[2] * x[2],
    ]
}

fn sym_of(m: &Matrix3<f64>) -> Sym {
    [m[(0, 0)], m[(1, 1)], m[(2, 2)], m[(1, 0)], m[(2, 0)], m[(2, 1)]]
}

/// `R^T x` for `R = Rot(e_K, q)` given by `(sin q, cos q)` (a parent vector in the child frame).
#[inline(always)]
fn rot_tr<const K: usize>(s: f64, c: f64, x: V3) -> V3 {
    let (i, j) = ij(K);
    let mut r = x;
    r[i] = c * x[i] + s * x[j];
    r[j] = c * x[j] - s * x[i];
    r
}

/// `R x` for `R = Rot(e_K, q)` (a child vector in the parent frame).
#[inline(always)]
fn rot<const K: usize>(s: f64, c: f64, x: V3) -> V3 {
    let (i, j) = ij(K);
    let mut r = x;
    r[i] = c * x[i] - s * x[j];
    r[j] = s * x[i] + c * x[j];
    r
}

/// `e_K x h`.
#[inline(always)]
fn e_cross<const K: usize>(h: V3) -> V3 {
    let (i, j) = ij(K);
    let mut r = [0.0; 3];
    r[i] = -h[j];
    r[j] = h[i];
    r
}

/// A rigid body's inertia about its frame's origin: mass, first moment `h = m c`, rotational
/// inertia `I_O` (6 entries).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Rigid {
    m: f64,
    h: V3,
    io: Sym,
}

impl Rigid {
    fn of(i: &Inertia) -> Self {
        Self { m: i.mass_kg, h: i.h.into(), io: sym_of(&i.rot_o) }
    }

    #[inline(always)]
    fn add(&self, o: &Rigid) -> Rigid {
        let mut io = self.io;
        for (a, b) in io.iter_mut().zip(&o.io) {
            *a += b;
        }
        Rigid { m: self.m + o.m, h: add(self.h, o.h), io }
    }

    /// This inertia (in a child frame at `Rot(e_K, q)`, offset `p` in the parent) in the parent
    /// frame: `h' = R h + m p`, `I' = R I_O R^T + 2 (p . u) 1 - (u p^T + p u^T)`,
    /// `u = R h + m p / 2` (as [`Inertia::to_parent`]; `R I_O R^T` keeps entry `KK`, turns the
    /// `(IK, JK)` pair by `q` and the `IJ` block by `q` on both sides).
    #[inline(always)]
    fn in_parent<const K: usize>(&self, s: f64, c: f64, p: V3) -> Rigid {
        let (i, j) = ij(K);
        let o = &self.io;
        let (a, b, d) = (o[si(i, i)], o[si(i, j)], o[si(j, j)]);
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let t = 2.0 * cs * b;
        let mut r = [0.0; 6];
        r[si(K, K)] = o[si(K, K)];
        r[si(i, K)] = c * o[si(i, K)] - s * o[si(j, K)];
        r[si(j, K)] = s * o[si(i, K)] + c * o[si(j, K)];
        r[si(i, i)] = cc * a + ss * d - t;
        r[si(j, j)] = ss * a + cc * d + t;
        r[si(i, j)] = cs * (a - d) + (cc - ss) * b;
        let hr = rot::<K>(s, c, self.h);
        let mp = scale(p, self.m);
        let u = add(hr, scale(mp, 0.5));
        let s2 = 2.0 * dot(p, u);
        for k in 0..3 {
            r[k] += s2 - 2.0 * u[k] * p[k];
        }
        r[3] -= u[1] * p[0] + p[1] * u[0];
        r[4] -= u[2] * p[0] + p[2] * u[0];
        r[5] -= u[2] * p[1] + p[2] * u[1];
        Rigid { m: self.m, h: add(hr, mp), io: r }
    }
}

/// Body 1 plus body 2 (in frame 1) as a function of joint 2's angle,
/// `K_0 + c K_c + s K_s + s^2 K_ss + c s K_cs` and `h_0 + c h_c + s h_s`
/// ([`JointInertia`], body 1's constant inertia added to `K_0` and `h_0`). About `e_K` the
/// rotation keeps entry `KK` of `R I R^T` and turns the others by `q` (once for `IK`, `JK`, twice
/// for the `IJ` block), and the parallel-axis shift is linear in `R h`: the `ss` and `cs` parts of
/// `KK`, `IK`, `JK` and the `c`, `s` parts of `h_K` are exact zeros (products by the zeros of
/// the split rotation), skipped by [`Self::at`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Composite1 {
    m: f64,
    k: [Sym; 5],
    h: [V3; 3],
}

impl Composite1 {
    fn new(body1: &Inertia, body2: &Inertia, p2: &nalgebra::Vector3<f64>, k2: usize) -> Self {
        let axis = nalgebra::Vector3::ith(k2, 1.0);
        let split = JointInertia::new(body2, &Matrix3::identity(), p2, &axis);
        let (m2, k, h) = split.parts();
        let mut k = *k;
        let b1 = sym_of(&body1.rot_o);
        for (e, b) in k[0].iter_mut().zip(&b1) {
            *e += b;
        }
        Self { m: body1.mass_kg + m2, k, h: [(h[0] + body1.h).into(), h[1].into(), h[2].into()] }
    }

    /// The composite inertia of bodies 1 and 2 in frame 1 at `(sin q_2, cos q_2)`.
    #[inline(always)]
    fn at<const K: usize>(&self, s: f64, c: f64) -> Rigid {
        let (i, j) = ij(K);
        let (ss, cs) = (s * s, c * s);
        let [k0, kc, ks, kss, kcs] = &self.k;
        let mut io = [0.0; 6];
        for e in [si(K, K), si(i, K), si(j, K)] {
            io[e] = k0[e] + c * kc[e] + s * ks[e];
        }
        for e in [si(i, i), si(j, j), si(i, j)] {
            io[e] = k0[e] + c * kc[e] + s * ks[e] + ss * kss[e] + cs * kcs[e];
        }
        let [h0, hc, hs] = &self.h;
        let mut h = *h0;
        h[i] += c * hc[i] + s * hs[i];
        h[j] += c * hc[j] + s * hs[j];
        Rigid { m: self.m, h, io }
    }
}

/// A body's constants for its Newton-Euler force at its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ComBody {
    m: f64,
    c: V3,
    ic: Sym,
}

impl ComBody {
    fn of(i: &Inertia) -> Self {
        // A robot's bodies have positive mass (checked on loading).
        let c = i.com_m().unwrap_or_default();
        let ic = i.inertia_com_kg_m2().unwrap_or_else(Matrix3::zeros);
        Self { m: i.mass_kg, c: c.into(), ic: sym_of(&ic) }
    }

    /// `I a + v x* (I v)` about the frame origin for twist `(vl, w)` and spatial acceleration
    /// `(al, alpha)`: at the centre of mass `F = m (al + alpha x c + w x v_c)`,
    /// `v_c = vl + w x c`, `N_c = I_c alpha + w x (I_c w)`, and `N = N_c + c x F`.
    #[inline(always)]
    fn force(&self, vl: V3, w: V3, al: V3, alpha: V3) -> (V3, V3) {
        let vc = add(vl, cross(w, self.c));
        let ac = add(add(al, cross(alpha, self.c)), cross(w, vc));
        let f = scale(ac, self.m);
        let n =
            add(add(sym_mul(&self.ic, alpha), cross(w, sym_mul(&self.ic, w))), cross(self.c, f));
        (f, n)
    }

    /// [`Self::force`] with `alpha_K = 0` (`alpha = (alpha_I, alpha_J)` in the plane of `e_K`).
    #[inline(always)]
    fn force_in_plane<const K: usize>(&self, vl: V3, w: V3, al: V3, alpha: V3) -> (V3, V3) {
        let (i, j) = ij(K);
        let (ai, aj) = (alpha[i], alpha[j]);
        let c = self.c;
        let vc = add(vl, cross(w, c));
        // alpha x c with alpha_K = 0.
        let mut axc = [0.0; 3];
        axc[K] = ai * c[j] - aj * c[i];
        axc[i] = aj * c[K];
        axc[j] = -(ai * c[K]);
        let ac = add(add(al, axc), cross(w, vc));
        let f = scale(ac, self.m);
        let ic = &self.ic;
        let ic_alpha = [
            ic[si(0, i)] * ai + ic[si(0, j)] * aj,
            ic[si(1, i)] * ai + ic[si(1, j)] * aj,
            ic[si(2, i)] * ai + ic[si(2, j)] * aj,
        ];
        let n = add(add(ic_alpha, cross(w, sym_mul(ic, w))), cross(c, f));
        (f, n)
    }

    /// [`Self::force`] with `alpha = 0` and the centre of mass at the origin (`c = 0`).
    #[inline(always)]
    fn force_at_com(&self, vl: V3, w: V3, al: V3) -> (V3, V3) {
        let f = scale(add(al, cross(w, vl)), self.m);
        (f, cross(w, sym_mul(&self.ic, w)))
    }

    /// [`Self::force`] with `alpha = 0`.
    #[inline(always)]
    fn force_no_alpha(&self, vl: V3, w: V3, al: V3) -> (V3, V3) {
        let vc = add(vl, cross(w, self.c));
        let ac = add(al, cross(w, vc));
        let f = scale(ac, self.m);
        let n = add(cross(w, sym_mul(&self.ic, w)), cross(self.c, f));
        (f, n)
    }
}

/// The constants of a robot whose arm is two revolute joints about `sign_i e_{k_i}` with identity
/// origin rotations (built once per robot; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ElementaryArm {
    k: [usize; 2],
    sign: [f64; 2],
    /// Joint origins in the parent frame.
    p: [V3; 2],
    com: [ComBody; 3],
    rigid: [Rigid; 3],
    /// Bodies 1 and 2 in frame 1.
    composite1: Composite1,
    /// The base's centre of mass is its frame's origin (a robot TOML's B).
    base_at_com: bool,
    armature: [f64; 2],
}

impl ElementaryArm {
    /// `Some` for a robot of two joints, each about `+-e_k` exactly with an identity origin
    /// rotation.
    pub(crate) fn new(
        bodies: &[Inertia],
        origins: &[crate::spatial::Placement],
        axes: &[nalgebra::Vector3<f64>],
        armature: [f64; 2],
    ) -> Option<Self> {
        if bodies.len() != 3 || origins.len() != 2 || axes.len() != 2 {
            return None;
        }
        let mut k = [0; 2];
        let mut sign = [1.0; 2];
        for j in 0..2 {
            if origins[j].rot != Matrix3::identity() {
                return None;
            }
            let (kj, sj) = (0..3).find_map(|kk| {
                let e = nalgebra::Vector3::ith(kk, 1.0);
                [1.0, -1.0].into_iter().find(|s| axes[j] == e * *s).map(|s| (kk, s))
            })?;
            k[j] = kj;
            sign[j] = sj;
        }
        Some(Self {
            k,
            sign,
            p: [origins[0].pos.into(), origins[1].pos.into()],
            com: [ComBody::of(&bodies[0]), ComBody::of(&bodies[1]), ComBody::of(&bodies[2])],
            rigid: [Rigid::of(&bodies[0]), Rigid::of(&bodies[1]), Rigid::of(&bodies[2])],
            composite1: Composite1::new(&bodies[1], &bodies[2], &origins[1].pos, k[1]),
            base_at_com: bodies[0].h == nalgebra::Vector3::zeros(),
            armature,
        })
    }
}

/// The forward dynamics of the robot with the constants `arm` on the kinematics in `data`; an
/// error if the mass matrix is not positive definite (or not finite). The caller checked every
/// `e.link <= 2`.
#[inline]
pub(crate) fn forward_dynamics_elementary(
    arm: &ElementaryArm,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    macro_rules! go {
        ($k1:literal, $k2:literal) => {
            fd::<$k1, $k2>(arm, data, v, tau, ext, g_m_s2)
        };
    }
    match (arm.k[0], arm.k[1]) {
        (0, 0) => go!(0, 0),
        (0, 1) => go!(0, 1),
        (0, _) => go!(0, 2),
        (1, 0) => go!(1, 0),
        (1, 1) => go!(1, 1),
        (1, _) => go!(1, 2),
        (_, 0) => go!(2, 0),
        (_, 1) => go!(2, 1),
        (_, _) => go!(2, 2),
    }
}

/// `f` (in a child frame at `Rot(e_K, q)`, offset `p`) about the parent's origin, in the parent.
#[inline(always)]
fn force_to_parent<const K: usize>(s: f64, c: f64, p: V3, f: (V3, V3)) -> (V3, V3) {
    let lin = rot::<K>(s, c, f.0);
    (lin, add(rot::<K>(s, c, f.1), cross(p, lin)))
}

/// [`forward_dynamics_elementary`] with joint 1 about `e_K1`, joint 2 about `e_K2` (signs folded).
#[inline(always)]
fn fd<const K1: usize, const K2: usize>(
    arm: &ElementaryArm,
    data: &Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    let [sg1, sg2] = arm.sign;
    let [p1, p2] = arm.p;
    // Joint about `sign e_k` at angle q = joint about `e_k` at `sign q`.
    let (s1, c1) = data.joint_sin_cos[1];
    let (s2, c2) = data.joint_sin_cos[2];
    let (s1, s2) = (s1 * sg1, s2 * sg2);
    let (qd1, qd2) = (v[6] * sg1, v[7] * sg2);
    // External wrenches about each body's origin, in its frame (the kinematics' poses in W).
    let mut fe: [(V3, V3); 3] = [([0.0; 3], [0.0; 3]); 3];
    for e in ext {
        let x = &data.x_world[e.link];
        let torque_W = (e.point_W - x.pos).cross(&e.force_W) + e.torque_W;
        let slot = &mut fe[e.link];
        slot.0 = add(slot.0, x.rot.tr_mul(&e.force_W).into());
        slot.1 = add(slot.1, x.rot.tr_mul(&torque_W).into());
    }
    // Outward: twists and (velocity-product and gravity) accelerations, each in its body's frame.
    // Gravity is an upward acceleration of the base: a_0 = g R_WB^T z_W.
    let r_wb = &data.x_world[0].rot;
    let a0 = [r_wb[(2, 0)] * g_m_s2, r_wb[(2, 1)] * g_m_s2, r_wb[(2, 2)] * g_m_s2];
    let v0 = [v[0], v[1], v[2]];
    let w0 = [v[3], v[4], v[5]];
    let (i1, j1) = ij(K1);
    let (i2, j2) = ij(K2);
    let v1 = rot_tr::<K1>(s1, c1, add(v0, cross(w0, p1)));
    let mut w1 = rot_tr::<K1>(s1, c1, w0);
    w1[K1] += qd1;
    // a_1 = X_1 a_0 + v_1 x (0, qd_1 e_K1), with a_0 linear.
    let mut a1 = rot_tr::<K1>(s1, c1, a0);
    a1[i1] += qd1 * v1[j1];
    a1[j1] -= qd1 * v1[i1];
    let mut al1 = [0.0; 3];
    al1[i1] = qd1 * w1[j1];
    al1[j1] = -qd1 * w1[i1];
    let v2 = rot_tr::<K2>(s2, c2, add(v1, cross(w1, p2)));
    let mut w2 = rot_tr::<K2>(s2, c2, w1);
    w2[K2] += qd2;
    let mut a2 = rot_tr::<K2>(s2, c2, add(a1, cross(al1, p2)));
    let mut al2 = rot_tr::<K2>(s2, c2, al1);
    a2[i2] += qd2 * v2[j2];
    a2[j2] -= qd2 * v2[i2];
    al2[i2] += qd2 * w2[j2];
    al2[j2] -= qd2 * w2[i2];
    let [b0, b1, b2] = &arm.com;
    let (f0l, f0a) =
        if arm.base_at_com { b0.force_at_com(v0, w0, a0) } else { b0.force_no_alpha(v0, w0, a0) };
    let (f1l, f1a) = b1.force_in_plane::<K1>(v1, w1, a1, al1);
    let f2 = b2.force(v2, w2, a2, al2);
    // Inward: subtree forces; a joint's bias row is entry K of its body's subtree torque.
    let f2 = (sub(f2.0, fe[2].0), sub(f2.1, fe[2].1));
    let r2 = tau[7] * sg2 - f2.1[K2];
    let f21 = force_to_parent::<K2>(s2, c2, p2, f2);
    let f1 = (add(sub(f1l, fe[1].0), f21.0), add(sub(f1a, fe[1].1), f21.1));
    let r1 = tau[6] * sg1 - f1.1[K1];
    let f10 = force_to_parent::<K1>(s1, c1, p1, f1);
    let rb_l = [
        tau[0] - (f0l[0] - fe[0].0[0] + f10.0[0]),
        tau[1] - (f0l[1] - fe[0].0[1] + f10.0[1]),
        tau[2] - (f0l[2] - fe[0].0[2] + f10.0[2]),
    ];
    let rb_a = [
        tau[3] - (f0a[0] - fe[0].1[0] + f10.1[0]),
        tau[4] - (f0a[1] - fe[0].1[1] + f10.1[1]),
        tau[5] - (f0a[2] - fe[0].1[2] + f10.1[2]),
    ];
    // Composite inertias: body 2 in frame 1 added to body 1, that in B added to the base.
    let [i0, _, i2b] = &arm.rigid;
    let c1i = arm.composite1.at::<K2>(s2, c2);
    let a = i0.add(&c1i.in_parent::<K1>(s1, c1, p1));
    // Mass matrix: joint columns F_i = C_i S_i (in B for the base block), joint block entries.
    let f2c = (e_cross::<K2>(i2b.h), [i2b.io[si(0, K2)], i2b.io[si(1, K2)], i2b.io[si(2, K2)]]);
    let f2c1 = force_to_parent::<K2>(s2, c2, p2, f2c);
    let d21 = f2c1.1[K1];
    let (b2l, b2a) = force_to_parent::<K1>(s1, c1, p1, f2c1);
    let f1c = (e_cross::<K1>(c1i.h), [c1i.io[si(0, K1)], c1i.io[si(1, K1)], c1i.io[si(2, K1)]]);
    let (b1l, b1a) = force_to_parent::<K1>(s1, c1, p1, f1c);
    let d11 = c1i.io[si(K1, K1)] + arm.armature[0];
    let d22 = i2b.io[si(K2, K2)] + arm.armature[1];
    // The base block A through its centre of mass: I_c = I_O + h c^T - (h . c) 1 = L D L^T.
    let inv_m = 1.0 / a.m;
    let c = scale(a.h, inv_m);
    let hc = dot(a.h, c);
    let o = &a.io;
    let i00 = o[0] + a.h[0] * c[0] - hc;
    let i10 = o[3] + a.h[1] * c[0];
    let i11 = o[1] + a.h[1] * c[1] - hc;
    let i20 = o[4] + a.h[2] * c[0];
    let i21 = o[5] + a.h[2] * c[1];
    let i22 = o[2] + a.h[2] * c[2] - hc;
    let e0 = 1.0 / i00;
    let l10 = i10 * e0;
    let l20 = i20 * e0;
    let dd1 = i11 - l10 * i10;
    let e1 = 1.0 / dd1;
    let w21 = i21 - l20 * i10;
    let l21 = w21 * e1;
    let dd2 = i22 - l20 * i20 - l21 * w21;
    let e2 = 1.0 / dd2;
    // `L^-1 (f_ang - c x f_lin)`.
    let fwd = |l: V3, an: V3| -> V3 {
        let r = sub(an, cross(c, l));
        let y1 = r[1] - l10 * r[0];
        [r[0], y1, r[2] - l20 * r[0] - l21 * y1]
    };
    let yr = fwd(rb_l, rb_a);
    let y1 = fwd(b1l, b1a);
    let y2 = fwd(b2l, b2a);
    let z1 = [y1[0] * e0, y1[1] * e1, y1[2] * e2];
    let z2 = [y2[0] * e0, y2[1] * e1, y2[2] * e2];
    // Schur complement of the joint block and its right-hand side.
    let s11 = d11 - (dot(b1l, b1l) * inv_m + dot(y1, z1));
    let s21 = d21 - (dot(b2l, b1l) * inv_m + dot(y2, z1));
    let s22 = d22 - (dot(b2l, b2l) * inv_m + dot(y2, z2));
    let q1 = r1 - (dot(b1l, rb_l) * inv_m + dot(z1, yr));
    let q2 = r2 - (dot(b2l, rb_l) * inv_m + dot(z2, yr));
    let ls = s21 / s11;
    let ds2 = s22 - ls * s21;
    // Every pivot positive (false for NaN) and none infinite (their sum finite, as all are
    // positive).
    let positive = a.m > 0.0 && i00 > 0.0 && dd1 > 0.0 && dd2 > 0.0 && s11 > 0.0 && ds2 > 0.0;
    if !(positive && a.m + i00 + dd1 + dd2 + s11 + ds2 < f64::INFINITY) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    let x2 = (q2 - ls * q1) / ds2;
    let x1 = q1 / s11 - ls * x2;
    // Base: A^-1 (r_b - F_1 x_1 - F_2 x_2), by linearity from the shifted, forward-substituted
    // right-hand sides.
    let lin = [
        rb_l[0] - b1l[0] * x1 - b2l[0] * x2,
        rb_l[1] - b1l[1] * x1 - b2l[1] * x2,
        rb_l[2] - b1l[2] * x1 - b2l[2] * x2,
    ];
    let u2 = (yr[2] - y1[2] * x1 - y2[2] * x2) * e2;
    let u1 = (yr[1] - y1[1] * x1 - y2[1] * x2) * e1 - l21 * u2;
    let u0 = (yr[0] - y1[0] * x1 - y2[0] * x2) * e0 - l10 * u1 - l20 * u2;
    let w = [u0, u1, u2];
    let vl = add(scale(lin, inv_m), cross(c, w));
    let mut out = VelocityVector::zeros();
    out[0] = vl[0];
    out[1] = vl[1];
    out[2] = vl[2];
    out[3] = w[0];
    out[4] = w[1];
    out[5] = w[2];
    out[6] = x1 * sg1;
    out[7] = x2 * sg2;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base_frame::{forward_dynamics_base_frame, forward_dynamics_generic};
    use crate::data::ConfigVector;
    use crate::kinematics::forward_kinematics;
    use crate::params::RobotParams;
    use nalgebra::{UnitQuaternion, Vector3};
    use proptest::prelude::*;

    fn axis_text(k: usize, sign: f64) -> String {
        let mut a = [0.0; 3];
        a[k] = sign;
        format!("{} {} {}", a[0], a[1], a[2])
    }

    /// A robot of two joints about `sign_j e_{k_j}` with the origins `p` and off-axis link
    /// centres of mass and products of inertia, as a robot TOML (base at its centre of mass) or
    /// as a URDF (base's centre of mass off its origin, rotated inertial frames).
    fn robot(k: [usize; 2], sign: [f64; 2], p: [[f64; 3]; 2], urdf: bool) -> RobotParams {
        let ax = |j: usize| axis_text(k[j], sign[j]);
        if urdf {
            let link = |name: &str, m: f64, c: &str, rpy: &str| {
                format!(
                    "<link name=\"{name}\"><inertial><origin xyz=\"{c}\" rpy=\"{rpy}\"/><mass value=\"{m}\"/><inertia ixx=\"4e-5\" ixy=\"5e-6\" ixz=\"-3e-6\" iyy=\"5e-5\" iyz=\"2e-6\" izz=\"3e-5\"/></inertial></link>\n"
                )
            };
            let joint = |j: usize, parent: &str, child: &str| {
                let q = p[j];
                format!(
                    "<joint name=\"j{j}\" type=\"continuous\"><parent link=\"{parent}\"/><child link=\"{child}\"/><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><axis xyz=\"{}\"/></joint>\n",
                    q[0],
                    q[1],
                    q[2],
                    ax(j)
                )
            };
            let text = format!(
                "<?xml version=\"1.0\"?>\n<robot name=\"el\">\n<link name=\"base\"><inertial><origin xyz=\"0.01 -0.02 0.015\" rpy=\"0.1 -0.05 0.2\"/><mass value=\"2.1\"/><inertia ixx=\"0.031\" ixy=\"0.001\" ixz=\"-0.0005\" iyy=\"0.029\" iyz=\"0.0007\" izz=\"0.052\"/></inertial></link>\n{}{}{}{}</robot>\n",
                link("l1", 0.15, "0.01 0.02 -0.03", "0.3 0.2 0.1"),
                link("l2", 0.2, "0.14 0.015 -0.01", "0.05 -0.1 0.2"),
                joint(0, "base", "l1"),
                joint(1, "l1", "l2"),
            );
            let path = std::env::temp_dir().join(format!(
                "uam-elementary-{}-{k:?}-{sign:?}-{:x}.urdf",
                std::process::id(),
                (p[0][0] * 1e9) as i64
            ));
            std::fs::write(&path, text).unwrap();
            let r = RobotParams::from_file(&path).unwrap();
            let _ = std::fs::remove_file(&path);
            return r;
        }
        let mut t = String::from(
            "name = \"el\"\n[base]\nmass_kg = 2.2\ninertia_kg_m2 = { xx = 0.031, yy = 0.027, zz = 0.052, xy = 0.001, xz = -0.0007, yz = 0.0004 }\n",
        );
        for j in 0..2 {
            let [x, y, z] = p[j];
            let a = [0.0, 1.0, 2.0].map(|i| if i as usize == k[j] { sign[j] } else { 0.0 });
            t += &format!(
                "[[joints]]\nname = \"j{j}\"\norigin_xyz_m = [{x}, {y}, {z}]\naxis = [{}, {}, {}]\nlink = {{ mass_kg = {}, com_m = [0.11, -0.02, 0.03], inertia_kg_m2 = {{ xx = 2e-4, yy = 2.2e-4, zz = 2.5e-4, xy = 1e-5, xz = -5e-6, yz = 8e-6 }} }}\n",
                a[0],
                a[1],
                a[2],
                0.09 + 0.03 * j as f64
            );
        }
        for j in 0..2 {
            t += &format!(
                "[[servos]]\nposition_gain_per_s = 50.0\nvelocity_gain_n_m_s_per_rad = 0.85\ntorque_limit_n_m = 4.1\nspeed_limit_rad_s = 4.8\narmature_kg_m2 = {}\n",
                0.002 + 0.003 * j as f64
            );
        }
        t += "[[rotors]]\nposition_m = [0.17, -0.17, 0.0]\nspin = \"ccw\"\nthrust_coefficient_n_s2_per_rad2 = 2.0e-5\ndrag_to_thrust_m = 0.016\nthrust_min_n = 0.0\nthrust_max_n = 20.0\ntime_constant_s = 0.03\n";
        t += "[end_effector]\nlink = 2\noffset_m = [0.1, 0.0, 0.0]\npad_radius_m = 0.03\n";
        RobotParams::from_toml_str(&t).unwrap()
    }

    /// The written-out pass against the generic one at a state; returns the relative error.
    #[allow(clippy::too_many_arguments)]
    fn compare(
        robot: &RobotParams,
        euler: [f64; 3],
        qj: [f64; 2],
        vel: [f64; 8],
        tau_in: [f64; 8],
        point: [f64; 3],
        force: [f64; 3],
        torque: [f64; 3],
    ) -> f64 {
        assert!(robot.elementary_arm().is_some());
        let mut q = ConfigVector::zeros();
        q[0] = 0.4;
        q[1] = -1.3;
        q[2] = 2.0;
        let att = UnitQuaternion::from_euler_angles(euler[0], euler[1], euler[2]);
        q[3] = att.coords.x;
        q[4] = att.coords.y;
        q[5] = att.coords.z;
        q[6] = att.coords.w;
        q[7] = qj[0];
        q[8] = qj[1];
        let mut data = Data::new();
        forward_kinematics(robot, &mut data, &q);
        let mut v = VelocityVector::zeros();
        let mut tau = VelocityVector::zeros();
        for i in 0..8 {
            v[i] = vel[i];
            tau[i] = tau_in[i];
        }
        let (pt, f, t) = (Vector3::from(point), Vector3::from(force), Vector3::from(torque));
        let ext = [
            ExternalForce { link: 2, point_W: pt, force_W: f, torque_W: t },
            ExternalForce { link: 1, point_W: -pt, force_W: f * 0.5, torque_W: -t },
            ExternalForce { link: 0, point_W: pt * 2.0, force_W: -f, torque_W: t * 0.3 },
            ExternalForce::at_point(2, pt * 0.5, f * 0.2),
        ];
        let g = crate::GRAVITY_M_S2;
        let want = forward_dynamics_generic(robot, &data, &v, &tau, &ext, g).unwrap();
        let got = forward_dynamics_base_frame(robot, &data, &v, &tau, &ext, g).unwrap();
        assert_eq!(got.rows(8, 4).norm(), 0.0);
        (got - want).norm() / want.norm()
    }

    /// Every pair of axes and signs, robot TOML and URDF bases, at fixed states: the written-out
    /// pass equals the generic one to 1e-12 relative (round-off: both are the same sums of
    /// products of O(1) terms, in other orders), and a joint angle that is not finite is an error.
    #[test]
    fn every_elementary_axis_pair_equals_the_generic_pass() {
        let p = [[0.1, 0.02, -0.05], [0.05, -0.01, 0.03]];
        let vel = [0.3, -0.1, 0.2, 0.5, -0.4, 0.3, 1.0, -0.7];
        let tau = [0.5, -0.3, 25.0, 0.1, -0.2, 0.05, 0.4, -0.3];
        for k1 in 0..3 {
            for k2 in 0..3 {
                for s1 in [1.0, -1.0] {
                    for s2 in [1.0, -1.0] {
                        for urdf in [false, true] {
                            let r = robot([k1, k2], [s1, s2], p, urdf);
                            for (e, qj) in
                                [([0.1, -0.2, 0.7], [0.3, -0.5]), ([2.0, 1.0, -2.5], [-2.9, 1.7])]
                            {
                                let err = compare(
                                    &r,
                                    e,
                                    qj,
                                    vel,
                                    tau,
                                    [0.7, 0.1, 1.1],
                                    [-5.0, 0.3, 1.0],
                                    [0.1, -0.2, 0.3],
                                );
                                assert!(
                                    err < 1e-12,
                                    "axes {k1} {k2}, signs {s1} {s2}, urdf {urdf}: {err:e}"
                                );
                            }
                        }
                        let r = robot([k1, k2], [s1, s2], p, false);
                        let mut data = Data::new();
                        let mut q = ConfigVector::zeros();
                        q[6] = 1.0;
                        q[8] = f64::NAN;
                        forward_kinematics(&r, &mut data, &q);
                        let z = VelocityVector::zeros();
                        let got = forward_dynamics_base_frame(&r, &data, &z, &z, &[], 9.81);
                        assert_eq!(got, Err(crate::DynamicsError::NotPositiveDefinite));
                    }
                }
            }
        }
        // The shipped robot takes the written-out pass; a robot with a rotated origin does not.
        let shipped = RobotParams::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap();
        assert!(shipped.elementary_arm().is_some());
        let skewed = RobotParams::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/test-3dof-skewed.urdf"
        ))
        .unwrap();
        assert!(skewed.elementary_arm().is_none());
    }

    /// The parts [`Composite1::at`] skips are exact zeros for every axis, and it equals body 1
    /// plus body 2 moved by [`Rigid::in_parent`] to round-off.
    #[test]
    fn composite_split_skips_only_zeros() {
        let ic = Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.02, 0.003, -0.002, 0.003, 0.05);
        let b1 = Inertia::from_com(0.09, Vector3::new(0.025, -0.01, 0.02), ic * 0.01);
        let b2 = Inertia::from_com(0.7, Vector3::new(0.12, -0.03, 0.05), ic);
        let p2 = Vector3::new(0.1, -0.05, -0.2);
        for k in 0..3 {
            let split = Composite1::new(&b1, &b2, &p2, k);
            let (i, j) = ij(k);
            for e in [si(k, k), si(i, k), si(j, k)] {
                assert_eq!((split.k[3][e], split.k[4][e]), (0.0, 0.0), "axis {k}, entry {e}");
            }
            assert_eq!((split.h[1][k], split.h[2][k]), (0.0, 0.0), "axis {k}");
            for t in [-3.1, -1.0, 0.0, 0.4, 2.0, 3.1] {
                let (s, c) = f64::sin_cos(t);
                let want = Rigid::of(&b1).add(&Rigid::of(&b2).in_parent_dyn(k, s, c, p2.into()));
                let got = match k {
                    0 => split.at::<0>(s, c),
                    1 => split.at::<1>(s, c),
                    _ => split.at::<2>(s, c),
                };
                assert_eq!(got.m, want.m);
                for e in 0..6 {
                    assert!((got.io[e] - want.io[e]).abs() < 1e-16, "axis {k}, q {t}");
                }
                for e in 0..3 {
                    assert!((got.h[e] - want.h[e]).abs() < 1e-16, "axis {k}, q {t}");
                }
            }
        }
    }

    impl Rigid {
        fn in_parent_dyn(&self, k: usize, s: f64, c: f64, p: V3) -> Rigid {
            match k {
                0 => self.in_parent::<0>(s, c, p),
                1 => self.in_parent::<1>(s, c, p),
                _ => self.in_parent::<2>(s, c, p),
            }
        }
    }

    fn arr<const N: usize>(lo: f64, hi: f64) -> impl Strategy<Value = [f64; N]> {
        proptest::array::uniform(lo..hi)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]
        /// Random axes, signs, origins, attitudes, joint angles, rates, torques and external
        /// forces: the written-out pass equals the generic one to 1e-12 relative.
        #[test]
        fn random_states_equal_the_generic_pass(
            k1 in 0usize..3, k2 in 0usize..3, s1 in prop::bool::ANY, s2 in prop::bool::ANY,
            urdf in prop::bool::ANY,
            p1 in arr::<3>(-0.2, 0.2), p2 in arr::<3>(-0.2, 0.2),
            euler in arr::<3>(-3.1, 3.1), qj in arr::<2>(-3.2, 3.2),
            vel in arr::<8>(-6.0, 6.0), tau in arr::<8>(-30.0, 30.0),
            point in arr::<3>(-2.0, 2.0), force in arr::<3>(-40.0, 40.0),
            torque in arr::<3>(-2.0, 2.0),
        ) {
            let sign = |b: bool| if b { 1.0 } else { -1.0 };
            let r = robot([k1, k2], [sign(s1), sign(s2)], [p1, p2], urdf);
            let err = compare(&r, euler, qj, vel, tau, point, force, torque);
            prop_assert!(err < 1e-12, "{err:e}");
        }
    }
}
