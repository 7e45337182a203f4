//! The simulated plant: the aerial manipulator's actuators, the structures it pushes, contact, sensors.
//!
//! The plant gives derivatives; [`integrator`] integrates them; [`world`] couples vehicle,
//! structure and contact and steps them. Nothing here knows the controller.

// Vehicle side (rotors, servos, the multibody vehicle plant, RK4).
pub mod integrator;
pub mod rotor;
pub mod servo;
pub mod vehicle;

// World side (contact, structures, sensors).
pub mod contact;
pub mod error;
pub mod ground;
pub mod nav_sensors;
pub mod noise;
pub mod sensor_suite;
pub mod sensors;
pub mod structures;

// The coupled world: vehicle + structure + contact, stepped together.
pub mod world;
