//! The controller boundary: what the runner calls at the loop rates (docs/ARCHITECTURE.md, "Add a
//! controller").
//!
//! The runner calls [`FlightController::position_tick`] every `timing.position_period_s` and
//! [`FlightController::attitude_tick`] every `timing.attitude_period_s` (the attitude loop from the
//! first position tick on), each with the measurements only (motion capture, gyro and encoders
//! through the estimator), and holds the returned rotor thrusts and joint references until the next
//! tick (zero-order hold). The paper's controller and its comparison variants (`pd`, `pid`,
//! `dob-f`, `dob`) are [`crate::Controller`]; a user's own controller implements the trait and is
//! handed to `uam_run::runner::run_setup_with` without editing the runner, or registered by name for
//! every `uam` command (`uam_cli::main_with`, `examples/own-controller`).
//!
//! What the runner reads back besides the commands: `PositionOutput::thrust_n`, `attitude_ref_rad`
//! and `internals.p_WE_ref` (the end-effector reference, for the logs and the left-surface check),
//! `AttitudeOutput::internals.achieved_thrust_n` (the collective thrust the rotors give, for the
//! thrust-saturation end condition), `allocation_saturated` and `yaw_scale` (logged). Other
//! internals may stay at their defaults.

use crate::controller::{AttitudeMeasurement, AttitudeOutput, PositionMeasurement, PositionOutput};

/// A controller the runner can fly: two loops with their own periods, measurements in, commands out.
pub trait FlightController {
    /// The name in summaries (`"dob"`, `"pd"`, ...; a user's own).
    fn name(&self) -> &str;
    /// One position-loop tick: attitude reference, collective thrust, arm references.
    fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput;
    /// One attitude-loop tick: rotor thrusts and arm references.
    fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput;
    /// The last position-loop output (held between ticks).
    fn last_position_output(&self) -> &PositionOutput;
    /// The last attitude-loop output (held between ticks; before the first tick, the hover command).
    fn last_attitude_output(&self) -> &AttitudeOutput;
    /// The structure's measured pose `[x, y, yaw]` \[m, rad\] before a position tick (the runner
    /// gives it for a box pushed to a goal; a controller without a planar task ignores it).
    fn set_structure_pose(&mut self, _pose: [f64; 3]) {}
    /// Contact switches of a planar task so far (0 without one).
    fn contact_switches(&self) -> u32 {
        0
    }
    /// Flown as a companion computer's position loop (`uam fly`: the autopilot flies the attitude
    /// and thrust setpoints), the collective thrust \[N\] sent, once per attitude period between
    /// position ticks (the paper's altitude DOB takes it through the nominal rotor lag); a
    /// controller that does not need it ignores it.
    fn note_collective_command(&mut self, _thrust_n: f64) {}
}

impl FlightController for crate::Controller {
    fn name(&self) -> &str {
        self.params().variant.as_str()
    }
    fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput {
        crate::Controller::position_tick(self, m)
    }
    fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput {
        crate::Controller::attitude_tick(self, m)
    }
    fn last_position_output(&self) -> &PositionOutput {
        crate::Controller::last_position_output(self)
    }
    fn last_attitude_output(&self) -> &AttitudeOutput {
        crate::Controller::last_attitude_output(self)
    }
    fn set_structure_pose(&mut self, pose: [f64; 3]) {
        crate::Controller::set_structure_pose(self, pose)
    }
    fn contact_switches(&self) -> u32 {
        self.planar_state().map_or(0, |r| r.contact_switches())
    }
    fn note_collective_command(&mut self, thrust_n: f64) {
        crate::Controller::note_collective_command(self, thrust_n)
    }
}
