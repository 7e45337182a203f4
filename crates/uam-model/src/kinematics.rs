//! Forward kinematics: link poses and twists, whole-system centre of mass, end-effector pad pose,
//! velocity and Jacobian (in W, ENU).

use nalgebra::{Matrix3, Quaternion, SMatrix, UnitQuaternion, Vector3};

use crate::data::{ConfigVector, Data, VelocityVector};
use crate::dispatch::with_joint_count;
use crate::params::{MAX_NV, RobotParams};
use crate::spatial::{Motion, Placement};

/// The base attitude `R_WB` from `q[3..7]` (x, y, z, w), normalized by [`normalize_quaternion`].
#[inline]
pub fn base_attitude(q: &ConfigVector) -> UnitQuaternion<f64> {
    normalize_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]))
}

/// Within this of 1, `|q|^2` is normalized by one Newton step (relative error `3/8 e^2`, below
/// 4e-17 here, under the step's own round-off).
const NEWTON_NORM_SQ_TOL: f64 = 1e-8;

/// `q / |q|`. A state's quaternion is unit to round-off (every retraction normalizes it), so the
/// usual case `| |q|^2 - 1 | < 1e-8` takes one Newton step for `1/sqrt(n)`, `q (3 - n) / 2`, whose
/// error `3/8 (n - 1)^2` is below round-off, with no square root or division on the integrator's
/// critical path; any other `q` is divided by its norm (`nalgebra`'s `from_quaternion`).
#[inline]
pub fn normalize_quaternion(q: Quaternion<f64>) -> UnitQuaternion<f64> {
    let n = q.norm_squared();
    if (n - 1.0).abs() < NEWTON_NORM_SQ_TOL {
        UnitQuaternion::new_unchecked(q * (0.5 * (3.0 - n)))
    } else {
        UnitQuaternion::from_quaternion(q)
    }
}

/// Rotation about a unit axis by `angle_rad` (Rodrigues).
#[cfg(test)]
pub(crate) fn axis_rotation(axis: &Vector3<f64>, angle_rad: f64) -> Matrix3<f64> {
    // R = c I + s [a]x + (1 - c) a a^T.
    let (s, c) = angle_rad.sin_cos();
    let a = axis * (1.0 - c);
    let mut r = axis * a.transpose();
    r[(0, 0)] += c;
    r[(1, 1)] += c;
    r[(2, 2)] += c;
    r[(0, 1)] -= s * axis.z;
    r[(1, 0)] += s * axis.z;
    r[(0, 2)] += s * axis.y;
    r[(2, 0)] -= s * axis.y;
    r[(1, 2)] -= s * axis.x;
    r[(2, 1)] += s * axis.x;
    r
}

/// A revolute joint's rotation in its parent, `R_origin Rot(a, q)`, split by Rodrigues'
/// formula `Rot(a, q) = a a^T + cos q (1 - a a^T) + sin q [a]x` into constant parts:
/// `R_origin Rot(a, q) = P + cos q Q + sin q W` with `P = R_origin a a^T`, `Q = R_origin - P`,
/// `W = R_origin [a]x` (built once per robot; 18 multiplications per evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointRotation {
    p: Matrix3<f64>,
    q: Matrix3<f64>,
    w: Matrix3<f64>,
    /// `Some((k, sign))` when the origin rotation is the identity and the axis is `sign e_k`
    /// exactly (the shipped robot's joints, about x and y): the rotation has five non-zero
    /// entries, `1`, `cos q` twice and `+-sin q`, and [`JointRotation::compose_onto`] skips the
    /// products by its zeros.
    elementary: Option<(usize, f64)>,
}

impl Default for JointRotation {
    fn default() -> Self {
        Self::new(&Matrix3::identity(), &Vector3::z())
    }
}

