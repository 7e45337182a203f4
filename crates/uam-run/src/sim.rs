//! The stepping core: one physics step of the world, its sensors, the estimator, the loops'
//! schedule, the outcome judgement and the log, for every front end (`uam run`, the PX4 emulator
//! of `uam sitl`, the HIL bridge to PX4 SITL, and bindings).
//!
//! A front end drives a [`Sim`] one physics step at a time, as MuJoCo's `mj_step` serves a viewer
//! and bindings. Each step has two halves:
//! 1. [`Sim::observe`]: the sensors' samples are delivered to the estimator (motion capture after
//!    its latency, the gyro at its instants, [`uam_sim::sensor_suite::SensorSuite`]); the contact at
//!    the step's start is known. The front end then runs its flight software on the loops that are
//!    due ([`Sim::position_due`], [`Sim::attitude_due`]) from measurements only
//!    ([`Sim::position_measurement`], [`Sim::attitude_measurement`], [`Sim::nav_estimate`]), sets
//!    the actuators ([`Sim::set_rotor_thrusts`], [`Sim::set_joint_refs`]) and records a row
//!    ([`Sim::record`]) with its own columns beside the truth;
//! 2. [`Sim::advance`]: the plant advances one RK4 step with the commands held, the sensors observe
//!    the step, and the end conditions are judged at its end time.
//!
//! [`Sim::step`] composes both halves for a [`FlightController`] (what `uam run` does); the PX4
//! emulator composes them with its flight stack. The same rules end every run ([`Sim::advance`],
//! [`Sim::judge_loss_of_control`]) and [`Sim::finish`] writes the same summary fields.
//!
//! Truth is available beside the measurements ([`Sim::state`], [`Sim::world_mut`]) for logs,
//! judgement and tests; the flight software never gets it from the core.

#![allow(non_snake_case)]

use crate::estimator::{
    com_and_pad_W, euler_zyx, gyro_sample, mocap_sample, surface_target, unit_quaternion,
};
use crate::log::{LogRow, RunLog};
use crate::metrics::{RunMeta, Summary, summarize};
use crate::outcome::Outcome;
use crate::runner::{RunResult, Setup, log_row, truth_row};
use nalgebra::{UnitQuaternion, Vector3};
use uam_control::{
    AttitudeEstimator, AttitudeMeasurement, FlightController, PositionMeasurement, PositionOutput,
    SurfaceMeasurement,
};
use uam_model::Data;
use uam_sim::contact::ContactResult;
use uam_sim::ground::GroundParams;
use uam_sim::sensor_suite::{Sample, SensorSuite, StepTruth};
use uam_sim::vehicle::{VehicleInput, VehicleState};
use uam_sim::world::{StepExtras, World, WorldState};

/// Where a run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Hovering at rest at the scenario's initial pose (the hover commands held until the flight
    /// software's first command): `uam run`. No floor.
    Hovering,
    /// Disarmed at rest on the floor below the scenario's initial position, rotors stopped, the
    /// floor `ground` on: the PX4 emulator.
    OnFloor(GroundParams),
}

/// The autopilot's navigation estimate (what PX4's EKF2 would give from the same sensors): the
/// newest delivered motion-capture position of the base carried to now with the velocity
/// estimate, the attitude estimate, the gyro's newest rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEstimate {
    /// Base position \[m\] in W (ENU).
    pub p_W: Vector3<f64>,
    /// Base velocity \[m/s\] in W, from the motion capture's successive positions (low-passed).
    pub v_W: Vector3<f64>,
    /// Attitude estimate (body FLU to W).
    pub q_WB: UnitQuaternion<f64>,
    /// Gyro body rate \[rad/s\] in B (FLU).
    pub w_B: Vector3<f64>,
    /// Capture time of the newest motion-capture sample used \[s\].
    pub t_capture_s: f64,
}

/// The velocity from successive motion-capture positions, first-order low-passed.
#[derive(Debug, Clone, Copy, Default)]
struct VelocityFromMocap {
    last: Option<(f64, Vector3<f64>)>,
    v_W: Vector3<f64>,
}

impl VelocityFromMocap {
    /// Low-pass time constant \[s\].
    const TAU_S: f64 = 0.03;
    fn update(&mut self, t_s: f64, p_W: &Vector3<f64>) {
        match self.last {
            Some((t0, p0)) if t_s > t0 => {
                let h = t_s - t0;
                let raw = (p_W - p0) / h;
                let a = h / (Self::TAU_S + h);
                self.v_W += (raw - self.v_W) * a;
                self.last = Some((t_s, *p_W));
            }
            Some(_) => {}
            None => self.last = Some((t_s, *p_W)),
        }
    }
}

/// Tracks how long a condition has held.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Timer {
    since_s: Option<f64>,
}

impl Timer {
    /// Updates with the condition at `t_s`; returns how long it has held.
    pub(crate) fn update(&mut self, cond: bool, t_s: f64) -> f64 {
        if !cond {
            self.since_s = None;
            return 0.0;
        }
        t_s - *self.since_s.get_or_insert(t_s)
    }
}

