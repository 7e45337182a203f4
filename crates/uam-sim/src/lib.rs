//! The simulated plant: the aerial manipulator's actuators, the structures it pushes, contact, sensors.
//!
//! The plant gives derivatives; [`integrator`] integrates them. Nothing here knows the controller.

// Vehicle side (rotors, servos, the multibody vehicle plant, RK4).
pub mod integrator;
pub mod rotor;
pub mod servo;
pub mod vehicle;

// World side (contact, structures, sensors).
pub mod contact;
pub mod noise;
pub mod sensors;
pub mod structures;

/// TEMPORARY experiment switches (UAM_EXP env var), for docs/ACCURACY.md's isolation table.
pub fn exp(flag: &str) -> bool {
    static S: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    S.get_or_init(|| std::env::var("UAM_EXP").unwrap_or_default()).split(',').any(|f| f == flag)
}
