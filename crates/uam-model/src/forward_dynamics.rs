//! Forward dynamics `v_dot = M(q)^-1 (tau - h(q, v) + sum_i J_i^T f_i)` (docs/MODEL.md:
//! `M v_dot + h = S^T tau + J_c^T F_c`), computed in one pass in the base frame with a structured
//! solve of the mass matrix ([`crate::base_frame`]). The dense `L D L^T` of the active `nv x nv`
//! block ([`ldlt_solve`]) on CRBA's `M` and RNEA's bias is the reference it is tested against.

use crate::base_frame::forward_dynamics_base_frame;
use crate::data::{ConfigVector, Data, MassMatrix, VelocityVector};
use crate::error::DynamicsError;
use crate::kinematics::forward_kinematics;
use crate::params::MAX_NV;
use crate::params::RobotParams;
use crate::rnea::ExternalForce;

/// Solves `M x = b` on the top-left `n x n` block by an `L D L^T` factorization (unit lower
/// triangular `L`, no square roots, held on the stack); `None` if `M` is not positive definite
/// (or not finite). Entries of the result past `n` are zero.
///
/// The size is dispatched to a fixed-size instance so that the loops are
/// unrolled and free of bounds checks; every size performs the same operations in the same order.
pub fn ldlt_solve(m: &MassMatrix, b: &VelocityVector, n: usize) -> Option<VelocityVector> {
    match n.min(MAX_NV) {
        0 => Some(VelocityVector::zeros()),
        1 => ldlt_solve_fixed::<1>(m, b),
        2 => ldlt_solve_fixed::<2>(m, b),
        3 => ldlt_solve_fixed::<3>(m, b),
        4 => ldlt_solve_fixed::<4>(m, b),
        5 => ldlt_solve_fixed::<5>(m, b),
        6 => ldlt_solve_fixed::<6>(m, b),
        7 => ldlt_solve_fixed::<7>(m, b),
        8 => ldlt_solve_fixed::<8>(m, b),
        9 => ldlt_solve_fixed::<9>(m, b),
        10 => ldlt_solve_fixed::<10>(m, b),
        11 => ldlt_solve_fixed::<11>(m, b),
        _ => ldlt_solve_fixed::<MAX_NV>(m, b),
    }
}

/// [`ldlt_solve`] on the top-left `N x N` block (`N <= MAX_NV`, checked at compile time).
#[inline]
fn ldlt_solve_fixed<const N: usize>(m: &MassMatrix, b: &VelocityVector) -> Option<VelocityVector> {
    const { assert!(N <= MAX_NV) };
    // Row-major strict lower part of L, the inverse pivots 1/D, and w[k] = L[i][k] D[k].
    let mut l = [[0.0_f64; N]; N];
    let mut d_inv = [0.0_f64; N];
    let mut w = [0.0_f64; N];
    for i in 0..N {
        let (rows_above, rows_below) = l.split_at_mut(i);
        let l_i = &mut rows_below[0];
        for j in 0..i {
            // s = M[i][j] - sum_k w[k] L[j][k], subtracted in order k = 0, 1, ...
            let s = w[..j].iter().zip(&rows_above[j][..j]).fold(m[(i, j)], |s, (a, b)| s - a * b);
            w[j] = s;
            l_i[j] = s * d_inv[j];
        }
        let d = w[..i].iter().zip(&l_i[..i]).fold(m[(i, i)], |d, (a, b)| d - a * b);
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        d_inv[i] = 1.0 / d;
    }
    let mut x = VelocityVector::zeros();
    for i in 0..N {
        let s = l[i][..i].iter().zip(x.iter()).fold(b[i], |s, (a, b)| s - a * b);
        x[i] = s;
    }
    for i in 0..N {
        x[i] *= d_inv[i];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
    }
    Some(x)
}

/// [`forward_dynamics`] under gravity `g_m_s2` along -z of W instead of [`crate::GRAVITY_M_S2`]
/// (0 for momentum-conservation checks).
pub fn forward_dynamics_with_gravity(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    forward_kinematics(robot, data, q);
    forward_dynamics_on_kinematics(robot, data, v, tau, ext, g_m_s2)
}

/// [`forward_dynamics_with_gravity`] on kinematics already computed: `data` must hold
/// [`forward_kinematics`] at the configuration `q` of interest (for a caller that needs the link
/// poses anyway, e.g. for the contact, and so computes them once). Same result, bit for bit.
#[inline]
pub fn forward_dynamics_on_kinematics(
    robot: &RobotParams,
    data: &mut Data,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
    g_m_s2: f64,
) -> Result<VelocityVector, DynamicsError> {
    forward_dynamics_base_frame(robot, data, v, tau, ext, g_m_s2)
}

/// Forward dynamics: the generalized acceleration for generalized force `tau` (base wrench in B,
/// then joint torques; see [`VelocityVector`]) and external forces. An error if the mass matrix is
/// not positive definite (e.g. a non-finite `q`) or an external force names a body the robot does
/// not have; a non-finite `v` or `tau` gives a non-finite
/// result, which the caller checks once at its boundary. Allocation-free.
pub fn forward_dynamics(
    robot: &RobotParams,
    data: &mut Data,
    q: &ConfigVector,
    v: &VelocityVector,
    tau: &VelocityVector,
    ext: &[ExternalForce],
) -> Result<VelocityVector, DynamicsError> {
    forward_dynamics_with_gravity(robot, data, q, v, tau, ext, crate::GRAVITY_M_S2)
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

    /// Every fixed-size instance solves its block (residual at round-off, zeros past `n`), and a
    /// non-positive pivot in the block is rejected while one outside it is ignored.
    #[test]
    fn ldlt_solves_every_size() {
        for n in 0..=MAX_NV {
            let mut m = MassMatrix::zeros();
            let mut b = VelocityVector::zeros();
            for i in 0..MAX_NV {
                for j in 0..MAX_NV {
                    m[(i, j)] = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 0.5 } else { 0.0 };
                }
                b[i] = (i as f64 - 3.0) * 0.7;
            }
            let x = ldlt_solve(&m, &b, n).unwrap();
            let mn = m.view((0, 0), (n, n));
            let r = mn * x.rows(0, n) - b.rows(0, n);
            assert!(r.norm() < 1e-12, "n = {n}: residual {}", r.norm());
            assert_eq!(x.rows(n, MAX_NV - n).norm(), 0.0, "n = {n}");
            if n > 0 {
                let mut bad = m;
                bad[(n - 1, n - 1)] = -1.0;
                assert!(ldlt_solve(&bad, &b, n).is_none(), "n = {n}");
            }
            if n < MAX_NV {
                let mut outside = m;
                outside[(n, n)] = -1.0;
                assert_eq!(ldlt_solve(&outside, &b, n), Some(x), "n = {n}");
            }
        }
    }
}
