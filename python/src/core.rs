//! One world driven at the controller's loop rate, in Rust only (no Python types: `Send`, so the
//! vector environment steps many in threads): the stepping core [`uam_run::sim::Sim`] with the
//! paper's controller for the inner loops, and the three ways to command it.

use nalgebra::Vector3;
use uam_control::Controller;
use uam_run::runner::{RunResult, Setup, planar_task};
use uam_run::sim::{Sim, Start, Status};
use uam_sim::world::ExternalWrench;

/// What commands the world for the next control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// The paper's controller (the scenario's variant), Algorithm 1 making the reference: `uam run`.
    Paper,
    /// An end-effector reference `(p_e_r in W, yaw_r)` on top of the paper's position loop,
    /// observers, attitude loop and allocation.
    Reference([f64; 3], f64),
    /// The whole controller from outside: rotor thrusts \[N\] and joint references \[rad\],
    /// held over the period (no Rust controller runs).
    Direct { rotor_thrust_n: [f64; 4], joint_ref_rad: [f64; 2] },
}

/// One world, its paper controller, its clock.
pub struct Core {
    pub setup: Setup,
    pub sim: Sim,
    pub ctrl: Controller,
    external: ExternalWrench,
    clock: std::time::Instant,
    /// The run has ended (an end condition or the duration).
    ended: bool,
    /// A direct command was used (the summary names the controller `python`).
    used_direct: bool,
}

impl Core {
    /// A world at the start of `setup` (validated by `runner::prepare`).
    pub fn new(setup: Setup) -> Self {
        let sim = Sim::new(&setup, Start::Hovering);
        let ctrl = paper_controller(&setup);
        Self {
            setup,
            sim,
            ctrl,
            external: ExternalWrench::default(),
            clock: std::time::Instant::now(),
            ended: false,
            used_direct: false,
        }
    }

    /// Back to the start, with `seed` if given (the external wrench is cleared).
    pub fn reset(&mut self, seed: Option<u64>) {
        if let Some(s) = seed {
            self.setup.scenario.seed = s;
        }
        self.sim = Sim::new(&self.setup, Start::Hovering);
        self.ctrl = paper_controller(&self.setup);
        self.external = ExternalWrench::default();
        self.clock = std::time::Instant::now();
        self.ended = false;
        self.used_direct = false;
    }

    /// Whether the run has ended (an end condition or the duration).
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Physics steps per control period (the position loop's).
    pub fn steps_per_period(&self) -> u64 {
        self.setup.position_steps
    }

    /// Holds an external wrench from now on.
    pub fn set_external(&mut self, w: ExternalWrench) {
        self.external = w;
        self.sim.world_mut().set_external(w);
    }

    /// Runs `periods` control periods (or until the run ends) under `cmd`; returns whether the
    /// run goes on.
    pub fn step(&mut self, cmd: Command, periods: u32) -> bool {
        match cmd {
            Command::Paper => {
                self.ctrl.set_end_effector_target(None);
            }
            Command::Reference(p, yaw) => {
                self.ctrl.set_end_effector_target(Some((p, yaw)));
            }
            Command::Direct { .. } => self.used_direct = true,
        }
        let n = self.steps_per_period() * u64::from(periods.max(1));
        for _ in 0..n {
            if self.ended {
                return false;
            }
            let status = match cmd {
                Command::Direct { rotor_thrust_n, joint_ref_rad } => {
                    self.direct_step(&rotor_thrust_n, joint_ref_rad)
                }
                _ => self.sim.step(&mut self.ctrl),
            };
            if status == Status::Ended {
                self.ended = true;
                return false;
            }
        }
        true
    }

    /// One physics step under a direct command: the sensors observe, the commands are held, a
    /// log row at each position tick (the truth; the controller's columns at zero), the pad's
    /// distance from the face judged after first contact (the heading rule needs a yaw
    /// reference, which a direct command does not have).
    fn direct_step(&mut self, thrust: &[f64; 4], joints: [f64; 2]) -> Status {
        self.sim.observe();
        self.sim.set_rotor_thrusts(thrust);
        self.sim.set_joint_refs(joints);
        if self.sim.position_due() {
            let yaw = uam_run::estimator::euler_zyx(&self.sim.vehicle().attitude())[2];
            self.sim.judge_loss_of_control(yaw, None);
            self.sim.record(|_| {});
            if !self.sim.outcome().is_completed() {
                return Status::Ended;
            }
        }
        if self.sim.k() == self.setup.n_steps {
            return Status::Ended;
        }
        self.sim.advance()
    }

    /// The run's summary and log so far.
    pub fn result(&self, name: Option<&str>) -> RunResult {
        let variant = self.ctrl.params().variant;
        let default_name =
            if self.used_direct { "python".to_string() } else { variant.as_str().to_string() };
        let name = name.map_or(default_name, str::to_string);
        let has_dob = !self.used_direct && variant.has_horizontal_dob();
        self.sim.finish(&name, has_dob, self.clock.elapsed().as_secs_f64())
    }

    /// The true pad and the structure's push target \[m\] in W.
    pub fn truth_points(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let x = *self.sim.state();
        let pad = self.sim.world_mut().vehicle_mut().end_effector(&x.vehicle).p_WE;
        let target = self.setup.structure.push_target_W(&x.structure);
        (pad, target)
    }
}

/// The scenario's controller variant, with its planar task (a box pushed to a goal), as
/// `runner::run_setup` builds it.
pub fn paper_controller(setup: &Setup) -> Controller {
    let mut c = Controller::new(setup.controller);
    c.set_planar_task(planar_task(setup));
    c
}