impl JointRotation {
    /// For a joint with origin rotation `origin_rot` and unit axis `axis` (in the joint frame).
    pub(crate) fn new(origin_rot: &Matrix3<f64>, axis: &Vector3<f64>) -> Self {
        let p = (origin_rot * axis) * axis.transpose();
        let elementary = if *origin_rot == Matrix3::identity() {
            (0..3).find_map(|k| {
                let e = Vector3::ith(k, 1.0);
                [1.0, -1.0].into_iter().find(|s| *axis == e * *s).map(|s| (k, s))
            })
        } else {
            None
        };
        Self { p, q: origin_rot - p, w: origin_rot * crate::spatial::skew(axis), elementary }
    }
    /// `R_origin Rot(a, q)` from `(sin q, cos q)`.
    #[inline(always)]
    pub(crate) fn at(&self, sin_q: f64, cos_q: f64) -> Matrix3<f64> {
        match self.elementary {
            // Rot(sign e_k, q): the entries `p + q cos + w sin` take with the zeros, ones and
            // signs of P, Q and W of such a joint (the same values).
            Some((k, sign)) => match k {
                0 => elementary_rot::<0, 1, 2>(sign * sin_q, cos_q),
                1 => elementary_rot::<1, 2, 0>(sign * sin_q, cos_q),
                _ => elementary_rot::<2, 0, 1>(sign * sin_q, cos_q),
            },
            None => self.p + self.q * cos_q + self.w * sin_q,
        }
    }
    /// `rot * axis` for this joint's unit axis `axis`: for an elementary joint `sign` times
    /// column `k` of `rot` (the same values; the other products are by zero).
    #[inline(always)]
    pub(crate) fn axis_in(&self, rot: &Matrix3<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
        match self.elementary {
            Some((0, sign)) => Vector3::new(rot[(0, 0)], rot[(1, 0)], rot[(2, 0)]) * sign,
            Some((1, sign)) => Vector3::new(rot[(0, 1)], rot[(1, 1)], rot[(2, 1)]) * sign,
            Some((_, sign)) => Vector3::new(rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]) * sign,
            None => rot * axis,
        }
    }
    /// `rot^T x` for `rot = self.at(sin_q, cos_q)`: for an elementary joint entry `k` of `x`
    /// kept and the other two mixed by `cos q` and `sin q` (4 multiplications instead of 9; the
    /// same values).
    #[inline(always)]
    pub(crate) fn tr_mul(
        &self,
        rot: &Matrix3<f64>,
        sin_q: f64,
        cos_q: f64,
        x: &Vector3<f64>,
    ) -> Vector3<f64> {
        match self.elementary {
            Some((0, sign)) => elementary_tr_mul::<0, 1, 2>(sign * sin_q, cos_q, x),
            Some((1, sign)) => elementary_tr_mul::<1, 2, 0>(sign * sin_q, cos_q, x),
            Some((_, sign)) => elementary_tr_mul::<2, 0, 1>(sign * sin_q, cos_q, x),
            None => rot.tr_mul(x),
        }
    }
    /// `parent.compose(&Placement { rot: self.at(sin_q, cos_q), pos: pos_m })`, with the
    /// rotation `rot` (= `self.at(sin_q, cos_q)`, passed in as the caller has it): for an
    /// elementary joint the product `R_parent Rot` keeps column `k` of `R_parent` and mixes the
    /// other two by `cos q` and `sin q` (12 multiplications instead of 27; the terms the full
    /// product adds are products by zero, so the values are the same).
    #[inline(always)]
    pub(crate) fn compose_onto(
        &self,
        parent: &Placement,
        rot: &Matrix3<f64>,
        pos_m: &Vector3<f64>,
        sin_q: f64,
        cos_q: f64,
    ) -> Placement {
        match self.elementary {
            Some((k, sign)) => {
                let r = match k {
                    0 => elementary_compose::<0, 1, 2>(&parent.rot, sign * sin_q, cos_q),
                    1 => elementary_compose::<1, 2, 0>(&parent.rot, sign * sin_q, cos_q),
                    _ => elementary_compose::<2, 0, 1>(&parent.rot, sign * sin_q, cos_q),
                };
                Placement { rot: r, pos: parent.pos + parent.rot * pos_m }
            }
            None => parent.compose(&Placement { rot: *rot, pos: *pos_m }),
        }
    }
}

/// The rotation by `q` about `e_K` from `(sign sin q, cos q)` (`(K, I, J)` cyclic).
#[inline(always)]
fn elementary_rot<const K: usize, const I: usize, const J: usize>(s: f64, c: f64) -> Matrix3<f64> {
    let mut r = Matrix3::zeros();
    r[(K, K)] = 1.0;
    r[(I, I)] = c;
    r[(J, J)] = c;
    r[(I, J)] = -s;
    r[(J, I)] = s;
    r
}

