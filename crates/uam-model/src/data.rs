//! The per-model workspace (Pinocchio's `Data`): results and scratch of the kinematics and dynamics
//! algorithms, created once per model so that no call allocates.

use nalgebra::{SMatrix, SVector};

use crate::params::{MAX_BODIES, MAX_NQ, MAX_NV};
use crate::spatial::{Force, Inertia, Motion, Placement};

/// Generalized position, Pinocchio free-flyer convention: `[p_WB (3); quaternion x, y, z, w of
/// R_WB (4); joint angles (n)]`; entries past `nq` are unused (keep them zero).
pub type ConfigVector = SVector<f64, MAX_NQ>;
/// Generalized velocity (or acceleration, or force), Pinocchio free-flyer convention:
/// `[linear velocity of B's origin in B (3); angular velocity in B (3); joint rates (n)]`;
/// entries past `nv` are unused (zero). The matching generalized force is
/// `[force on the base in B; torque about B's origin in B; joint torques]`.
pub type VelocityVector = SVector<f64, MAX_NV>;
/// A generalized mass matrix; the top-left `nv x nv` block is used, the rest is zero.
pub type MassMatrix = SMatrix<f64, MAX_NV, MAX_NV>;

/// Workspace of the algorithms for one model. Create once with [`Data::new`], reuse for every call.
#[derive(Debug, Clone)]
pub struct Data {
    /// Pose of body i in body i-1 at the current q (slot 0 unused).
    pub(crate) x_parent: [Placement; MAX_BODIES],
    /// Pose of body i in the world frame W.
    pub(crate) x_world: [Placement; MAX_BODIES],
    /// `(sin q_i, cos q_i)` of joint i (body i's joint) at the current q (slot 0 unused).
    pub(crate) joint_sin_cos: [(f64, f64); MAX_BODIES],
    /// Twist of body i in its frame.
    pub(crate) vel: [Motion; MAX_BODIES],
    /// Spatial acceleration of body i in its frame (RNEA scratch).
    pub(crate) acc: [Motion; MAX_BODIES],
    /// Spatial force on body i from its parent (RNEA scratch).
    pub(crate) force: [Force; MAX_BODIES],
    /// External spatial force on body i, in its frame.
    pub(crate) f_ext: [Force; MAX_BODIES],
    /// Composite inertia of the subtree at body i (CRBA scratch).
    pub(crate) composite: [Inertia; MAX_BODIES],
    /// Last mass matrix.
    pub(crate) mass_matrix: MassMatrix,
}

impl Default for Data {
    fn default() -> Self {
        Self::new()
    }
}

impl Data {
    /// A zeroed workspace (fits any robot up to [`crate::MAX_JOINTS`] joints).
    pub fn new() -> Self {
        Self {
            x_parent: [Placement::default(); MAX_BODIES],
            x_world: [Placement::default(); MAX_BODIES],
            joint_sin_cos: [(0.0, 1.0); MAX_BODIES],
            vel: [Motion::default(); MAX_BODIES],
            acc: [Motion::default(); MAX_BODIES],
            force: [Force::default(); MAX_BODIES],
            f_ext: [Force::default(); MAX_BODIES],
            composite: [Inertia::default(); MAX_BODIES],
            mass_matrix: MassMatrix::zeros(),
        }
    }
    /// Pose of body `i` in W (`rot = R_WL`, `pos = p_WL`) after [`crate::forward_kinematics`].
    pub fn link_pose_W(&self, i: usize) -> &Placement {
        &self.x_world[i]
    }
    /// Twist of body `i` in its own frame after [`crate::update_kinematics`].
    pub fn link_twist(&self, i: usize) -> &Motion {
        &self.vel[i]
    }
    /// The mass matrix of the last [`crate::mass_matrix`] call ([`crate::forward_dynamics()`]
    /// solves with the matrix's blocks and does not assemble it).
    pub fn last_mass_matrix(&self) -> &MassMatrix {
        &self.mass_matrix
    }
}
