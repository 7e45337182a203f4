//! Runner: scenario files, multi-rate scheduling of plant, sensors and controller, logging, metrics.
//!
//! The runner is the one place that wires the simulator (`uam-sim`) to the controller
//! (`uam-control`); neither depends on the other.
//!
//! - [`scenario`]: the typed scenario files, validated with errors naming file and field;
//! - [`calibration`]: the controller settings shared by every experiment;
//! - [`estimator`]: sensor samples to the controller's measurements;
//! - [`registry`]: controllers by name, the built-in variants and a user's own;
//! - [`runner`]: the multi-rate loop and the run outcome; [`log`], [`metrics`]: what a run
//!   records and what is computed from it; [`report`]: the paper's observations checked.
//!
//! ```
//! use uam_run::{Scenario, runner};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/cart-42kg.toml");
//! let mut setup = runner::prepare(&Scenario::from_file(path.as_ref()).unwrap()).unwrap();
//! // 1.5 s (at the scenario's physics step): from hover, the approach to the cart's face.
//! setup.n_steps = (1.5 / setup.scenario.timing.physics_dt_s).round() as u64;
//! let r = runner::run_setup(&setup, &mut |_| {});
//! assert!(r.outcome.is_completed());
//! // One log row per 10 ms position-loop tick.
//! assert_eq!(r.log.rows.len(), 150);
//! let last = r.log.rows.last().unwrap();
//! // The pad has come down from 0.95 m to the face's contact height (0.9 m) and towards the face,
//! // with the vehicle nearly level all along.
//! assert!((last.pe_z_m - 0.9).abs() < 0.01 && last.pe_x_m > r.log.rows[0].pe_x_m + 0.05);
//! assert!(r.log.rows.iter().all(|row| row.tilt_rad < 5f64.to_radians()));
//! ```

pub mod calibration;
pub mod controller_file;
pub mod convergence;
pub mod error;
pub mod estimator;
pub mod log;
pub mod metrics;
pub mod outcome;
pub mod plausible;
pub mod registry;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod seeds;
pub mod sim;

pub use controller_file::ControllerFile;
pub use error::{FieldError, LoadError};
pub use log::{LogRow, RunLog};
pub use metrics::{Summary, summarize};
pub use outcome::Outcome;
pub use registry::{ControllerChoice, ControllerRegistry, CustomController};
pub use scenario::{ControllerName, Scenario, StructureSpec};
