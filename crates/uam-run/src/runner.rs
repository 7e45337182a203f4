//! Preparing a scenario ([`prepare`]) and `uam run`'s loop ([`run_setup_with`]): the stepping core
//! ([`crate::sim::Sim`], shared with `uam sitl`) driven step by step with the scenario's controller.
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
use crate::estimator::{euler_zyx_cos_pitch, yaw_zyx};
use crate::log::{LogRow, PHASE_APPROACH, PHASE_PUSH, RunLog};
use crate::metrics::{Summary, tilt_of_cos_pitch};
use crate::outcome::Outcome;
use crate::scenario::{Scenario, StructureSpec, merge_overrides, period_steps};
use crate::sim::{Sim, Start, Status};
use nalgebra::Vector3;
use uam_control::{
    Controller, ControllerParams, FlightController, RotorNominal, StructureKind, VehicleNominal,
};
use uam_model::RobotParams;
use uam_sim::contact::ContactParams;
use uam_sim::sensors::SensorParams;
use uam_sim::structures::{SectionError, StructureParams};
use uam_sim::vehicle::{VehiclePlant, VehicleState};
use uam_sim::world::{World, WorldState};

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
    let controller = match nominal.map(|n| ControllerParams::new(config, n, s.controller)) {
        Some(Ok(p)) => Some(p),
        // The nominal model is the robot file's (`nominal_vehicle`): name that file and its field,
        // not a `controller_config` section the scenario never wrote.
        Some(Err(e)) if e.path().to_string().starts_with("nominal.") => {
            return Err(LoadError::one(
                &s.robot_path,
                FieldError::new(
                    e.path().to_string().trim_start_matches("nominal.").to_string(),
                    format!(
                        "got {}, which the controller's model of this robot cannot take",
                        e.value
                    ),
                    e.requirement,
                ),
            ));
        }
        Some(Err(e)) => {
            errs.push(FieldError::new(
                format!("controller_config.{}", e.path()),
                format!("got {}", e.value),
                e.requirement,
            ));
            None
        }
        None => None,
    };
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
/// variant, [`uam_control::Controller`]), or with its registered custom controller
/// ([`Scenario::custom_controller`], built from the setup).
pub fn run_setup(setup: &Setup, progress: &mut dyn FnMut(f64)) -> RunResult {
    if let Some(c) = &setup.scenario.custom_controller {
        let mut controller = c.build(setup);
        return run_setup_with(setup, controller.as_mut(), progress);
    }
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
/// `timing.attitude_period_s`, on measurements only (`examples/own-controller`). The summary names
/// the controller by [`FlightController::name`].
pub fn run_setup_with(
    setup: &Setup,
    controller: &mut dyn FlightController,
    progress: &mut dyn FnMut(f64),
) -> RunResult {
    let clock = std::time::Instant::now();
    let mut sim = Sim::new(setup, Start::Hovering);
    let progress_every = (setup.n_steps / 100).max(1);
    loop {
        let k = sim.k();
        // (The progress is reported before the plant step, as the step's time.)
        if k < setup.n_steps && k.is_multiple_of(progress_every) {
            progress(k as f64 / setup.n_steps as f64);
        }
        if sim.step(controller) == Status::Ended {
            break;
        }
    }
    progress(1.0);
    let has_horizontal_dob =
        controller.name().parse::<uam_control::Variant>().is_ok_and(|v| v.has_horizontal_dob());
    let mut result =
        sim.into_result(controller.name(), has_horizontal_dob, clock.elapsed().as_secs_f64());
    if let Some(task) = &setup.scenario.task {
        result.summary.goal = Some(crate::metrics::goal_summary(
            &result.log,
            task.goal_m,
            task.goal_yaw_deg.map(f64::to_radians),
            (task.tolerance_m, task.yaw_tolerance_deg.to_radians()),
            controller.contact_switches(),
            &result.summary,
        ));
    }
    result
}

/// One log row: the truth at `t` beside what the controller computed on this tick.
pub(crate) fn log_row(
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
    // (The conversion's own cosine of the pitch is `e[1].cos()`: the tilt is `tilt_of` bit for bit.)
    let (e, cos_pitch) = euler_zyx_cos_pitch(&v.attitude());
    // (The pad centre from the link poses alone: the end-effector state's position, bit for bit.)
    let pad = plant.vehicle_mut().pad_position_W(v);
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
        tilt_rad: tilt_of_cos_pitch(e[0], cos_pitch),
        theta1_rad: v.q[7],
        theta2_rad: v.q[8],
        contact_force_n: f.norm(),
        f_contact_x_n: f.x,
        f_contact_y_n: f.y,
        f_contact_z_n: f.z,
        structure_x_m: p_S.x,
        structure_y_m: p_S.y,
        structure_yaw_rad: yaw_zyx(&q_S),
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
    use crate::sim::{ThrustSaturation, Timer, r22};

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
