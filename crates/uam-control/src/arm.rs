//! References of the exogenous arm controller and of the yaw (docs/CONTROLLER.md, "Arm and yaw"; Section V-A):
//! `theta_1,d = -phi_x`, `theta_2,d = -phi_y` keep the end-effector level so its pad stays flat on a
//! vertical surface (joint 1 about x_B, joint 2 about y_B), and the yaw reference is the yaw of the
//! contact surface's inward normal, so the end-effector faces it squarely.

use crate::math::wrap_angle;

/// Joint references `[-roll, -pitch]` \[rad\] from the measured Euler angles `[roll, pitch, yaw]`.
#[inline]
pub fn joint_reference(euler_rad: &[f64; 3]) -> [f64; 2] {
    [-euler_rad[0], -euler_rad[1]]
}

/// Yaw reference \[rad\] from the yaw of the surface's inward normal `yaw_s_rad` (wrapped to `[-pi, pi]`).
#[inline]
pub fn yaw_reference(yaw_s_rad: f64) -> f64 {
    wrap_angle(yaw_s_rad)
}