/// `a * elementary_rot::<K, I, J>(s, c)`: column `K` of `a` kept, columns `I` and `J` mixed.
#[inline(always)]
fn elementary_compose<const K: usize, const I: usize, const J: usize>(
    a: &Matrix3<f64>,
    s: f64,
    c: f64,
) -> Matrix3<f64> {
    let mut r = *a;
    for row in 0..3 {
        let (ai, aj) = (a[(row, I)], a[(row, J)]);
        r[(row, I)] = ai * c + aj * s;
        r[(row, J)] = aj * c - ai * s;
    }
    r
}

/// `elementary_rot::<K, I, J>(s, c)^T x`.
#[inline(always)]
fn elementary_tr_mul<const K: usize, const I: usize, const J: usize>(
    s: f64,
    c: f64,
    x: &Vector3<f64>,
) -> Vector3<f64> {
    let mut r = *x;
    r[I] = c * x[I] + s * x[J];
    r[J] = c * x[J] - s * x[I];
    r
}

/// Computes every body's pose in its parent and in W at `q` (into `data`).
#[inline]
pub fn forward_kinematics(robot: &RobotParams, data: &mut Data, q: &ConfigVector) {
    with_joint_count!(robot.n_joints(), forward_kinematics_n(robot, data, q))
}

/// [`forward_kinematics`] for a robot of `N` joints.
#[inline]
fn forward_kinematics_n<const N: usize>(robot: &RobotParams, data: &mut Data, q: &ConfigVector) {
    data.x_world[0] = Placement {
        rot: base_attitude(q).to_rotation_matrix().into_inner(),
        pos: Vector3::new(q[0], q[1], q[2]),
    };
    let origins = robot.origins();
    let rotations = robot.joint_rotations();
    for i in 1..=N {
        let (sin_q, cos_q) = crate::trig::sin_cos(q[6 + i]);
        data.joint_sin_cos[i] = (sin_q, cos_q);
        let j = &rotations[i - 1];
        let x = Placement { rot: j.at(sin_q, cos_q), pos: origins[i - 1].pos };
        data.x_world[i] = j.compose_onto(&data.x_world[i - 1], &x.rot, &x.pos, sin_q, cos_q);
        data.x_parent[i] = x;
    }
}

/// Computes body twists (in body frames) from `v`, after [`forward_kinematics`].
#[inline]
pub fn forward_velocity(robot: &RobotParams, data: &mut Data, v: &VelocityVector) {
    with_joint_count!(robot.n_joints(), forward_velocity_n(robot, data, v))
}

/// [`forward_velocity`] for a robot of `N` joints.
#[inline]
fn forward_velocity_n<const N: usize>(robot: &RobotParams, data: &mut Data, v: &VelocityVector) {
    data.vel[0] =
        Motion { lin: Vector3::new(v[0], v[1], v[2]), ang: Vector3::new(v[3], v[4], v[5]) };
    let axes = robot.axes();
    let rotations = robot.joint_rotations();
    for i in 1..=N {
        // `data.x_parent[i].motion_to_child(&data.vel[i - 1])`, by the joint's structure.
        let (x, m0, (sin_q, cos_q)) = (&data.x_parent[i], &data.vel[i - 1], data.joint_sin_cos[i]);
        let j = &rotations[i - 1];
        let mut m = Motion {
            lin: j.tr_mul(&x.rot, sin_q, cos_q, &(m0.lin + m0.ang.cross(&x.pos))),
            ang: j.tr_mul(&x.rot, sin_q, cos_q, &m0.ang),
        };
        m.ang += axes[i - 1] * v[5 + i];
        data.vel[i] = m;
    }
}

/// [`forward_kinematics`] then [`forward_velocity`].
pub fn update_kinematics(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
) {
    forward_kinematics(robot, data, q);
    forward_velocity(robot, data, v);
}

