//! `uam check`'s warnings on valid but implausible values: the ranges and the judgement are
//! `uam_run::plausible`, beside the scenario's and robot's validation.

pub use uam_run::plausible::{robot_warnings, scenario_warnings};
