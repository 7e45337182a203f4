//! The DOB-based robust controller of D. Lee et al., "Aerial Manipulator Pushing a Movable Structure
//! using a DOB-based Robust Controller", IEEE RA-L 6(2), 2021, as a pure library: no_std, no heap,
//! deterministic, and independent of any simulator (it sees only measurement types).
//!
//! One module per block, each citing the paper's equation (numbers in parentheses are the paper's):
//! - [`q_filter`]: the Q-filter of (8) and (22), exactly discretized;
//! - [`saturation`]: the C^1 saturation `Pi`;
//! - [`dob_horizontal`]: the underactuated DOB (8);
//! - [`dob_fully_actuated`]: the fully-actuated DOB (22) with the corrected nominal model (6);
//! - [`position`]: horizontal and altitude PD on (7), and the PX4-style `pid` baseline;
//! - [`attitude`]: the attitude P-PID on a quaternion error, through the nominal model (6);
//! - [`allocation`]: quad-X allocation with rotor limits and priorities;
//! - [`arm`]: arm references `theta_d = -phi` and the yaw reference from the surface;
//! - [`push_reference`]: the end-effector reference generator (Section IV, Algorithm 1);
//! - [`nominal_dynamics`]: the rotor lag and the position delay of the recommended DOBs' nominal
//!   models (docs/ROBUSTNESS.md);
//! - [`velocity_estimator`]: velocities from sampled positions;
//! - [`attitude_estimator`]: the attitude from delayed motion capture and the gyro;
//! - [`config`]: configuration, nominal vehicle, variants, validation;
//! - [`controller`]: the composed controller, a position-loop tick and an attitude-loop tick;
//! - [`flight_controller`]: the boundary the runner calls ([`FlightController`]), for plugging in
//!   a controller of one's own.
//!
//! Frames and units: W is ENU, B is FLU, SI units and radians; frames are in field names
//! (`p_WC`: CoM in W; `omega_B_rad_s`: body rates in B). Symbols follow the paper (`Phi`, `q_u`, `u_u`).
//!
//! ```
//! use uam_control::{Controller, ControllerConfig, ControllerParams, PositionMeasurement,
//!                   AttitudeMeasurement, Variant, VehicleNominal};
//! let nominal = VehicleNominal::s500();
//! let params = ControllerParams::new(ControllerConfig::default(), nominal, Variant::Dob).unwrap();
//! let mut c = Controller::new(params);
//! let out = c.position_tick(&PositionMeasurement {
//!     t_s: 0.0, p_WC: [0.0, 0.0, 1.0], p_WE: [0.45, 0.0, 1.0], euler_rad: [0.0; 3], surface: None,
//! });
//! // Hovering where it is: level attitude reference and the nominal hover thrust m_c g.
//! assert!(out.attitude_ref_rad[0].abs() < 1e-12 && out.attitude_ref_rad[1].abs() < 1e-12);
//! assert!((out.thrust_n - nominal.mass_kg * 9.81).abs() < 1e-9);
//! let att = c.attitude_tick(&AttitudeMeasurement {
//!     euler_rad: [0.0; 3], omega_B_rad_s: [0.0; 3], joint_rad: [0.0; 2],
//! });
//! // The four rotors share the hover thrust equally.
//! for f in att.rotor_thrust_n { assert!((f - nominal.mass_kg * 9.81 / 4.0).abs() < 1e-9); }
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
// `!(x > 0.0)` is the deliberate NaN-rejecting form of every validation and guard in this crate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod allocation;
pub mod arm;
pub mod attitude;
pub mod attitude_estimator;
pub mod config;
pub mod controller;
pub mod dob_fully_actuated;
pub mod dob_horizontal;
pub mod error;
pub mod flight_controller;
pub mod math;
pub mod nominal_dynamics;
pub mod planar_reference;
pub mod position;
pub mod push_reference;
pub mod q_filter;
pub mod saturation;
pub mod velocity_estimator;

pub use attitude::AttitudeGains;
pub use attitude_estimator::{AttitudeEstimator, GyroSample, MocapSample};
pub use config::{
    ControllerConfig, ControllerParams, DobConfig, EnvelopeConfig, LimitsConfig, ReferenceConfig,
    RotorNominal, SaturationConfig, UnknownVariant, Variant, VehicleNominal,
};
pub use controller::{
    AttitudeInternals, AttitudeMeasurement, AttitudeOutput, Controller, PositionInternals,
    PositionMeasurement, PositionOutput, SurfaceMeasurement,
};
pub use error::{ParamError, ParamPath};
pub use flight_controller::FlightController;
pub use planar_reference::{PlanarParams, PlanarPhase, PlanarTask};
pub use position::{CascadedPidGains, PdGains};
pub use push_reference::{EnvelopeState, Phase, StructureKind};
