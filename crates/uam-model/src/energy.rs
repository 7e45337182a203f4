//! Mechanical energy and momentum of the whole robot, for conservation checks and logs.

use nalgebra::Vector3;

use crate::data::Data;
use crate::params::RobotParams;

/// Kinetic energy `1/2 v^T M v` \[J\], after [`crate::update_kinematics`]: the bodies'
/// `1/2 sum_i v_i^T I_i v_i` plus the servos' armature `1/2 sum_k I_a,k qdot_k^2` (the joint rate
/// recovered from the body twists as `s_k . (w_k - w_parent in k)`).
pub fn kinetic_energy_J(robot: &RobotParams, data: &Data) -> f64 {
    let bodies: f64 = (0..robot.n_bodies())
        .map(|i| {
            let v = &data.vel[i];
            let h = robot.body_inertia(i).mul_motion(v);
            0.5 * (v.lin.dot(&h.lin) + v.ang.dot(&h.ang))
        })
        .sum();
    let armature: f64 = (1..robot.n_bodies())
        .map(|i| {
            let w_parent = data.x_parent[i].motion_to_child(&data.vel[i - 1]).ang;
            let q_dot = robot.axes()[i - 1].dot(&(data.vel[i].ang - w_parent));
            0.5 * robot.armature_kg_m2(i - 1) * q_dot * q_dot
        })
        .sum();
    bodies + armature
}

/// Gravitational potential energy `m g z_com` \[J\] for gravity `g_m_s2` along -z of W, after
/// [`crate::forward_kinematics`].
pub fn potential_energy_J(robot: &RobotParams, data: &Data, g_m_s2: f64) -> f64 {
    robot.total_mass_kg() * g_m_s2 * crate::kinematics::com_position_W(robot, data).z
}

/// Linear momentum [kg m/s] and angular momentum about the world origin [kg m^2/s], both in W,
/// after [`crate::update_kinematics`].
pub fn momentum_W(robot: &RobotParams, data: &Data) -> (Vector3<f64>, Vector3<f64>) {
    let mut lin = Vector3::zeros();
    let mut ang = Vector3::zeros();
    for i in 0..robot.n_bodies() {
        let x = &data.x_world[i];
        let h = robot.body_inertia(i).mul_motion(&data.vel[i]);
        let l = x.rot * h.lin;
        lin += l;
        ang += x.rot * h.ang + x.pos.cross(&l);
    }
    (lin, ang)
}
