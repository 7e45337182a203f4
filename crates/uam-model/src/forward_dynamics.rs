//! Forward dynamics `v_dot = M(q)^-1 (tau - h(q, v) + sum_i J_i^T f_i)` by CRBA + RNEA and an
//! `L D L^T` factorization of the active `nv x nv` block (PLANT.md: `M v_dot + h = S^T tau + J_c^T F_c`).

use crate::crba::crba_pass;
use crate::data::{ConfigVector, Data, MassMatrix, VelocityVector};
use crate::kinematics::forward_kinematics;
use crate::params::MAX_NV;
use crate::params::RobotParams;
use crate::rnea::{ExternalForce, load_external, rnea_pass};

/// Solves `M x = b` on the top-left `n x n` block by an `L D L^T` factorization (unit lower
/// triangular `L`, no square roots, held on the stack); `None` if `M` is not positive definite
/// (or not finite). Entries of the result past `n` are zero.
pub fn ldlt_solve(m: &MassMatrix, b: &VelocityVector, n: usize) -> Option<VelocityVector> {
    let n = n.min(MAX_NV);
    // Row-major strict lower part of L, the inverse pivots 1/D, and w[k] = L[i][k] D[k].
    let mut l = [[0.0_f64; MAX_NV]; MAX_NV];
    let mut d_inv = [0.0_f64; MAX_NV];
    let mut w = [0.0_f64; MAX_NV];
    for i in 0..n {
        for j in 0..i {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= w[k] * l[j][k];
            }
            w[j] = s;
            l[i][j] = s * d_inv[j];
        }
        let mut d = m[(i, i)];
        for k in 0..i {
            d -= w[k] * l[i][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        d_inv[i] = 1.0 / d;
    }
    let mut x = VelocityVector::zeros();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * x[k];
        }
        x[i] = s;
    }
    for i in 0..n {
        x[i] *= d_inv[i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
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
    ldlt_solve(&data.mass_matrix, &rhs, robot.nv())
}

/// Forward dynamics: the generalized acceleration for generalized force `tau` (base wrench in B,
/// then joint torques; see [`VelocityVector`]) and external forces. `None` if the mass matrix is
/// not positive definite (e.g. a non-finite `q`); a non-finite `v` or `tau` gives a non-finite
/// result, which the caller checks once at its boundary. Allocation-free.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldlt_solves_and_rejects_indefinite() {
        let mut m = MassMatrix::zeros();
        let mut b = VelocityVector::zeros();
        for i in 0..8 {
            for j in 0..8 {
                m[(i, j)] = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 1.0 } else { 0.0 };
            }
            b[i] = i as f64 - 3.0;
        }
        let x = ldlt_solve(&m, &b, 8).unwrap();
        assert!((m * x - b).norm() < 1e-13);
        assert_eq!(x.rows(8, 4).norm(), 0.0);
        m[(3, 3)] = -1.0;
        assert!(ldlt_solve(&m, &b, 8).is_none());
        m[(3, 3)] = f64::NAN;
        assert!(ldlt_solve(&m, &b, 8).is_none());
    }
}
