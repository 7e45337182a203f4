//! The run loop: multi-rate scheduling of plant, sensors, estimator and the two controller loops.
//!
//! Every physics step `k` (time `t = k dt`, default 2 ms):
//! 1. the estimator takes the sensors' samples ([`uam_sim::sensor_suite::SensorSuite`]: motion
//!    capture of vehicle and structure and the gyro, each taken at its exact instant inside the
//!    previous step, motion capture delivered after its latency; encoders when read);
//! 2. every `position_period_s` (default 10 ms): the position loop runs on the newest delivered
//!    measurements, and one [`LogRow`] is recorded (from the first tick with a measurement on);
//! 3. every `attitude_period_s` (default 4 ms): the attitude loop runs and gives rotor thrusts and
//!    servo references;
//! 4. the plant (vehicle + structure + contact) advances one RK4 step with the commands held
//!    (zero-order hold);
//! 5. the run ends early if the state is non-finite, the tilt or altitude leaves its bounds, the
//!    thrust stays saturated (the collective thrust clamped, or not delivered by the allocation:
//!    `ThrustSaturation`), or (if the scenario says so) contact stays lost.
//!
//! The run starts hovering at rest (the vehicle's hover helper) in front of the structure; until the
//! first motion-capture sample is delivered the hover commands are held. The controller never sees
//! the truth: only [`uam_control::PositionMeasurement`] and [`uam_control::AttitudeMeasurement`]
//! built by [`crate::estimator`]. Same scenario and seed give bit-identical logs (no clocks, no hash
//! maps, fixed call order; only `Summary::wall_time_s` differs).

#![allow(non_snake_case)]

use crate::error::{FieldError, LoadError};
use crate::estimator::{
    com_and_pad_W, euler_zyx, gyro_sample, mocap_sample, surface_target, unit_quaternion,
};
use crate::log::{LogRow, PHASE_APPROACH, PHASE_PUSH, RunLog};
use crate::metrics::{RunMeta, Summary, summarize, tilt_of};
use crate::outcome::Outcome;
use crate::scenario::{Scenario, StructureSpec, merge_overrides, period_steps};
use nalgebra::Vector3;
use uam_control::{
    AttitudeEstimator, AttitudeMeasurement, Controller, ControllerParams, FlightController,
    PositionMeasurement, RotorNominal, StructureKind, SurfaceMeasurement, VehicleNominal,
};
use uam_model::{Data, RobotParams};
use uam_sim::contact::ContactParams;
use uam_sim::sensor_suite::{Sample, SensorSuite, StepTruth};
use uam_sim::sensors::SensorParams;
use uam_sim::structures::{SectionError, StructureParams};
use uam_sim::vehicle::{VehicleInput, VehiclePlant, VehicleState};
use uam_sim::world::{StepExtras, World, WorldState};

/// Everything a run needs, validated: built once from a scenario by [`prepare`].
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The robot the plant simulates (the truth).
    pub robot: RobotParams,
    /// The robot as the flight software knows it (the robot file): the controller's nominal model
    /// and the estimator's kinematics (CoM and pad from measured pose and encoders) come from it.
    /// Equal to `robot` unless a sweep perturbs the true robot.
    pub nominal_robot: RobotParams,
    /// The structure, with the shared calibration.
    pub structure: StructureParams,
    /// The contact law (shared calibration).
    pub contact: ContactParams,
    /// Sensors.
    pub sensors: SensorParams,
    /// Controller parameters.
    pub controller: ControllerParams,
    /// Physics steps per position-loop tick.
    pub position_steps: u64,
    /// Physics steps per attitude-loop tick.
    pub attitude_steps: u64,
    /// Number of physics steps.
    pub n_steps: u64,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// One row per position-loop tick.
    pub log: RunLog,
    /// How it ended.
    pub outcome: Outcome,
    /// Metrics.
    pub summary: Summary,
}

/// The structure's parameters: the simulator's defaults (the shared calibration: friction, sizes,
/// inertia) with the scenario's geometry and mass, and the scenario's `[structure.physics]`
/// overrides if any. For a validated scenario (an invalid override falls back to the defaults;
/// [`structure_params_checked`] reports it).
pub fn structure_params(spec: &StructureSpec) -> StructureParams {
    spec.params_or_defaults()
}

