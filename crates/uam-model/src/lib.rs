//! Robot description, kinematics and floating-base multibody dynamics of an aerial manipulator
//! (a multirotor base with a serial arm of n revolute joints), as in docs/MODEL.md.
//!
//! Conventions (used in every name): world frame W is ENU with gravity along -z; the base frame B is
//! FLU with its origin at the multirotor's centre of mass; `p_WE` is the end-effector pad centre in
//! W, `R_WB` rotates B to W. Generalized coordinates follow Pinocchio's free-flyer convention
//! ([`ConfigVector`], [`VelocityVector`]). Spatial vectors are (linear, angular) ([`spatial`]).
//!
//! ```
//! use uam_model::*;
//! let robot = RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml")).unwrap();
//! let mut data = Data::new();
//! let mut q = ConfigVector::zeros();
//! q[6] = 1.0; // identity attitude (quaternion w)
//! let g = gravity(&robot, &mut data, &q);
//! // At rest with a level base, the base must supply the whole weight along z_B.
//! assert!((g[2] - robot.total_mass_kg() * GRAVITY_M_S2).abs() < 1e-12);
//! ```
#![allow(non_snake_case)]
#![warn(missing_docs)]

pub mod base_frame;
pub mod crba;
pub mod data;
mod dispatch;
mod elementary_arm;
pub mod energy;
pub mod error;
pub mod forward_dynamics;
mod joint_inertia;
pub mod kinematics;
pub mod params;
pub mod rnea;
pub mod robot_file;
pub mod spatial;
pub mod trig;
mod urdf;

pub use crba::mass_matrix;
pub use data::{ConfigVector, Data, MassMatrix, VelocityVector};
pub use energy::{kinetic_energy_J, momentum_W, potential_energy_J};
pub use error::{DynamicsError, ModelError};
pub use forward_dynamics::{
    forward_dynamics, forward_dynamics_on_kinematics, forward_dynamics_with_gravity,
};
pub use kinematics::{
    EndEffectorState, base_attitude, com_position_W, com_velocity_W, end_effector_jacobian_W,
    end_effector_state, forward_kinematics, forward_velocity, normalize_quaternion,
    point_jacobian_W, point_velocity_W, update_kinematics,
};
pub use params::{
    DEFAULT_SERVO_ARMATURE_KG_M2, EndEffectorParams, GRAVITY_M_S2, JointParams, MAX_BODIES,
    MAX_JOINTS, MAX_NQ, MAX_NV, MAX_ROTORS, RobotParams, RotorParams, ServoParams, Spin,
};
pub use rnea::{ExternalForce, bias, gravity, inverse_dynamics};
pub use spatial::{Force, Inertia, Motion, Placement};
pub use trig::sin_cos;
