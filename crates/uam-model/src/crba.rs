//! Composite-rigid-body algorithm (Featherstone 2008, Table 6.2) for the floating-base mass matrix
//! `M(q)` of `M v_dot + h = tau`.

use crate::data::{ConfigVector, Data, MassMatrix};
use crate::dispatch::with_joint_count;
use crate::kinematics::forward_kinematics;
use crate::params::RobotParams;
use crate::spatial::{Force, skew};

/// CRBA on the current kinematics (`data.x_parent`), into `data.mass_matrix`.
pub(crate) fn crba_pass(robot: &RobotParams, data: &mut Data) {
    with_joint_count!(robot.n_joints(), crba_pass_n(robot, data))
}

/// [`crba_pass`] for a robot of `N` joints.
#[inline]
fn crba_pass_n<const N: usize>(robot: &RobotParams, data: &mut Data) {
    let n = N;
    let axes = robot.axes();
    for i in 0..=n {
        data.composite[i] = *robot.body_inertia(i);
    }
    for i in (1..=n).rev() {
        let c = data.composite[i].to_parent(&data.x_parent[i]);
        data.composite[i - 1] = data.composite[i - 1].add(&c);
    }
    let m = &mut data.mass_matrix;
    for i in (1..=n).rev() {
        let s = axes[i - 1];
        let ci = &data.composite[i];
        // F = I_c S with S = (0, s).
        let mut f = Force { lin: s.cross(&ci.h), ang: ci.rot_o * s };
        let col = 5 + i;
        m[(col, col)] = s.dot(&f.ang) + robot.armature_kg_m2(i - 1);
        let mut j = i;
        while j > 0 {
            f = data.x_parent[j].force_to_parent(&f);
            j -= 1;
            if j > 0 {
                let r = 5 + j;
                let x = axes[j - 1].dot(&f.ang);
                m[(r, col)] = x;
                m[(col, r)] = x;
            } else {
                for k in 0..3 {
                    m[(k, col)] = f.lin[k];
                    m[(col, k)] = f.lin[k];
                    m[(3 + k, col)] = f.ang[k];
                    m[(col, 3 + k)] = f.ang[k];
                }
            }
        }
    }
    // Base block: the composite inertia of the whole robot in B.
    let c0 = &data.composite[0];
    let hx = skew(&c0.h);
    for r in 0..3 {
        for k in 0..3 {
            m[(r, k)] = if r == k { c0.mass_kg } else { 0.0 };
            m[(r, 3 + k)] = -hx[(r, k)];
            m[(3 + r, k)] = hx[(r, k)];
            m[(3 + r, 3 + k)] = c0.rot_o[(r, k)];
        }
    }
}

/// The mass matrix `M(q)` (top-left `nv x nv` block used).
pub fn mass_matrix(robot: &RobotParams, data: &mut Data, q: &ConfigVector) -> MassMatrix {
    forward_kinematics(robot, data, q);
    data.mass_matrix = MassMatrix::zeros();
    crba_pass(robot, data);
    data.mass_matrix
}