/// [`structure_params`], with the `[structure.physics]` overrides checked: unknown keys, wrong
/// types, keys the structure section sets itself, and values the simulator rejects are errors
/// naming `structure.physics.<field>` (or the section's own `structure.<field>`).
pub fn structure_params_checked(spec: &StructureSpec) -> Result<StructureParams, FieldError> {
    spec.params().map_err(|e| structure_error(&e))
}

/// A problem of the simulator's `[structure]` section as a scenario field error: the simulator
/// names the section's own fields (`mass_kg`, `physics.mu_static`, empty for the section); the
/// file's section is `structure`.
pub(crate) fn structure_error(e: &SectionError) -> FieldError {
    const SECTION: &str = "structure";
    match e {
        SectionError::Field { field, problem, allowed } => FieldError::new(
            if field.is_empty() { SECTION.to_string() } else { format!("{SECTION}.{field}") },
            problem.clone(),
            allowed.clone(),
        ),
        SectionError::Physics { text, error } => {
            crate::scenario::generated_text_error(text, error, "structure.physics")
        }
    }
}

/// The contact law: the shared calibration with the scenario's `[contact]` overrides, validated;
/// errors name `contact.<field>`.
pub fn contact_params(overrides: &toml::Table) -> Result<ContactParams, FieldError> {
    let p: ContactParams = from_table(overrides, "contact")?;
    p.validate().map_err(|e| sim_param_error("contact", &e))?;
    Ok(p)
}

/// The controller's nominal vehicle, from the robot file (what the flight software is told).
pub fn nominal_vehicle(robot: &RobotParams) -> Result<VehicleNominal, FieldError> {
    let rotors = robot.rotors();
    if rotors.len() != 4 {
        return Err(FieldError::new(
            "rotors",
            format!("{} rotors", rotors.len()),
            "exactly 4 (quad-X)",
        ));
    }
    if robot.n_joints() != 2 {
        return Err(FieldError::new(
            "joints",
            format!("{} joints", robot.n_joints()),
            "exactly 2 (the paper's arm)",
        ));
    }
    let j = robot.base_inertia_kg_m2();
    let r = |i: usize| RotorNominal {
        x_m: rotors[i].position_B_m.x,
        y_m: rotors[i].position_B_m.y,
        yaw_m: rotors[i].spin.drag_sign() * rotors[i].drag_to_thrust_m,
        thrust_min_n: rotors[i].thrust_min_n,
        thrust_max_n: rotors[i].thrust_max_n,
        time_constant_s: rotors[i].time_constant_s,
    };
    Ok(VehicleNominal {
        mass_kg: robot.total_mass_kg(),
        inertia_kg_m2: [j[(0, 0)], j[(1, 1)], j[(2, 2)]],
        rotors: [r(0), r(1), r(2), r(3)],
    })
}

/// A simulator parameter error as a scenario field error: the simulator names its own fields
/// (`mass_kg` of a cart, `gyro.rate_hz` of the sensors); the file's section is `section`.
fn sim_param_error(section: &str, e: &uam_sim::error::ParamError) -> FieldError {
    FieldError::new(format!("{section}.{}", e.field), format!("got {}", e.value), e.allowed)
}

/// Deserializes a parameter struct whose fields all have defaults from an override table; errors
/// name `section.field`.
fn from_table<T: serde::de::DeserializeOwned>(
    table: &toml::Table,
    section: &str,
) -> Result<T, FieldError> {
    let text = toml::to_string(table).map_err(|e| FieldError::new(section, e.to_string(), ""))?;
    crate::scenario::section_from_text(&text, section)
}