/// Whether the thrust is saturated (the `end.max_thrust_saturated_s` condition): the vehicle does
/// not get the collective thrust the controller asks for, because the position loop clamped its
/// thrust command to `[T_min, T_max]`, or the allocation delivered another collective (the air-mode
/// moved it to fit the torque, or rotors sit at their limits). Each loop's flag holds from its tick
/// to its next tick, so the condition is defined at every physics step whatever the two periods.
/// A torque the allocation scales down at the commanded collective is not thrust saturation.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ThrustSaturation {
    command_clamped: bool,
    collective_short: bool,
}

impl ThrustSaturation {
    /// After a position tick: was the thrust command clamped?
    pub(crate) fn position_tick(&mut self, thrust_limited: bool) {
        self.command_clamped = thrust_limited;
    }
    /// After an attitude tick: the collective the allocation achieved against the command \[N\].
    pub(crate) fn attitude_tick(&mut self, achieved_n: f64, commanded_n: f64) {
        self.collective_short =
            (achieved_n - commanded_n).abs() > 1e-9 * commanded_n.abs().max(1.0);
    }
    pub(crate) fn active(&self) -> bool {
        self.command_clamped || self.collective_short
    }
}

/// The tilt \[deg\] if it exceeds `limit_deg`, from `R_WB[2][2] = cos(tilt)`: the rule a run ends
/// with (`end.max_tilt_deg`), which `uam fly`'s companion applies to its odometry too.
#[inline]
pub fn tilt_exceeded_deg(r22: f64, limit_deg: f64) -> Option<f64> {
    let tilt = r22.clamp(-1.0, 1.0).acos().to_degrees();
    (tilt > limit_deg).then_some(tilt)
}

/// `R_WB[2][2]` of a unit quaternion, the entry nalgebra's `to_rotation_matrix` gives (same
/// operations), without the other eight.
#[inline]
pub fn r22(q: &UnitQuaternion<f64>) -> f64 {
    let (i, j, k, w) = (q.i, q.j, q.k, q.w);
    w * w - i * i - j * j + k * k
}

/// Whether the run goes on after a call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The run goes on.
    Running,
    /// The run has ended (an end condition, or the scenario's duration with [`Sim::step`]).
    Ended,
}

/// The stepping core (see the module documentation). A clone is an independent copy of the whole
/// run at its current step (plant, sensors and their noise streams, estimator, log, judges).
#[derive(Clone)]
pub struct Sim {
    setup: Setup,
    plant: World,
    /// The state at the current step's start, and the buffer the step writes its end state into:
    /// boxed, so that the step swaps two pointers instead of two whole states.
    x: Box<WorldState>,
    x_next: Box<WorldState>,
    input: VehicleInput,
    servo_offset: [f64; 2],
    sensors: SensorSuite,
    est: AttitudeEstimator,
    extras: StepExtras,
    est_data: Data,
    log: RunLog,
    /// Rows recorded every this many calls of [`Sim::record`] (doubles when the log is full).
    log_every: u64,
    records: u64,
    max_log_rows: Option<usize>,
    continue_after_end: bool,
    task_active: bool,
    first_contact: Option<f64>,
    sat_timer: Timer,
    lost_timer: Timer,
    saturation: ThrustSaturation,
    outcome: Outcome,
    k: u64,
    contact: Option<ContactResult>,
    last_pos_out: Option<PositionOutput>,
    /// The structure's measured pose `[x, y, yaw]` of this tick's motion-capture sample, for a
    /// controller with a planar task.
    structure_pose: Option<[f64; 3]>,
    velocity: VelocityFromMocap,
    m_c: f64,
    pad_r: f64,
    /// Above this `R_WB[2][2]` the tilt is certainly under `end.max_tilt_deg`
    /// ([`tilt_clear_r22`]): the step's end skips the arc cosine.
    tilt_r22_clear: f64,
    /// The last attitude estimate converted to ZYX Euler angles (its bits and the angles): the
    /// position and attitude loops ticking on the same step read the same estimate.
    euler_of_estimate: Option<([u64; 4], [f64; 3])>,
}

/// `k as f64`, by the signed conversion below 2^63 (one instruction on x86-64 against the
/// unsigned one's sign test and fix-up; both round the same integer to nearest, so the same bits).
#[inline]
fn u64_as_f64(k: u64) -> f64 {
    match i64::try_from(k) {
        Ok(k) => k as f64,
        Err(_) => k as f64,
    }
}

/// The `R_WB[2][2]` above which the tilt `acos(r22)` is under `limit_deg` whatever the rounding:
/// `cos(limit) + 1e-9` (the arc cosine's slope is at least 1, so that margin is at least 1e-9 rad
/// of tilt, far above the rounding of [`tilt_exceeded_deg`]; above 1 for limits under about
/// 0.0026 deg, which then always take the arc cosine).
fn tilt_clear_r22(limit_deg: f64) -> f64 {
    limit_deg.to_radians().cos() + 1e-9
}