/// Whole-system centre of mass in W \[m\], after [`forward_kinematics`].
pub fn com_position_W(robot: &RobotParams, data: &Data) -> Vector3<f64> {
    let mut s = Vector3::zeros();
    for i in 0..robot.n_bodies() {
        let b = robot.body_inertia(i);
        let x = &data.x_world[i];
        s += x.pos * b.mass_kg + x.rot * b.h;
    }
    s / robot.total_mass_kg()
}

/// Whole-system centre-of-mass velocity in W [m/s], after [`update_kinematics`].
pub fn com_velocity_W(robot: &RobotParams, data: &Data) -> Vector3<f64> {
    let mut s = Vector3::zeros();
    for i in 0..robot.n_bodies() {
        let b = robot.body_inertia(i);
        let v = &data.vel[i];
        s += data.x_world[i].rot * (v.lin * b.mass_kg + v.ang.cross(&b.h));
    }
    s / robot.total_mass_kg()
}

/// World velocity [m/s] of a point fixed on body `link`, given in W, after [`update_kinematics`].
#[inline]
pub fn point_velocity_W(data: &Data, link: usize, point_W: &Vector3<f64>) -> Vector3<f64> {
    let x = &data.x_world[link];
    let v = &data.vel[link];
    let r_L = x.rot.tr_mul(&(point_W - x.pos));
    x.rot * (v.lin + v.ang.cross(&r_L))
}

/// The end-effector pad's pose and velocity in W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndEffectorState {
    /// Pad centre in W \[m\].
    pub p_WE: Vector3<f64>,
    /// Pad centre velocity in W [m/s].
    pub v_WE: Vector3<f64>,
    /// Pad orientation (that of its link) `R_WE`.
    pub R_WE: Matrix3<f64>,
    /// Pad angular velocity in W [rad/s].
    pub w_WE: Vector3<f64>,
}

/// The end-effector pad's state, after [`update_kinematics`].
#[inline]
pub fn end_effector_state(robot: &RobotParams, data: &Data) -> EndEffectorState {
    let ee = robot.end_effector();
    let x = &data.x_world[ee.link];
    let v = &data.vel[ee.link];
    EndEffectorState {
        p_WE: x.pos + x.rot * ee.offset_m,
        v_WE: x.rot * (v.lin + v.ang.cross(&ee.offset_m)),
        R_WE: x.rot,
        w_WE: x.rot * v.ang,
    }
}

/// The end-effector pad centre's velocity `v_WE` [m/s, W] after [`forward_kinematics`] alone (no
/// body twists): the base's `R_WB v_B + (R_WB w_B) x (p - p_WB)` plus each joint's
/// `(a_i q_dot_i) x (p - p_i)` up to the pad's link (`a_i` its axis in W, `p_i` its body's origin,
/// `p` the pad centre). [`end_effector_state`]'s `v_WE` after [`update_kinematics`], summed in
/// another order (equal to round-off, tested to 1e-12 relative), without the twists of every link:
/// the contact needs this one point's velocity on every derivative evaluation.
#[inline]
pub fn pad_velocity_on_poses_W(
    robot: &RobotParams,
    data: &Data,
    v: &VelocityVector,
) -> Vector3<f64> {
    let ee = robot.end_effector();
    let xe = &data.x_world[ee.link];
    let p = xe.pos + xe.rot * ee.offset_m;
    let xb = &data.x_world[0];
    let v_W = xb.rot * Vector3::new(v[0], v[1], v[2]);
    let w_W = xb.rot * Vector3::new(v[3], v[4], v[5]);
    let mut out = v_W + w_W.cross(&(p - xb.pos));
    let axes = robot.axes();
    let rotations = robot.joint_rotations();
    for i in 1..=ee.link {
        let xi = &data.x_world[i];
        let a = rotations[i - 1].axis_in(&xi.rot, &axes[i - 1]) * v[5 + i];
        out += a.cross(&(p - xi.pos));
    }
    out
}