/// Validates everything a scenario refers to (robot file, controller configuration, sensors,
/// geometry) and builds the run's parameters. Every problem names its file and field.
pub fn prepare(s: &Scenario) -> Result<Setup, LoadError> {
    let robot = RobotParams::from_file(&s.robot_path).map_err(|e| LoadError {
        file: e.file.clone().into(),
        errors: vec![FieldError::new(
            e.field.clone(),
            e.problem.clone(),
            e.allowed.clone().unwrap_or_default(),
        )],
    })?;
    let mut errs = Vec::new();
    let structure = match structure_params_checked(&s.structure) {
        Ok(p) => p,
        Err(e) => {
            errs.push(e);
            structure_params(&s.structure)
        }
    };
    let contact = match contact_params(&s.contact) {
        Ok(p) => p,
        Err(e) => {
            errs.push(e);
            ContactParams::default()
        }
    };
    let sensors = match from_table::<SensorParams>(&s.sensors, "sensors") {
        Ok(p) => {
            if let Err(e) = p.validate() {
                errs.push(sim_param_error("sensors", &e));
            }
            p
        }
        Err(e) => {
            errs.push(e);
            SensorParams::default()
        }
    };
    let overrides = s.controller_overrides();
    for key in ["position_period_s", "attitude_period_s"] {
        if overrides.contains_key(key) {
            errs.push(FieldError::new(
                format!("controller_config.{key}"),
                "loop periods are set once, in [timing]",
                format!("timing.{key}"),
            ));
        }
    }
    if overrides
        .get("reference")
        .and_then(|r| r.as_table())
        .is_some_and(|r| r.contains_key("structure"))
    {
        errs.push(FieldError::new(
            "controller_config.reference.structure",
            "the structure kind comes from [structure].kind",
            "structure.kind",
        ));
    }
    let mut config = match merge_overrides(
        &crate::calibration::controller_config(),
        &overrides,
        "controller_config",
    ) {
        Ok(c) => c,
        Err(e) => {
            errs.push(e);
            crate::calibration::controller_config()
        }
    };
    config.position_period_s = s.timing.position_period_s;
    config.attitude_period_s = s.timing.attitude_period_s;
    config.reference.structure =
        if structure.is_hinged() { StructureKind::Door } else { StructureKind::Cart };
    let nominal = match nominal_vehicle(&robot) {
        Ok(n) => Some(n),
        Err(e) => {
            return Err(LoadError::one(&s.robot_path, e));
        }
    };
    let controller = nominal.and_then(|n| match ControllerParams::new(config, n, s.controller) {
        Ok(p) => Some(p),
        Err(e) => {
            errs.push(FieldError::new(
                format!("controller_config.{}", e.path()),
                format!("got {}", e.value),
                e.requirement,
            ));
            None
        }
    });
    let dt = s.timing.physics_dt_s;
    let position_steps = period_steps(s.timing.position_period_s, dt).unwrap_or(1);
    let attitude_steps = period_steps(s.timing.attitude_period_s, dt).unwrap_or(1);
    // Geometry: the pad must start in front of the face, not touching it.
    if errs.is_empty() {
        let mut vehicle = VehiclePlant::new(robot.clone());
        match vehicle.hover(Vector3::from(s.p_WB0_m), s.yaw0_rad, &[0.0; 2]) {
            Ok((x, _)) => {
                let pad = vehicle.end_effector(&x).p_WE;
                let face = structure.face(&structure.initial_state());
                let gap = face.signed_distance_m(&pad) - robot.end_effector().pad_radius_m;
                if gap <= 0.0 {
                    errs.push(FieldError::new(
                        "initial.position_m",
                        format!(
                            "the pad starts {:.3} m behind the structure's face (pad at {:?})",
                            -gap,
                            pad.as_slice()
                        ),
                        "a position with the pad in front of the face",
                    ));
                }
            }
            Err(e) => errs.push(FieldError::new(
                "robot",
                format!("cannot hover: {e}"),
                "a robot that can hover",
            )),
        }
    }
    let Some(controller) = controller.filter(|_| errs.is_empty()) else {
        return Err(LoadError { file: s.file.clone(), errors: errs });
    };
    Ok(Setup {
        scenario: s.clone(),
        nominal_robot: robot.clone(),
        robot,
        structure,
        contact,
        sensors,
        controller,
        position_steps,
        attitude_steps,
        n_steps: (s.duration_s / dt).round() as u64,
    })
}

/// Validates a scenario and everything it refers to.
pub fn check(s: &Scenario) -> Result<(), LoadError> {
    prepare(s).map(|_| ())
}

/// Prepares and runs a scenario; `progress` receives the fraction of simulated time done.
pub fn run(s: &Scenario, progress: &mut dyn FnMut(f64)) -> Result<RunResult, LoadError> {
    let setup = prepare(s)?;
    Ok(run_setup(&setup, progress))
}

