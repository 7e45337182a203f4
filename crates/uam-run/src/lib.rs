//! Runner: scenario files, multi-rate scheduling of plant, sensors and controller, logging, metrics.
//!
//! The runner is the one place that wires the simulator (`uam-sim`) to the controller
//! (`uam-control`); neither depends on the other.

pub mod calibration;
pub mod compare;
pub mod error;
pub mod estimator;
pub mod log;
pub mod metrics;
pub mod outcome;
pub mod plant;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod sweep;

pub use error::{FieldError, LoadError};
pub use log::{LogRow, RunLog};
pub use metrics::{Summary, summarize};
pub use outcome::Outcome;
pub use scenario::{ControllerName, Scenario, StructureSpec};