/// Jacobian of a point fixed on body `link` (given in W): rows 0-2 map `v` to the point's velocity
/// in W, rows 3-5 to the body's angular velocity in W. Columns past `nv` are zero. After
/// [`forward_kinematics`].
pub fn point_jacobian_W(
    robot: &RobotParams,
    data: &Data,
    link: usize,
    point_W: &Vector3<f64>,
) -> SMatrix<f64, 6, MAX_NV> {
    let mut j = SMatrix::<f64, 6, MAX_NV>::zeros();
    let xb = &data.x_world[0];
    let r = point_W - xb.pos;
    // Base linear velocity (in B): p_dot = R_WB v_B.
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&xb.rot);
    // Base angular velocity (in B): p_dot = (R_WB w_B) x r = -[r]x R_WB w_B.
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-crate::spatial::skew(&r) * xb.rot));
    j.fixed_view_mut::<3, 3>(3, 3).copy_from(&xb.rot);
    let axes = robot.axes();
    for i in 1..=link {
        let xi = &data.x_world[i];
        let a = xi.rot * axes[i - 1];
        let lin = a.cross(&(point_W - xi.pos));
        for k in 0..3 {
            j[(k, 5 + i)] = lin[k];
            j[(3 + k, 5 + i)] = a[k];
        }
    }
    j
}

