//! Forward dynamics `v_dot = M(q)^-1 (tau - h(q, v) + sum_i J_i^T f_i)` by CRBA + RNEA and a
//! Cholesky factorization of the active `nv x nv` block (PLANT.md: `M v_dot + h = S^T tau + J_c^T F_c`).

use crate::crba::crba_pass;
use crate::data::{ConfigVector, Data, MassMatrix, VelocityVector};
use crate::kinematics::forward_kinematics;
use crate::params::RobotParams;
use crate::rnea::{ExternalForce, load_external, rnea_pass};

/// Solves `M x = b` in place on the top-left `n x n` block with a Cholesky factorization held in
/// `l`; `None` if `M` is not positive definite (or not finite).
pub fn cholesky_solve(
    m: &MassMatrix,
    l: &mut MassMatrix,
    b: &VelocityVector,
    n: usize,
) -> Option<VelocityVector> {
    for j in 0..n {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s * inv;
        }
    }
    let mut x = *b;
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in n..x.len() {
        x[i] = 0.0;
    }
    Some(x)
}

/// [`forward_dynamics`] under gravity `g_mps2` along -z of W instead of [`crate::GRAVITY_MPS2`]
/// (0 for momentum-conservation checks).
pub fn forward_dynamics_with_gravity(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_mps2: f64,
) -> Option<VelocityVector> {
    forward_kinematics(robot, data, q);
    crba_pass(robot, data);
    load_external(robot, data, ext);
    let h = rnea_pass(robot, data, v, &VelocityVector::zeros(), g_mps2);
    let rhs = tau - h;
    let m = data.mass_matrix;
    cholesky_solve(&m, &mut data.chol, &rhs, robot.nv())
}

/// Forward dynamics: the generalized acceleration for generalized force `tau` (base wrench in B,
/// then joint torques; see [`VelocityVector`]) and external forces. `None` if the state is not
/// finite (the mass matrix then fails to factorize). Allocation-free.
pub fn forward_dynamics(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
) -> Option<VelocityVector> {
    forward_dynamics_with_gravity(robot, data, q, v, tau, ext, crate::GRAVITY_MPS2)
}