impl Sim {
    /// The world of a prepared scenario at its start (a robot that cannot hover at the start pose
    /// panics: [`crate::runner::prepare`] and [`crate::runner::check_hover`] refuse it).
    pub fn new(setup: &Setup, start: Start) -> Self {
        let sc = &setup.scenario;
        let robot = &setup.robot;
        // One gravity: the world puts the structure's floor load under the vehicle's.
        let mut plant = World::new(robot.clone(), setup.structure.clone(), setup.contact.clone());
        let (x, input, servo_offset) = match start {
            Start::Hovering => {
                let (vehicle0, hover_input) = plant
                    .vehicle_mut()
                    .hover(Vector3::from(sc.p_WB0_m), sc.yaw0_rad, &[0.0; 2])
                    .expect("hover was checked by prepare");
                // The servos hold the arm with a gravity offset; the controller's joint
                // references are angles.
                let off = [hover_input.joint_pos_ref_rad[0], hover_input.joint_pos_ref_rad[1]];
                (plant.initial_state(vehicle0), hover_input, off)
            }
            Start::OnFloor(ground) => {
                plant = plant.with_ground(ground.clone());
                // Slightly into the floor (the gear's static sink), rotors stopped.
                let z0 = ground.touchdown_height_m() - 0.0003;
                let p0 = Vector3::new(sc.p_WB0_m[0], sc.p_WB0_m[1], z0);
                let (mut v, hover) =
                    plant.vehicle_mut().hover(p0, sc.yaw0_rad, &[0.0; 2]).expect("checked");
                v.rotor_speed_rad_s = [0.0; uam_model::MAX_ROTORS];
                let mut input = hover;
                input.rotor_thrust_cmd_n = [0.0; uam_model::MAX_ROTORS];
                let off = [hover.joint_pos_ref_rad[0], hover.joint_pos_ref_rad[1]];
                (plant.initial_state(v), input, off)
            }
        };
        Self {
            setup: setup.clone(),
            x: Box::new(x),
            x_next: Box::new(x),
            plant,
            input,
            servo_offset,
            sensors: SensorSuite::new(&setup.sensors, sc.seed),
            est: AttitudeEstimator::new(),
            extras: StepExtras::default(),
            est_data: Data::new(),
            log: RunLog {
                rows: Vec::with_capacity((setup.n_steps / setup.position_steps + 2) as usize),
            },
            log_every: 1,
            records: 0,
            max_log_rows: None,
            continue_after_end: false,
            task_active: true,
            first_contact: None,
            sat_timer: Timer::default(),
            lost_timer: Timer::default(),
            saturation: ThrustSaturation::default(),
            outcome: Outcome::Completed,
            k: 0,
            contact: None,
            last_pos_out: None,
            structure_pose: None,
            velocity: VelocityFromMocap::default(),
            m_c: robot.total_mass_kg(),
            pad_r: robot.end_effector().pad_radius_m,
            tilt_r22_clear: tilt_clear_r22(sc.end.max_tilt_deg),
            euler_of_estimate: None,
        }
    }

    /// Bounds the log to `rows` rows for an open-ended run: when full, every second row is dropped
    /// and rows are then recorded half as often, so the log spans the whole run at a coarser
    /// period.
    pub fn with_max_log_rows(mut self, rows: usize) -> Self {
        self.max_log_rows = Some(rows.max(2));
        self
    }

    /// Keeps the physics going after the run's outcome is decided (a vehicle that failed keeps
    /// falling, for a front end serving a live link); the outcome stays the first one.
    pub fn continuing_after_end(mut self) -> Self {
        self.continue_after_end = true;
        self
    }

    /// Whether the scenario's task runs (default: always, as in `uam run`). Only a contact made
    /// while it runs is the first contact that starts the pushing phase and the loss-of-control
    /// rules, and the lost-contact rule holds only while it runs: a flight around the task
    /// (take-off, back-off, landing, a test flight through the emulator) may touch or leave the
    /// structure without being judged as a push.
    pub fn set_task_active(&mut self, on: bool) {
        if !on {
            self.lost_timer = Timer::default();
        }
        self.task_active = on;
    }

    /// Divides the physics step by `factor` from the current step on: the run continues exactly
    /// as a run of the same scenario prepared with `physics_dt_s / factor` would from this state
    /// (step counts and the step index scaled; the loop periods, the sensors' instants and the
    /// simulated time unchanged: `t_s` is the same number). For the step-convergence check that
    /// continues a run at a fine step from a state of the coarse run ([`crate::convergence`]).
    ///
    /// # Panics
    /// If `factor` is 0.
    pub fn refine_step(&mut self, factor: u64) {
        assert!(factor > 0, "refine_step by 0");
        let f = factor as f64;
        self.setup.scenario.timing.physics_dt_s /= f;
        self.setup.position_steps *= factor;
        self.setup.attitude_steps *= factor;
        self.setup.n_steps *= factor;
        self.k *= factor;
    }

