//! The controller boundary (`uam_control::FlightController`): the runner calls a controller of
//! one's own at the loop rates, and the paper's controller through the boundary flies as before.

use uam_control::{
    AttitudeMeasurement, AttitudeOutput, Controller, FlightController, PositionMeasurement,
    PositionOutput,
};
use uam_run::{Scenario, runner};

fn setup(seconds: f64) -> runner::Setup {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/cart-42kg.toml");
    let mut s = runner::prepare(&Scenario::from_file(path.as_ref()).unwrap()).unwrap();
    s.n_steps = (seconds / s.scenario.timing.physics_dt_s).round() as u64;
    s
}

/// The paper's controller wrapped by a user's type that counts the ticks and checks their times.
struct Counting {
    inner: Controller,
    position_ticks: u64,
    attitude_ticks: u64,
    position_times_s: Vec<f64>,
}

impl FlightController for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput {
        self.position_ticks += 1;
        self.position_times_s.push(m.t_s);
        self.inner.position_tick(m)
    }
    fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput {
        self.attitude_ticks += 1;
        self.inner.attitude_tick(m)
    }
    fn last_position_output(&self) -> &PositionOutput {
        self.inner.last_position_output()
    }
    fn last_attitude_output(&self) -> &AttitudeOutput {
        self.inner.last_attitude_output()
    }
}

/// Through the boundary the paper's controller gives the same log bit for bit, its ticks come at
/// 10 ms and 4 ms from the first motion-capture delivery on, and the summary names the controller.
#[test]
fn a_plugged_in_controller_runs_at_the_loop_rates() {
    let s = setup(2.0);
    let direct = runner::run_setup(&s, &mut |_| {});
    let mut c = Counting {
        inner: Controller::new(s.controller),
        position_ticks: 0,
        attitude_ticks: 0,
        position_times_s: Vec::new(),
    };
    let plugged = runner::run_setup_with(&s, &mut c, &mut |_| {});
    assert_eq!(direct.log.rows.len(), plugged.log.rows.len());
    for (a, b) in direct.log.rows.iter().zip(&plugged.log.rows) {
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    assert_eq!(plugged.summary.controller, "counting");
    // One log row per position tick; position ticks 10 ms apart.
    assert_eq!(c.position_ticks as usize, plugged.log.rows.len());
    for w in c.position_times_s.windows(2) {
        assert!((w[1] - w[0] - 0.01).abs() < 1e-9, "{w:?}");
    }
    // Attitude ticks every 4 ms from the first position tick to the end (2 s).
    let t0 = c.position_times_s[0];
    let expect = ((2.0 - t0) / 0.004).floor() as u64 + 1;
    assert!(c.attitude_ticks.abs_diff(expect) <= 1, "{} vs {expect}", c.attitude_ticks);
}