/// Tracks how long a condition has held.
#[derive(Debug, Clone, Copy, Default)]
struct Timer {
    since_s: Option<f64>,
}

impl Timer {
    /// Updates with the condition at `t_s`; returns how long it has held.
    fn update(&mut self, cond: bool, t_s: f64) -> f64 {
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
struct ThrustSaturation {
    command_clamped: bool,
    collective_short: bool,
}

impl ThrustSaturation {
    /// After a position tick: was the thrust command clamped?
    fn position_tick(&mut self, thrust_limited: bool) {
        self.command_clamped = thrust_limited;
    }
    /// After an attitude tick: the collective the allocation achieved against the command \[N\].
    fn attitude_tick(&mut self, achieved_n: f64, commanded_n: f64) {
        self.collective_short =
            (achieved_n - commanded_n).abs() > 1e-9 * commanded_n.abs().max(1.0);
    }
    fn active(&self) -> bool {
        self.command_clamped || self.collective_short
    }
}

/// The tilt \[deg\] if it exceeds `limit_deg`, from `R_WB[2][2] = cos(tilt)`.
#[inline]
fn tilt_exceeded_deg(r22: f64, limit_deg: f64) -> Option<f64> {
    let tilt = r22.clamp(-1.0, 1.0).acos().to_degrees();
    (tilt > limit_deg).then_some(tilt)
}

/// `R_WB[2][2]` of a unit quaternion, the entry nalgebra's `to_rotation_matrix` gives (same
/// operations), without the other eight.
#[inline]
fn r22(q: &nalgebra::UnitQuaternion<f64>) -> f64 {
    let (i, j, k, w) = (q.i, q.j, q.k, q.w);
    w * w - i * i - j * j + k * k
}

/// Whether the setup's (true) robot can hover at the scenario's start pose, which
/// [`run_setup_with`] needs (it panics otherwise). [`prepare`] checks it for the robot it builds;
/// a caller that replaces `setup.robot` afterwards (the sweeps' true robot) checks it again.
pub fn check_hover(setup: &Setup) -> Result<(), String> {
    let sc = &setup.scenario;
    VehiclePlant::new(setup.robot.clone())
        .hover(Vector3::from(sc.p_WB0_m), sc.yaw0_rad, &[0.0; 2])
        .map(|_| ())
        .map_err(|e| format!("cannot hover: {e}"))
}

/// Runs a prepared scenario with the scenario's controller (the paper's `dob` or a comparison
/// variant, [`uam_control::Controller`]).
pub fn run_setup(setup: &Setup, progress: &mut dyn FnMut(f64)) -> RunResult {
    let mut controller = Controller::new(setup.controller);
    controller.set_planar_task(planar_task(setup));
    run_setup_with(setup, &mut controller, progress)
}

/// The controller's planar task for a scenario with a `[task]` (a box pushed to a goal pose):
/// the box's footprint and push height, the pad radius, the goal; `None` otherwise.
pub fn planar_task(setup: &Setup) -> Option<uam_control::PlanarTask> {
    let task = setup.scenario.task.as_ref()?;
    let StructureParams::Box(b) = &setup.structure else { return None };
    Some(uam_control::PlanarTask {
        half_length_m: 0.5 * b.length_m,
        half_width_m: 0.5 * b.width_m,
        push_height_m: b.push_height_m,
        pad_radius_m: setup.robot.end_effector().pad_radius_m,
        goal_m: task.goal_m,
        goal_yaw_rad: task.goal_yaw_deg.map(f64::to_radians),
        params: uam_control::PlanarParams::DEFAULT,
    })
}

/// Runs a prepared scenario with any controller behind the [`FlightController`] boundary (a
/// robot that cannot hover at the start pose panics: [`prepare`] and [`check_hover`] refuse it): its
/// position loop every `timing.position_period_s`, its attitude loop every
/// `timing.attitude_period_s`, on measurements only (`examples/plain_pd.rs`). The summary names
/// the controller by [`FlightController::name`].
pub fn run_setup_with(
    setup: &Setup,
    controller: &mut dyn FlightController,
    progress: &mut dyn FnMut(f64),
) -> RunResult {
    let clock = std::time::Instant::now();
    let sc = &setup.scenario;
    let dt = sc.timing.physics_dt_s;
    let robot = &setup.robot;
    let pad_r = robot.end_effector().pad_radius_m;
    let m_c = robot.total_mass_kg();
    // One gravity: the world puts the structure's floor load under the vehicle's.
    let mut plant = World::new(robot.clone(), setup.structure.clone(), setup.contact.clone());
    let (vehicle0, hover_input) = plant
        .vehicle_mut()
        .hover(Vector3::from(sc.p_WB0_m), sc.yaw0_rad, &[0.0; 2])
        .expect("hover was checked by prepare");
    let mut x = plant.initial_state(vehicle0);
    let mut x_next = x;
    let mut input: VehicleInput = hover_input;
    // The servos hold the arm with a gravity offset; the controller's joint references are angles.
    let servo_offset = [hover_input.joint_pos_ref_rad[0], hover_input.joint_pos_ref_rad[1]];

    let mut sensors = SensorSuite::new(&setup.sensors, sc.seed);
    let mut est = AttitudeEstimator::new();
    // What each step computed besides its end state: the body's angular acceleration at its RK4
    // stages (the gyro's interpolation) and the contact at its end state (this step's contact).
    let mut extras = StepExtras::default();
    let mut est_data = Data::new();

    let mut log =
        RunLog { rows: Vec::with_capacity((setup.n_steps / setup.position_steps + 2) as usize) };
    let mut first_contact: Option<f64> = None;
    let (mut sat_timer, mut lost_timer) = (Timer::default(), Timer::default());
    let mut saturation = ThrustSaturation::default();
    let mut outcome = Outcome::Completed;
    let end = &sc.end;
    let progress_every = (setup.n_steps / 100).max(1);
    let mut last_pos_out = None;

    for k in 0..=setup.n_steps {
        let t = k as f64 * dt;
        // 1. Sensors observe the truth.
        // (The true poses are computed only on the steps a motion-capture sample is due.)
        // (Gyro samples due inside a step were taken after it, at their instants.)
        if k == 0 {
            let truth =
                StepTruth { world: &plant, x0: &x, x1: &x, extras: &extras, t_s: t, h_s: 0.0 };
            sensors.observe(&truth, |s| feed(&mut est, s));
        }
        if let Some(m) = sensors.mocap_vehicle(t) {
            est.set_mocap(mocap_sample(&m));
        }
        let contact = extras.end_contact.take().unwrap_or_else(|| plant.contact_at(&x));
        if contact.active && first_contact.is_none() {
            first_contact = Some(t);
        }

        // 2. Position loop (and the log).
        if k % setup.position_steps == 0 {
            if let (Some(mv), Some(att)) = (est.mocap(), est.attitude()) {
                let att = unit_quaternion(&att);
                let joints = sensors.joint_angles_rad(&x.vehicle);
                let (p_c, p_e) = com_and_pad_W(
                    &setup.nominal_robot,
                    &mut est_data,
                    &mv.p_W_m.into(),
                    &att,
                    &joints,
                );
                let surface = sensors.mocap_structure(t).map(|ms| {
                    let s_meas = setup.structure.state_from_pose(&ms.p_W, &ms.q_WB);
                    if sc.task.is_some() {
                        controller.set_structure_pose(s_meas.q);
                    }
                    let (p_s, yaw_s) = surface_target(&setup.structure, &s_meas, pad_r);
                    SurfaceMeasurement { p_WS: p_s.into(), yaw_s_rad: yaw_s }
                });
                let out = controller.position_tick(&PositionMeasurement {
                    t_s: t,
                    p_WC: p_c.into(),
                    p_WE: p_e.into(),
                    euler_rad: euler_zyx(&att),
                    surface,
                });
                saturation.position_tick(out.internals.thrust_limited);
                last_pos_out = Some(out);
            }
            // Loss of control after first contact (truth): heading, pad far from face/reference.
            if let (Some(out), Some(_)) = (&last_pos_out, first_contact) {
                let yaw = euler_zyx(&x.vehicle.attitude())[2];
                let err =
                    uam_control::math::wrap_angle(yaw - out.attitude_ref_rad[2]).abs().to_degrees();
                if err > end.max_heading_error_deg {
                    outcome = Outcome::HeadingLost {
                        t_s: t,
                        heading_error_deg: err,
                        limit_deg: end.max_heading_error_deg,
                    };
                }
                let pad = plant.vehicle_mut().end_effector(&x.vehicle).p_WE;
                let face =
                    setup.structure.face_toward(&x.structure, &pad).signed_distance_m(&pad).abs();
                let r = out.internals.p_WE_ref;
                let to_ref = (pad - Vector3::new(r[0], r[1], r[2])).norm();
                let d = face.max(to_ref);
                if d > end.max_pad_distance_m && outcome.is_completed() {
                    outcome = Outcome::LeftSurface {
                        t_s: t,
                        distance_m: d,
                        limit_m: end.max_pad_distance_m,
                    };
                }
            }
            // Rows start with the controller's first tick (the first motion-capture delivery).
            if let Some(out) = &last_pos_out {
                let mut row = log_row(setup, &mut plant, &x, t, &contact, first_contact, out, m_c);
                let att = controller.last_attitude_output().internals;
                row.alloc_saturated = u8::from(att.allocation_saturated);
                row.yaw_torque_kept = att.yaw_scale;
                log.rows.push(row);
            }
            if !outcome.is_completed() {
                break;
            }
        }

        // 3. Attitude loop.
        if k % setup.attitude_steps == 0
            && last_pos_out.is_some()
            && let (Some(att), Some(g)) = (est.attitude(), est.gyro())
        {
            let joints = sensors.joint_angles_rad(&x.vehicle);
            let out = controller.attitude_tick(&AttitudeMeasurement {
                euler_rad: euler_zyx(&unit_quaternion(&att)),
                omega_B_rad_s: g.omega_B_rad_s,
                joint_rad: joints,
            });
            input.rotor_thrust_cmd_n[..4].copy_from_slice(&out.rotor_thrust_n);
            for j in 0..2 {
                input.joint_pos_ref_rad[j] = out.joint_ref_rad[j] + servo_offset[j];
            }
            saturation.attitude_tick(
                out.internals.achieved_thrust_n,
                controller.last_position_output().thrust_n,
            );
        }
        if k == setup.n_steps {
            break;
        }
        if k % progress_every == 0 {
            progress(k as f64 / setup.n_steps as f64);
        }

        // 4. Plant step.
        match plant.step_from_into_with_rates(&x, &contact, &input, dt, &mut x_next, &mut extras) {
            Ok(()) if x_next.is_finite() => std::mem::swap(&mut x, &mut x_next),
            _ => {
                outcome = Outcome::NonFinite { t_s: t, what: "plant state".into() };
                break;
            }
        }

        // 5. End conditions (at t + dt).
        let t1 = t + dt;
        // (x holds the step's end state, x_next its start.)
        let truth =
            StepTruth { world: &plant, x0: &x_next, x1: &x, extras: &extras, t_s: t, h_s: dt };
        sensors.observe(&truth, |s| feed(&mut est, s));
        if let Some(tilt) = tilt_exceeded_deg(r22(&x.vehicle.attitude()), end.max_tilt_deg) {
            outcome =
                Outcome::TiltExceeded { t_s: t1, tilt_deg: tilt, limit_deg: end.max_tilt_deg };
            break;
        }
        if x.vehicle.q[2] < end.min_altitude_m {
            outcome = Outcome::FloorCrash { t_s: t1, z_m: x.vehicle.q[2] };
            break;
        }
        let sat_s = sat_timer.update(saturation.active(), t1);
        if sat_s > end.max_thrust_saturated_s {
            outcome = Outcome::ThrustSaturated { t_s: t1, duration_s: sat_s };
            break;
        }
        if end.lost_contact_fails && first_contact.is_some() {
            let lost_s = lost_timer.update(!contact.active, t1);
            if lost_s > end.max_lost_contact_s {
                outcome = Outcome::LostContact { t_s: t1, duration_s: lost_s };
                break;
            }
        }
    }
    progress(1.0);
    let meta = RunMeta {
        scenario: sc.name.clone(),
        structure: sc.structure.kind().to_string(),
        motion: setup.structure.motion(),
        controller: controller.name().to_string(),
        seed: sc.seed,
        has_horizontal_dob: controller
            .name()
            .parse::<uam_control::Variant>()
            .is_ok_and(|v| v.has_horizontal_dob()),
        vehicle_mass_kg: m_c,
    };
    let mut summary = summarize(&log, &meta, &outcome, clock.elapsed().as_secs_f64());
    if let Some(task) = &sc.task {
        summary.goal = Some(crate::metrics::goal_summary(
            &log,
            task.goal_m,
            task.goal_yaw_deg.map(f64::to_radians),
            (task.tolerance_m, task.yaw_tolerance_deg.to_radians()),
            controller.contact_switches(),
            &summary,
        ));
    }
    RunResult { log, outcome, summary }
}

/// A sample the sensors handed out, to the flight software's estimator (as its own sample type,
/// [`crate::estimator`]); a sensor the controller does not read is ignored.
fn feed(est: &mut AttitudeEstimator, s: Sample) {
    if let Sample::Gyro(g) = s {
        est.add_gyro(gyro_sample(&g));
    }
}

/// One log row: the truth at `t` beside what the controller computed on this tick.
fn log_row(
    setup: &Setup,
    plant: &mut World,
    x: &WorldState,
    t: f64,
    contact: &uam_sim::contact::ContactResult,
    first_contact: Option<f64>,
    o: &uam_control::PositionOutput,
    m_c: f64,
) -> LogRow {
    let it = &o.internals;
    LogRow {
        pe_ref_x_m: it.p_WE_ref[0],
        pe_ref_y_m: it.p_WE_ref[1],
        pe_ref_z_m: it.p_WE_ref[2],
        roll_ref_rad: o.attitude_ref_rad[0],
        pitch_ref_rad: o.attitude_ref_rad[1],
        yaw_ref_rad: o.attitude_ref_rad[2],
        theta1_ref_rad: o.joint_ref_rad[0],
        theta2_ref_rad: o.joint_ref_rad[1],
        thrust_n: o.thrust_n,
        delta_m: it.delta_m,
        d_u_hat_x_m_s2: it.d_u_hat_m_s2[0],
        d_u_hat_y_m_s2: it.d_u_hat_m_s2[1],
        ref_phase: it.phase.as_index(),
        forward_deferred: u8::from(it.forward_deferred),
        envelope: it.envelope.as_index(),
        ..truth_row(plant, &setup.structure, x, t, contact, first_contact.is_some(), m_c)
    }
}

/// The truth columns of a log row at `t` (pose, arm, contact force, the structure's pose and
/// speed, `d_u_true = f / m_c`); the controller's columns at their defaults. Used by the runner and
/// by `uam sitl` (both backends), so the columns mean the same in every log.
pub fn truth_row(
    plant: &mut World,
    structure: &StructureParams,
    x: &WorldState,
    t_s: f64,
    contact: &uam_sim::contact::ContactResult,
    pushing: bool,
    mass_kg: f64,
) -> LogRow {
    let v: &VehicleState = &x.vehicle;
    let e = euler_zyx(&v.attitude());
    let pad = plant.vehicle_mut().end_effector(v).p_WE;
    let p_c = plant.com_W(x);
    let target = structure.push_target_W(&x.structure);
    let (p_S, q_S) = structure.pose_W(&x.structure);
    let speed = structure.point_velocity(&x.structure, &target).norm();
    let f = contact.force_on_pad_W;
    LogRow {
        t_s,
        phase: if pushing { PHASE_PUSH } else { PHASE_APPROACH },
        pe_x_m: pad.x,
        pe_y_m: pad.y,
        pe_z_m: pad.z,
        ps_x_m: target.x,
        ps_y_m: target.y,
        pc_x_m: p_c.x,
        pc_y_m: p_c.y,
        roll_rad: e[0],
        pitch_rad: e[1],
        yaw_rad: e[2],
        tilt_rad: tilt_of(e[0], e[1]),
        theta1_rad: v.q[7],
        theta2_rad: v.q[8],
        contact_force_n: f.norm(),
        f_contact_x_n: f.x,
        f_contact_y_n: f.y,
        f_contact_z_n: f.z,
        structure_x_m: p_S.x,
        structure_y_m: p_S.y,
        structure_yaw_rad: euler_zyx(&q_S)[2],
        structure_speed_m_s: speed,
        d_u_true_x_m_s2: f.x / mass_kg,
        d_u_true_y_m_s2: f.y / mass_kg,
        in_contact: u8::from(contact.active),
        ..LogRow::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The saturation condition holds at every physics step while the allocation keeps falling short
    /// of the commanded collective, with a 1 ms / 10 ms / 4 ms schedule (before, the
    /// position tick reset the flag on steps without an attitude tick, every 20 ms); it clears at
    /// the first attitude tick that delivers; a clamped command alone also holds it.
    #[test]
    fn thrust_saturation_holds_across_the_two_loop_schedules() {
        let mut s = ThrustSaturation::default();
        let mut timer = Timer::default();
        for k in 0..=1000u64 {
            let t = k as f64 * 0.001;
            if k % 10 == 0 {
                s.position_tick(false);
            }
            if k % 4 == 0 {
                s.attitude_tick(if k < 800 { 30.0 } else { 26.0 }, 26.0);
            }
            let held = timer.update(s.active(), t + 0.001);
            if k < 800 {
                assert!(s.active(), "step {k}");
                assert!((held - t).abs() < 1e-12, "step {k}: held {held}");
            } else {
                assert!(!s.active() && held == 0.0, "step {k}");
            }
        }
        s.position_tick(true);
        assert!(s.active());
        s.position_tick(false);
        s.attitude_tick(26.0 * (1.0 + 1e-12), 26.0);
        assert!(!s.active(), "rounding in the allocation's wrench is not saturation");
    }

    /// `r22` is the rotation matrix's entry, bit for bit, over many attitudes.
    #[test]
    fn r22_equals_the_rotation_matrix_entry() {
        for k in 0..500 {
            let a = k as f64;
            let q = nalgebra::UnitQuaternion::from_euler_angles(
                0.013 * a - 3.0,
                (0.7 * a).sin() * 1.5,
                0.031 * a,
            );
            assert_eq!(r22(&q).to_bits(), q.to_rotation_matrix()[(2, 2)].to_bits(), "{q:?}");
        }
    }

    /// The paper's five scenarios keep the shared calibration: no `[structure.physics]` or
    /// `[contact]` in their files, and the structure and contact law they run are the simulator's
    /// defaults with only the scenario's geometry and mass.
    #[test]
    fn paper_scenarios_keep_the_shared_calibration() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        for name in ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"] {
            let s = Scenario::from_file(&dir.join(format!("{name}.toml"))).unwrap();
            assert!(s.contact.is_empty(), "{name}");
            let setup = prepare(&s).unwrap();
            assert_eq!(setup.contact, ContactParams::default(), "{name}");
            use uam_sim::structures::{CartParams, DoorParams, WallParams};
            // (A kind added later is none of the paper's: the last arm keeps this test compiling.)
            #[allow(unreachable_patterns)]
            let expect = match &s.structure {
                StructureSpec::Wall(w) => {
                    assert!(w.physics.is_none());
                    StructureParams::Wall(WallParams { center_m: w.center_m, ..Default::default() })
                }
                StructureSpec::Cart(c) => {
                    assert!(c.physics.is_none());
                    StructureParams::Cart(CartParams {
                        mass_kg: c.mass_kg,
                        position_m: c.position_m,
                        ..Default::default()
                    })
                }
                StructureSpec::Door(d) => {
                    assert!(d.physics.is_none());
                    StructureParams::Door(DoorParams {
                        lever_arm_m: d.lever_arm_m,
                        hinge_m: d.hinge_m,
                        ..Default::default()
                    })
                }
                _ => unreachable!("{name}: the paper's structures are a wall, carts and doors"),
            };
            assert_eq!(setup.structure, expect, "{name}");
        }
    }

    /// One gravity: the controller's nominal `g`, the structures' and the vehicle's are the model's.
    #[test]
    fn one_gravity_everywhere() {
        let g = uam_model::GRAVITY_M_S2.to_bits();
        assert_eq!(uam_control::math::GRAVITY_M_S2.to_bits(), g);
        assert_eq!(uam_sim::structures::GRAVITY_M_S2.to_bits(), g);
        let robot = RobotParams::from_file(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/s500-2dof.toml"),
        )
        .unwrap();
        assert_eq!(VehiclePlant::new(robot).gravity_m_s2().to_bits(), g);
    }
}