    /// The prepared scenario.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// Physics steps done.
    pub fn k(&self) -> u64 {
        self.k
    }
    /// Simulated time \[s\] at the current step's start.
    pub fn t_s(&self) -> f64 {
        u64_as_f64(self.k) * self.setup.scenario.timing.physics_dt_s
    }
    /// The physics step \[s\].
    pub fn dt_s(&self) -> f64 {
        self.setup.scenario.timing.physics_dt_s
    }
    /// The true state (for logs, judgement and tests; not for flight software).
    pub fn state(&self) -> &WorldState {
        &self.x
    }
    /// Whether the structure slides in the true state under the held input
    /// ([`World::structure_sliding`]; for tests and the convergence study, not for flight
    /// software).
    pub fn structure_sliding(&mut self) -> bool {
        self.plant.structure_sliding(&self.x, &self.input)
    }
    /// The world (truth).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.plant
    }
    /// The outcome so far.
    pub fn outcome(&self) -> &Outcome {
        &self.outcome
    }
    /// The log so far.
    pub fn log(&self) -> &RunLog {
        &self.log
    }
    /// Time of the first pad-structure contact \[s\].
    pub fn first_contact_s(&self) -> Option<f64> {
        self.first_contact
    }
    /// The total mass \[kg\].
    pub fn mass_kg(&self) -> f64 {
        self.m_c
    }
    /// The contact at the current step's start (after [`Sim::observe`]).
    pub fn contact(&mut self) -> ContactResult {
        match self.contact {
            Some(c) => c,
            None => {
                let c = self.plant.contact_at(&self.x);
                self.contact = Some(c);
                c
            }
        }
    }
    /// The plant input held over the next step.
    pub fn input(&self) -> &VehicleInput {
        &self.input
    }

    /// First half of a step: the sensors' samples due at the step's start go to the estimator;
    /// the contact at the start is found (and the first contact noted, while the task runs:
    /// [`Sim::set_task_active`]).
    pub fn observe(&mut self) {
        let t = self.t_s();
        if self.k == 0 {
            let truth = StepTruth {
                world: &self.plant,
                x0: &self.x,
                x1: &self.x,
                extras: &self.extras,
                t_s: t,
                h_s: 0.0,
            };
            let est = &mut self.est;
            self.sensors.observe(&truth, |s| feed(est, s));
        }
        if let Some(m) = self.sensors.mocap_vehicle(t) {
            self.est.set_mocap(mocap_sample(&m));
            self.velocity.update(m.t_capture_s, &m.p_W);
        }
        let contact =
            self.extras.end_contact.take().unwrap_or_else(|| self.plant.contact_at(&self.x));
        // A touch outside the task (a flight through the emulator passing the structure before
        // or after its push) is not the task's first contact: the loss-of-control rules and the
        // pushing phase start at a contact made while the task runs.
        if contact.active && self.task_active && self.first_contact.is_none() {
            self.first_contact = Some(t);
        }
        self.contact = Some(contact);
    }

    /// Whether the position loop ticks on this step.
    pub fn position_due(&self) -> bool {
        self.k.is_multiple_of(self.setup.position_steps)
    }
    /// Whether the attitude loop ticks on this step.
    pub fn attitude_due(&self) -> bool {
        self.k.is_multiple_of(self.setup.attitude_steps)
    }

    /// What the position loop sees now (`None` before the first motion-capture delivery): CoM and
    /// pad from the measured pose and the encoders (read now) through the nominal kinematics, the
    /// attitude estimate, the structure's measured surface.
    pub fn position_measurement(&mut self) -> Option<PositionMeasurement> {
        let t = self.t_s();
        let (mv, att) = (self.est.mocap()?, self.est.attitude()?);
        let att = unit_quaternion(&att);
        let joints = self.sensors.joint_angles_rad(&self.x.vehicle);
        let (p_c, p_e) = com_and_pad_W(
            &self.setup.nominal_robot,
            &mut self.est_data,
            &mv.p_W_m.into(),
            &att,
            &joints,
        );
        let surface = self.sensors.mocap_structure(t).map(|ms| {
            let s_meas = self.setup.structure.state_from_pose(&ms.p_W, &ms.q_WB);
            self.structure_pose = Some(s_meas.q);
            let (p_s, yaw_s) = surface_target(&self.setup.structure, &s_meas, self.pad_r);
            SurfaceMeasurement { p_WS: p_s.into(), yaw_s_rad: yaw_s }
        });
        Some(PositionMeasurement {
            t_s: t,
            p_WC: p_c.into(),
            p_WE: p_e.into(),
            euler_rad: self.estimate_euler(&att),
            surface,
        })
    }

    /// What the attitude loop sees now (`None` before the estimator has an attitude and a gyro
    /// sample): the attitude estimate, the gyro, the encoders (read now).
    pub fn attitude_measurement(&mut self) -> Option<AttitudeMeasurement> {
        let (att, g) = (self.est.attitude()?, self.est.gyro()?);
        let joints = self.sensors.joint_angles_rad(&self.x.vehicle);
        Some(AttitudeMeasurement {
            euler_rad: self.estimate_euler(&unit_quaternion(&att)),
            omega_B_rad_s: g.omega_B_rad_s,
            joint_rad: joints,
        })
    }

    /// [`euler_zyx`] of the attitude estimate `q`, converted once per estimate (a function of the
    /// quaternion's bits alone: the same numbers as converting again).
    fn estimate_euler(&mut self, q: &UnitQuaternion<f64>) -> [f64; 3] {
        let bits = [q.w, q.i, q.j, q.k].map(f64::to_bits);
        match self.euler_of_estimate {
            Some((b, e)) if b == bits => e,
            _ => {
                let e = euler_zyx(q);
                self.euler_of_estimate = Some((bits, e));
                e
            }
        }
    }

    /// The autopilot's navigation estimate now (`None` before the first motion-capture delivery
    /// and gyro sample); draws no noise.
    pub fn nav_estimate(&self) -> Option<NavEstimate> {
        let t = self.t_s();
        let m = self.sensors.mocap_vehicle(t)?;
        let att = unit_quaternion(&self.est.attitude()?);
        let w = Vector3::from(self.est.gyro()?.omega_B_rad_s);
        let v = self.velocity.v_W;
        let age = (t - m.t_capture_s).max(0.0);
        Some(NavEstimate {
            p_W: m.p_W + v * age,
            v_W: v,
            q_WB: att,
            w_B: w,
            t_capture_s: m.t_capture_s,
        })
    }

    /// The structure's newest delivered motion-capture pose.
    pub fn structure_mocap(&self) -> Option<uam_sim::sensors::PoseMeasurement> {
        self.sensors.mocap_structure(self.t_s())
    }
    /// The vehicle's newest delivered motion-capture pose.
    pub fn vehicle_mocap(&self) -> Option<uam_sim::sensors::PoseMeasurement> {
        self.sensors.mocap_vehicle(self.t_s())
    }

    /// The rotor thrust commands \[N\] held from now.
    pub fn set_rotor_thrusts(&mut self, thrust_n: &[f64; 4]) {
        self.input.rotor_thrust_cmd_n[..4].copy_from_slice(thrust_n);
    }
    /// The arm's joint references \[rad\] held from now (the servos add their gravity offset).
    pub fn set_joint_refs(&mut self, joint_ref_rad: [f64; 2]) {
        for j in 0..2 {
            self.input.joint_pos_ref_rad[j] = joint_ref_rad[j] + self.servo_offset[j];
        }
    }
    /// The servo references \[rad\] as the plant takes them (no gravity offset added: an
    /// autopilot's servo outputs).
    pub fn set_servo_refs(&mut self, servo_ref_rad: [f64; 2]) {
        self.input.joint_pos_ref_rad[..2].copy_from_slice(&servo_ref_rad);
    }
    /// The position loop's thrust command was clamped (the thrust-saturation rule).
    pub fn note_thrust_clamped(&mut self, clamped: bool) {
        self.saturation.position_tick(clamped);
    }
    /// The collective the allocation achieved against the command \[N\] (the thrust-saturation
    /// rule).
    pub fn note_collective(&mut self, achieved_n: f64, commanded_n: f64) {
        self.saturation.attitude_tick(achieved_n, commanded_n);
    }

    /// Ends the run with `o` (the first outcome stays).
    pub fn fail(&mut self, o: Outcome) {
        if self.outcome.is_completed() {
            self.outcome = o;
        }
    }

    /// The loss-of-control rules after the first contact, from the truth: the heading off the
    /// flight software's yaw reference by more than `end.max_heading_error_deg`
    /// (`HeadingLost`), or the pad farther than `end.max_pad_distance_m` from the face or from
    /// the pad's reference when the flight software has one (`LeftSurface`). Call on position
    /// ticks.
    pub fn judge_loss_of_control(&mut self, yaw_ref_rad: f64, pad_ref_W: Option<Vector3<f64>>) {
        if self.first_contact.is_none() {
            return;
        }
        let yaw = crate::estimator::yaw_zyx(&self.x.vehicle.attitude());
        let pad = self.plant.vehicle_mut().pad_position_W(&self.x.vehicle);
        self.judge_loss_of_control_at(yaw_ref_rad, pad_ref_W, yaw, &pad);
    }

    /// [`Sim::judge_loss_of_control`] with the true yaw \[rad\] and pad centre \[m, W\] at the
    /// current step given (a log row's, computed from the same state by the same operations).
    fn judge_loss_of_control_at(
        &mut self,
        yaw_ref_rad: f64,
        pad_ref_W: Option<Vector3<f64>>,
        yaw: f64,
        pad: &Vector3<f64>,
    ) {
        if self.first_contact.is_none() {
            return;
        }
        let t = self.t_s();
        let end = &self.setup.scenario.end;
        let err = uam_control::math::wrap_angle(yaw - yaw_ref_rad).abs().to_degrees();
        if err > end.max_heading_error_deg && self.outcome.is_completed() {
            self.outcome = Outcome::HeadingLost {
                t_s: t,
                heading_error_deg: err,
                limit_deg: end.max_heading_error_deg,
            };
        }
        let face =
            self.setup.structure.face_toward(&self.x.structure, pad).signed_distance_m(pad).abs();
        let to_ref = pad_ref_W.map_or(0.0, |r| (pad - r).norm());
        let d = face.max(to_ref);
        if d > end.max_pad_distance_m && self.outcome.is_completed() {
            self.outcome =
                Outcome::LeftSurface { t_s: t, distance_m: d, limit_m: end.max_pad_distance_m };
        }
    }

    /// Records one log row at the step's start: the truth, with `fill` setting the flight
    /// software's columns (references, thrust, internals).
    pub fn record(&mut self, fill: impl FnOnce(&mut LogRow)) {
        self.records += 1;
        if !(self.records - 1).is_multiple_of(self.log_every) {
            return;
        }
        let t = self.t_s();
        let contact = self.contact();
        // The pushing phase: after the first contact, while the task runs (a flight through
        // the emulator backs off and lands after its push; those rows are not the push).
        let pushing = self.first_contact.is_some() && self.task_active;
        let mut row = truth_row(
            &mut self.plant,
            &self.setup.structure,
            &self.x,
            t,
            &contact,
            pushing,
            self.m_c,
        );
        fill(&mut row);
        self.push_row(row);
    }

    fn push_row(&mut self, row: LogRow) {
        self.log.rows.push(row);
        if let Some(max) = self.max_log_rows
            && self.log.rows.len() >= max
        {
            let mut i = 0;
            self.log.rows.retain(|_| {
                i += 1;
                (i - 1) % 2 == 0
            });
            self.log_every *= 2;
        }
    }

    /// Second half of a step: the plant advances one RK4 step with the commands held, the
    /// sensors observe it, and the end conditions are judged at the step's end (non-finite state,
    /// tilt, altitude, thrust saturation, lost contact).
    pub fn advance(&mut self) -> Status {
        let judged = self.outcome.is_completed();
        if !judged && !self.continue_after_end {
            return Status::Ended;
        }
        let t = self.t_s();
        let dt = self.dt_s();
        let contact = self.contact.take().unwrap_or_else(|| self.plant.contact_at(&self.x));
        match self.plant.step_from_into_with_rates(
            &self.x,
            &contact,
            &self.input,
            dt,
            &mut self.x_next,
            &mut self.extras,
        ) {
            Ok(()) if self.x_next.is_finite() => std::mem::swap(&mut self.x, &mut self.x_next),
            _ => {
                self.fail(Outcome::NonFinite { t_s: t, what: "plant state".into() });
                // (A non-finite state cannot go on, whatever the front end wants.)
                self.continue_after_end = false;
                return Status::Ended;
            }
        }
        self.k += 1;
        let t1 = t + dt;
        // (x holds the step's end state, x_next its start.)
        let truth = StepTruth {
            world: &self.plant,
            x0: &self.x_next,
            x1: &self.x,
            extras: &self.extras,
            t_s: t,
            h_s: dt,
        };
        let est = &mut self.est;
        self.sensors.observe(&truth, |s| feed(est, s));
        if !judged {
            return Status::Ended;
        }
        let end = &self.setup.scenario.end;
        let r22_end = r22(&self.x.vehicle.attitude());
        if r22_end < self.tilt_r22_clear
            && let Some(tilt) = tilt_exceeded_deg(r22_end, end.max_tilt_deg)
        {
            self.outcome =
                Outcome::TiltExceeded { t_s: t1, tilt_deg: tilt, limit_deg: end.max_tilt_deg };
            return Status::Ended;
        }
        if self.x.vehicle.q[2] < end.min_altitude_m {
            self.outcome = Outcome::FloorCrash { t_s: t1, z_m: self.x.vehicle.q[2] };
            return Status::Ended;
        }
        let sat_s = self.sat_timer.update(self.saturation.active(), t1);
        if sat_s > end.max_thrust_saturated_s {
            self.outcome = Outcome::ThrustSaturated { t_s: t1, duration_s: sat_s };
            return Status::Ended;
        }
        if end.lost_contact_fails && self.first_contact.is_some() && self.task_active {
            let lost_s = self.lost_timer.update(!contact.active, t1);
            if lost_s > end.max_lost_contact_s {
                self.outcome = Outcome::LostContact { t_s: t1, duration_s: lost_s };
                return Status::Ended;
            }
        }
        Status::Running
    }

    /// One whole physics step with a [`FlightController`] on the scenario's schedule (`uam run`):
    /// [`Sim::observe`]; on a position tick the controller's position loop (once motion capture
    /// has delivered), the loss-of-control rules and one log row (from the first controller tick
    /// on); on an attitude tick (after the first position tick) its attitude loop; then, unless
    /// the scenario's duration is reached, [`Sim::advance`].
    pub fn step(&mut self, controller: &mut dyn FlightController) -> Status {
        self.observe();
        if self.position_due() {
            if let Some(m) = self.position_measurement() {
                // A box pushed to a goal pose: the controller's planar task reads the box's pose.
                if self.setup.scenario.task.is_some()
                    && let Some(q) = self.structure_pose.take()
                {
                    controller.set_structure_pose(q);
                }
                let out = controller.position_tick(&m);
                self.saturation.position_tick(out.internals.thrust_limited);
                self.last_pos_out = Some(out);
            }
            if let Some(out) = self.last_pos_out {
                let t = self.t_s();
                let contact = self.contact();
                let mut row = log_row(
                    &self.setup,
                    &mut self.plant,
                    &self.x,
                    t,
                    &contact,
                    self.first_contact,
                    &out,
                    self.m_c,
                );
                // The loss-of-control rules on the row's truth (its yaw is `yaw_zyx` and its pad
                // the pad centre at this state, bit for bit).
                let r = out.internals.p_WE_ref;
                self.judge_loss_of_control_at(
                    out.attitude_ref_rad[2],
                    Some(Vector3::new(r[0], r[1], r[2])),
                    row.yaw_rad,
                    &Vector3::new(row.pe_x_m, row.pe_y_m, row.pe_z_m),
                );
                let att = controller.last_attitude_output().internals;
                row.alloc_saturated = u8::from(att.allocation_saturated);
                row.yaw_torque_kept = att.yaw_scale;
                self.push_row(row);
            }
            if !self.outcome.is_completed() {
                return Status::Ended;
            }
        }
        if self.attitude_due()
            && self.last_pos_out.is_some()
            && let Some(m) = self.attitude_measurement()
        {
            let out = controller.attitude_tick(&m);
            self.input.rotor_thrust_cmd_n[..4].copy_from_slice(&out.rotor_thrust_n);
            self.set_joint_refs(out.joint_ref_rad);
            self.saturation.attitude_tick(
                out.internals.achieved_thrust_n,
                controller.last_position_output().thrust_n,
            );
        }
        if self.k == self.setup.n_steps {
            return Status::Ended;
        }
        self.advance()
    }

    /// The run's log, outcome and summary (the same fields for every front end); `controller`
    /// names the flight software, `has_horizontal_dob` whether it estimates the contact force.
    pub fn finish(
        &self,
        controller: &str,
        has_horizontal_dob: bool,
        wall_time_s: f64,
    ) -> RunResult {
        self.finish_until(f64::INFINITY, controller, has_horizontal_dob, wall_time_s)
    }

    /// [`Sim::finish`] on the log's rows up to `t_end_s` (a rehearsal's task: without the flight
    /// around it).
    pub fn finish_until(
        &self,
        t_end_s: f64,
        controller: &str,
        has_horizontal_dob: bool,
        wall_time_s: f64,
    ) -> RunResult {
        let log =
            RunLog { rows: self.log.rows.iter().filter(|r| r.t_s <= t_end_s).cloned().collect() };
        self.result_with(log, controller, has_horizontal_dob, wall_time_s)
    }

    /// [`Sim::finish`] of a run that ends here: the log moves into the result instead of being
    /// copied (the same result).
    pub fn into_result(
        mut self,
        controller: &str,
        has_horizontal_dob: bool,
        wall_time_s: f64,
    ) -> RunResult {
        let log = std::mem::take(&mut self.log);
        self.result_with(log, controller, has_horizontal_dob, wall_time_s)
    }

    /// The result of the run on `log` (its rows, or the first of them).
    fn result_with(
        &self,
        log: RunLog,
        controller: &str,
        has_horizontal_dob: bool,
        wall_time_s: f64,
    ) -> RunResult {
        let sc = &self.setup.scenario;
        let meta = RunMeta {
            scenario: sc.name.clone(),
            structure: sc.structure.kind().to_string(),
            motion: self.setup.structure.motion(),
            controller: controller.to_string(),
            seed: sc.seed,
            has_horizontal_dob,
            vehicle_mass_kg: self.m_c,
        };
        let summary: Summary = summarize(&log, &meta, &self.outcome, wall_time_s);
        RunResult { log, outcome: self.outcome.clone(), summary }
    }

    /// The true vehicle state.
    pub fn vehicle(&self) -> &VehicleState {
        &self.x.vehicle
    }
}

