//! Recursive Newton-Euler inverse dynamics (Featherstone 2008, Table 5.1) on the floating base:
//! `tau = M(q) a + C(q, v) v + g(q) - sum_i J_i^T f_i`. Gives the bias `C v + g` (a = 0) and the
//! gravity vector `g` (v = a = 0).

use nalgebra::Vector3;

use crate::data::{ConfigVector, Data, VelocityVector};
use crate::dispatch::with_joint_count;
use crate::error::{DynamicsError, check_links};
use crate::kinematics::forward_kinematics;
use crate::params::{GRAVITY_M_S2, RobotParams};
use crate::spatial::{Force, Motion};

/// A force applied at a world point on a body, with an optional couple: the contact of the
/// structures (and any other external wrench).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalForce {
    /// Body it acts on (0 = base, i = link after joint i).
    pub link: usize,
    /// Point of application in W \[m\].
    pub point_W: Vector3<f64>,
    /// Force in W \[N\].
    pub force_W: Vector3<f64>,
    /// Additional pure torque in W [N m] (zero for a point contact).
    pub torque_W: Vector3<f64>,
}

impl ExternalForce {
    /// A pure force at a world point on a body.
    pub fn at_point(link: usize, point_W: Vector3<f64>, force_W: Vector3<f64>) -> Self {
        Self { link, point_W, force_W, torque_W: Vector3::zeros() }
    }
}

/// Puts the external forces into body frames (`data.f_ext`), after forward kinematics. An error
/// (and `data.f_ext` untouched) if a force names a body the robot does not have.
pub(crate) fn load_external(
    robot: &RobotParams,
    data: &mut Data,
    ext: &[ExternalForce],
) -> Result<(), DynamicsError> {
    check_links(ext, robot.n_bodies())?;
    for f in data.f_ext[..robot.n_bodies()].iter_mut() {
        *f = Force::default();
    }
    for e in ext {
        let x = &data.x_world[e.link];
        let torque_W = (e.point_W - x.pos).cross(&e.force_W) + e.torque_W;
        let f = Force { lin: x.rot.tr_mul(&e.force_W), ang: x.rot.tr_mul(&torque_W) };
        data.f_ext[e.link].lin += f.lin;
        data.f_ext[e.link].ang += f.ang;
    }
    Ok(())
}

/// RNEA on the current kinematics (`data.x_parent`, `data.x_world[0]`) and `data.f_ext`:
/// returns `M a + C v + g - J^T f_ext` for gravity `g_m_s2` along -z of W. Fills `data.vel`.
pub(crate) fn rnea_pass(
    robot: &RobotParams,
    data: &mut Data,
    v: &VelocityVector,
    a: &VelocityVector,
    g_m_s2: f64,
) -> VelocityVector {
    with_joint_count!(robot.n_joints(), rnea_pass_n(robot, data, v, a, g_m_s2))
}

/// [`rnea_pass`] for a robot of `N` joints.
#[inline]
fn rnea_pass_n<const N: usize>(
    robot: &RobotParams,
    data: &mut Data,
    v: &VelocityVector,
    a: &VelocityVector,
    g_m_s2: f64,
) -> VelocityVector {
    let n = N;
    let axes = robot.axes();
    // Gravity as a fictitious upward acceleration of the base: a_0 = a_base - g_B.
    let g_B = data.x_world[0].rot.tr_mul(&Vector3::new(0.0, 0.0, -g_m_s2));
    data.vel[0] =
        Motion { lin: Vector3::new(v[0], v[1], v[2]), ang: Vector3::new(v[3], v[4], v[5]) };
    data.acc[0] =
        Motion { lin: Vector3::new(a[0], a[1], a[2]) - g_B, ang: Vector3::new(a[3], a[4], a[5]) };
    for i in 0..=n {
        if i > 0 {
            let x = data.x_parent[i];
            let s = axes[i - 1];
            let mut vi = x.motion_to_child(&data.vel[i - 1]);
            vi.ang += s * v[5 + i];
            let mut ai = x.motion_to_child(&data.acc[i - 1]);
            ai.ang += s * a[5 + i];
            // v_i x (S qd_i) with S = (0, s).
            let sq = s * v[5 + i];
            ai.lin += vi.lin.cross(&sq);
            ai.ang += vi.ang.cross(&sq);
            data.vel[i] = vi;
            data.acc[i] = ai;
        }
        let b = robot.body_inertia(i);
        let ia = b.mul_motion(&data.acc[i]);
        let h = b.mul_motion(&data.vel[i]);
        let vxh = data.vel[i].cross_force(&h);
        let fe = data.f_ext[i];
        data.force[i] = Force { lin: ia.lin + vxh.lin - fe.lin, ang: ia.ang + vxh.ang - fe.ang };
    }
    let mut tau = VelocityVector::zeros();
    for i in (1..=n).rev() {
        let f = data.force[i];
        // The armature (reflected rotor inertia) acts on the joint acceleration alone.
        tau[5 + i] = axes[i - 1].dot(&f.ang) + robot.armature_kg_m2(i - 1) * a[5 + i];
        let fp = data.x_parent[i].force_to_parent(&f);
        data.force[i - 1].lin += fp.lin;
        data.force[i - 1].ang += fp.ang;
    }
    let f0 = data.force[0];
    for k in 0..3 {
        tau[k] = f0.lin[k];
        tau[3 + k] = f0.ang[k];
    }
    tau
}

/// Inverse dynamics `tau = M(q) a + C(q, v) v + g(q) - sum J_i^T f_i` (generalized force as in
/// [`VelocityVector`]). An error if an external force names a body the robot does not have.
pub fn inverse_dynamics(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    a: &VelocityVector,
    ext: &[ExternalForce],
) -> Result<VelocityVector, DynamicsError> {
    check_links(ext, robot.n_bodies())?;
    forward_kinematics(robot, data, q);
    load_external(robot, data, ext)?;
    Ok(rnea_pass(robot, data, v, a, GRAVITY_M_S2))
}

/// [`inverse_dynamics`] without external forces (which cannot fail).
fn inverse_dynamics_free(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    a: &VelocityVector,
) -> VelocityVector {
    forward_kinematics(robot, data, q);
    for f in data.f_ext[..robot.n_bodies()].iter_mut() {
        *f = Force::default();
    }
    rnea_pass(robot, data, v, a, GRAVITY_M_S2)
}

/// The bias `h(q, v) = C(q, v) v + g(q)` (Coriolis, centrifugal and gravity).
pub fn bias(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
) -> VelocityVector {
    inverse_dynamics_free(robot, data, q, v, &VelocityVector::zeros())
}

/// The gravity vector `g(q)`.
pub fn gravity(robot: &RobotParams, data: &mut Data, q: &ConfigVector) -> VelocityVector {
    let z = VelocityVector::zeros();
    inverse_dynamics_free(robot, data, q, &z, &z)
}