/// Jacobian of the end-effector pad centre (see [`point_jacobian_W`]), after [`forward_kinematics`].
pub fn end_effector_jacobian_W(robot: &RobotParams, data: &Data) -> SMatrix<f64, 6, MAX_NV> {
    let ee = robot.end_effector();
    let x = &data.x_world[ee.link];
    point_jacobian_W(robot, data, ee.link, &(x.pos + x.rot * ee.offset_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Near unit norm the Newton step agrees with the division to round-off and its output is
    /// unit to round-off; far from it the division is used (exactly nalgebra's result); and a
    /// million products of unit quaternions, each normalized so, stay unit.
    #[test]
    fn quaternion_normalization_is_unit_to_round_off() {
        let base = Quaternion::new(0.3, -0.5, 0.7, 0.1).normalize();
        for eps in [0.0, 1e-16, -3e-16, 1e-12, -1e-10, 4e-9, -4.9e-9] {
            let q = base * (1.0 + eps);
            let fast = normalize_quaternion(q);
            let exact = UnitQuaternion::from_quaternion(q);
            assert!((fast.coords - exact.coords).norm() < 4e-16, "eps {eps:e}");
            assert!((fast.norm() - 1.0).abs() < 4e-16, "eps {eps:e}");
        }
        for scale in [2.0, 1e-3, 1.0 + 1e-7, 1.0 - 1e-7, 1e8] {
            let q = base * scale;
            let a = normalize_quaternion(q).coords.map(f64::to_bits);
            assert_eq!(a, UnitQuaternion::from_quaternion(q).coords.map(f64::to_bits), "{scale}");
        }
        let step = Quaternion::new(0.999_999_5, 0.000_7, -0.000_4, 0.000_5).normalize();
        let mut q = UnitQuaternion::identity();
        for _ in 0..1_000_000 {
            q = normalize_quaternion((q * UnitQuaternion::new_unchecked(step)).into_inner());
        }
        assert!((q.norm() - 1.0).abs() < 1e-15, "{:e}", q.norm() - 1.0);
    }

    /// The pad velocity from the link poses and the joint rates equals the twist recursion's
    /// (`end_effector_state` after `update_kinematics`) to 1e-12 relative, on the shipped robot
    /// (elementary joints) and the skewed-axis URDF robot (the general form), over many random
    /// states: any attitude, joints over nearly a full turn, base and joint rates up to 3.
    #[test]
    fn pad_velocity_on_poses_equals_the_twist_recursion() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
        let mut seed = 0x1234_5678_9abc_def0_u64;
        let mut uniform = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        for file in ["s500-2dof.toml", "test-3dof-skewed.urdf"] {
            let robot = RobotParams::from_file(format!("{dir}{file}")).unwrap();
            let mut data = Data::new();
            for _ in 0..2000 {
                let mut q = ConfigVector::zeros();
                let mut v = VelocityVector::zeros();
                for k in 0..3 {
                    q[k] = uniform(-3.0, 3.0);
                }
                let quat = Quaternion::new(
                    uniform(-1.0, 1.0),
                    uniform(-1.0, 1.0),
                    uniform(-1.0, 1.0),
                    uniform(-1.0, 1.0),
                );
                let att = UnitQuaternion::from_quaternion(quat);
                (q[3], q[4], q[5], q[6]) = (att.i, att.j, att.k, att.w);
                for j in 0..robot.n_joints() {
                    q[7 + j] = uniform(-3.1, 3.1);
                }
                for k in 0..robot.nv() {
                    v[k] = uniform(-3.0, 3.0);
                }
                update_kinematics(&robot, &mut data, &q, &v);
                let want = end_effector_state(&robot, &data).v_WE;
                let got = pad_velocity_on_poses_W(&robot, &data, &v);
                let e = (got - want).norm() / want.norm().max(1e-3);
                assert!(e < 1e-12, "{file}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn axis_rotation_matches_nalgebra() {
        let a = Vector3::new(0.3, -0.5, 0.8).normalize();
        for t in [-2.5, -0.3, 0.0, 0.7, 3.0] {
            let want = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(a), t);
            assert!((axis_rotation(&a, t) - want.matrix()).norm() < 1e-15);
        }
    }

    /// The split form equals the origin rotation times Rodrigues' rotation, for skewed axes and
    /// rotated origins over a full turn.
    #[test]
    fn joint_rotation_matches_origin_times_axis_rotation() {
        let o = nalgebra::Rotation3::from_euler_angles(0.2, -0.7, 1.3).into_inner();
        for a in [Vector3::x(), -Vector3::y(), Vector3::new(0.3, -0.5, 0.8).normalize()] {
            let j = JointRotation::new(&o, &a);
            for t in [-3.1, -1.0, 0.0, 0.4, 2.0, 3.1] {
                let want = o * axis_rotation(&a, t);
                let got = j.at(t.sin(), t.cos());
                assert!((got - want).norm() < 1e-15, "{a} {t}");
                assert!((got.transpose() * got - Matrix3::identity()).norm() < 1e-15);
            }
        }
    }

    /// A joint about `+-e_k` with an identity origin is recognized, and its rotation and its
    /// composition onto a parent pose equal the general formulas' values (`==`: the skipped
    /// terms are products by zero), over every axis, sign, a full turn and rotated parents; any
    /// other joint keeps the general form.
    #[test]
    fn elementary_joints_equal_the_general_form() {
        let parents = [
            Placement::default(),
            Placement {
                rot: nalgebra::Rotation3::from_euler_angles(0.2, -0.7, 1.3).into_inner(),
                pos: Vector3::new(0.3, -1.2, 2.0),
            },
            Placement {
                rot: nalgebra::Rotation3::from_euler_angles(-2.9, 1.1, -0.4).into_inner(),
                pos: Vector3::new(-0.05, 0.0, 7.5),
            },
        ];
        let pos = Vector3::new(0.1, -0.02, -0.05);
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                let a = Vector3::ith(k, sign);
                let j = JointRotation::new(&Matrix3::identity(), &a);
                assert_eq!(j.elementary, Some((k, sign)));
                let general = JointRotation { elementary: None, ..j };
                for t in [-3.1, -1.0, -1e-9, 0.0, 0.4, std::f64::consts::FRAC_PI_2, 2.0, 3.1] {
                    let (st, ct) = crate::trig::sin_cos(t);
                    let r = j.at(st, ct);
                    assert_eq!(r, general.at(st, ct), "axis {a}, q {t}");
                    for x in &parents {
                        let got = j.compose_onto(x, &r, &pos, st, ct);
                        let want = x.compose(&Placement { rot: general.at(st, ct), pos });
                        assert_eq!(got, want, "axis {a}, q {t}");
                        assert_eq!(j.axis_in(&x.rot, &a), x.rot * a, "axis {a}");
                        assert_eq!(j.tr_mul(&r, st, ct, &x.pos), r.tr_mul(&x.pos), "axis {a}");
                    }
                }
            }
        }
        let o = nalgebra::Rotation3::from_euler_angles(0.2, -0.7, 1.3).into_inner();
        assert_eq!(JointRotation::new(&o, &Vector3::x()).elementary, None);
        let skewed = Vector3::new(0.3, -0.5, 0.8).normalize();
        assert_eq!(JointRotation::new(&Matrix3::identity(), &skewed).elementary, None);
    }
}