/// A sample the sensors handed out, to the flight software's estimator (as its own sample type,
/// [`crate::estimator`]); a sensor the controller does not read is ignored.
fn feed(est: &mut AttitudeEstimator, s: Sample) {
    if let Sample::Gyro(g) = s {
        est.add_gyro(gyro_sample(&g));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The result that moves the log out of the run is the one that copies it.
    #[test]
    fn into_result_is_finish() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut sc = crate::Scenario::from_file(&dir.join("cart-42kg.toml")).unwrap();
        sc.duration_s = 3.0;
        let setup = crate::runner::prepare(&sc).unwrap();
        let mut sim = Sim::new(&setup, Start::Hovering);
        let mut c = uam_control::Controller::new(setup.controller);
        while sim.step(&mut c) == Status::Running {}
        let copied = sim.finish("dob", true, 0.5);
        let moved = sim.into_result("dob", true, 0.5);
        assert!(copied.log.rows.len() > 100);
        assert_eq!(copied.log, moved.log);
        assert_eq!(format!("{:?}", copied.summary), format!("{:?}", moved.summary));
        assert_eq!(format!("{:?}", copied.outcome), format!("{:?}", moved.outcome));
    }

    /// What the step shares between its blocks is what each computed before, bit for bit, at
    /// every physics step of two cart pushes (contact made, so the loss-of-control rules run) and
    /// a door: the log row's yaw is `yaw_zyx` of the true attitude and its pad the end-effector
    /// state's pad centre (what the rules computed for themselves), and the cached Euler angles of
    /// the estimate are `euler_zyx` of it.
    #[test]
    fn shared_truth_and_estimate_angles_are_the_ones_computed_afresh() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        for (name, seed) in [("cart-42kg", None), ("cart-33kg", Some(7)), ("door-95cm", None)] {
            let mut sc = crate::Scenario::from_file(&dir.join(format!("{name}.toml"))).unwrap();
            if let Some(seed) = seed {
                sc.seed = seed;
            }
            let setup = crate::runner::prepare(&sc).unwrap();
            let mut sim = Sim::new(&setup, Start::Hovering);
            let mut c = uam_control::Controller::new(setup.controller);
            let (mut rows, mut estimates) = (0, 0);
            while sim.step(&mut c) == Status::Running {
                let x = *sim.x;
                let contact = sim.contact();
                let row =
                    truth_row(&mut sim.plant, &setup.structure, &x, 0.0, &contact, true, sim.m_c);
                let yaw = crate::estimator::yaw_zyx(&x.vehicle.attitude());
                let pad = sim.plant.vehicle_mut().end_effector(&x.vehicle).p_WE;
                assert_eq!(row.yaw_rad.to_bits(), yaw.to_bits(), "{name} step {}", sim.k());
                for (r, p) in [row.pe_x_m, row.pe_y_m, row.pe_z_m].iter().zip(pad.iter()) {
                    assert_eq!(r.to_bits(), p.to_bits(), "{name} step {}", sim.k());
                }
                rows += 1;
                if let Some(q) = sim.est.attitude() {
                    let q = unit_quaternion(&q);
                    let fresh = euler_zyx(&q).map(f64::to_bits);
                    // (Twice: the conversion, then the cached angles.)
                    assert_eq!(sim.estimate_euler(&q).map(f64::to_bits), fresh, "{name}");
                    assert_eq!(sim.estimate_euler(&q).map(f64::to_bits), fresh, "{name}");
                    estimates += 1;
                }
            }
            assert!(sim.first_contact_s().is_some(), "{name}: the rules ran");
            assert!(rows > 4000 && estimates > 4000, "{name}: {rows} {estimates}");
        }
    }

    /// Above the clear threshold the arc cosine never reports the limit exceeded, and the
    /// threshold sits within 1e-8 of the limit's cosine (so only tilts within about 1e-8 rad of
    /// the limit take the arc cosine besides the ones above it), for limits from 0.001 to 180 deg.
    #[test]
    fn the_tilt_skip_never_hides_an_exceeded_limit() {
        for limit_deg in
            [0.001, 0.01, 1.0, 10.0, 35.0, 45.0, 70.0, 89.999, 90.0, 135.0, 179.9, 180.0]
        {
            let clear = tilt_clear_r22(limit_deg);
            let c = limit_deg.to_radians().cos();
            assert!(clear > c && clear - c <= 1.0000001e-9, "{limit_deg}");
            // The threshold itself, the next 100 doubles above it, then steps of 5e-8 to 1e-4.
            let mut r = clear;
            for k in 0..2100 {
                if r <= 1.0 {
                    assert_eq!(tilt_exceeded_deg(r, limit_deg), None, "{limit_deg}: r22 {r:e}");
                }
                r = if k < 100 { r.next_up() } else { clear + (k - 99) as f64 * 5e-8 };
            }
            // Just past the limit's cosine the arc cosine does report it.
            let beyond = c - 1e-6;
            if beyond >= -1.0 {
                assert!(tilt_exceeded_deg(beyond, limit_deg).is_some(), "{limit_deg}");
            }
        }
    }
}
