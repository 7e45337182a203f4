//! `uam sitl SCENARIO --px4 tcpin:HOST:PORT`: the project's world as PX4 SITL's external
//! simulator (docs/PX4_SITL.md), in the role Gazebo or jMAVSim play for PX4's `simulator_mavlink`.
//!
//! Protocol (PX4's `SimulatorMavlink.cpp`): PX4 connects as a TCP client (port 4560 by default) and
//! sends HEARTBEAT, a COMMAND_LONG SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION, then
//! HIL_ACTUATOR_CONTROLS each time its mixer runs (controls\[16\]: motors in \[0, 1\], other outputs
//! in \[-1, 1\]; all zero while disarmed; `mode` bit 128 armed, `flags` bit 0 lockstep). The
//! simulator sends HIL_SENSOR (`time_usec` sets PX4's clock), HIL_GPS and HIL_STATE_QUATERNION.
//!
//! Lockstep (as Gazebo's `mavlink_interface`): until the first HIL_ACTUATOR_CONTROLS arrives the
//! simulator steps in real time, sending sensors; from then on (if PX4 set the lockstep flag) every
//! step waits for PX4's answer to its sensors (the HIL_ACTUATOR_CONTROLS stamped with the step's
//! time; surplus and late frames are dropped, a lost one times out after 0.5 s and the step goes
//! ahead on the held controls; 20 unanswered steps in a row end the run: `uam_flight::lockstep`),
//! applies it (zero-order hold), advances the physics by one interface step (`step_s`, 4 ms by
//! default: `step_s / physics_dt_s` RK4 steps of the scenario's plant) and sends the sensors at
//! the new time; `sitl.json` counts the frames. Without the lockstep flag the
//! simulator keeps real time and holds the latest controls.
//!
//! The world is `uam run`'s (the scenario's structure, contact law and robot) with the floor of
//! `uam_sim::ground` on: the vehicle starts disarmed, at rest on its landing gear below the
//! scenario's initial position, the arm at zero. On SIGINT, SIGTERM, PX4's disconnection or
//! `--duration-s`, `log.csv`, `summary.json` (and the figures, as `uam run`) plus `sitl.json` (step
//! counts and timing) go into `--out`.

// Frame-annotated names (p_WB, R_WB, w_B) follow the project's convention.
#![allow(non_snake_case)]

use crate::error::{CliError, io_error};
use crate::output::write_run;
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA, HilSensorUpdatedFlags, MavCmd, MavMessage, MavModeFlag,
};
use mavlink::{MavConnection, MavHeader};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::io::ErrorKind;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use uam_flight::lockstep::{Frame, Lockstep, LockstepCounters, Next};
use uam_mavlink::frames;
use uam_model::MAX_ROTORS;
use uam_run::log::{LogRow, RunLog};
use uam_run::metrics::{RunMeta, summarize};
use uam_run::outcome::Outcome;
use uam_run::runner::{RunResult, prepare, truth_row};
use uam_run::scenario::period_steps;
use uam_sim::nav_sensors::{NavSensorParams, NavSensors, NavTruth};
use uam_sim::vehicle::{VehicleInput, VehicleState};
use uam_sim::world::{World, WorldState};

/// PX4's default simulator port.
pub const DEFAULT_PORT: u16 = 4560;

/// The `--px4` options of `uam sitl` (beside `--mavlink`; `--duration-s` and `--out` are shared).
#[derive(Debug, Clone, clap::Args)]
pub struct Px4Options {
    /// Serve PX4 SITL's simulator interface: `tcpin:HOST:PORT` (PORT defaults to 4560); PX4
    /// connects as the TCP client.
    #[arg(long, value_name = "tcpin:HOST:PORT")]
    pub px4: Option<String>,
    /// Interface step in seconds: one HIL_SENSOR and one physics advance per HIL_ACTUATOR_CONTROLS
    /// (PX4's IMU_INTEG_RATE 250 Hz is 0.004 s); a multiple of the scenario's physics step.
    #[arg(long, default_value_t = 0.004)]
    pub step_s: f64,
    /// TOML file of the PX4 interface's parameters (tables actuators, sensors.*; docs/PX4_SITL.md).
    #[arg(long)]
    pub px4_params: Option<PathBuf>,
}

/// Where to listen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Host or address to bind.
    pub host: String,
    /// TCP port.
    pub port: u16,
}

/// Parses `tcpin:HOST:PORT` or `tcpin:HOST` (port 4560).
pub fn parse_endpoint(s: &str) -> Result<Endpoint, String> {
    let bad = |why: &str| {
        format!("--px4: `{s}`: {why} (allowed: tcpin:HOST:PORT, e.g. tcpin:0.0.0.0:4560)")
    };
    let rest = s.strip_prefix("tcpin:").ok_or_else(|| bad("PX4 connects as a TCP client"))?;
    let (host, port) = match rest.rsplit_once(':') {
        Some((h, p)) => (h, p.parse::<u16>().map_err(|_| bad("the port is not in 1-65535"))?),
        None => (rest, DEFAULT_PORT),
    };
    if host.is_empty() {
        return Err(bad("no host"));
    }
    if port == 0 {
        return Err(bad("the port is not in 1-65535"));
    }
    Ok(Endpoint { host: host.to_string(), port })
}

/// How PX4's outputs drive the robot (read-only, validated by [`ActuatorMap::new`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorParams {
    /// PX4 output (1-based: PWM_MAIN_FUNCn) of PX4 motors 1-4 (quad-X: front-right, rear-left,
    /// front-left, rear-right).
    pub motor_outputs: [u8; 4],
    /// PX4 outputs (1-based) of the arm's two servos (joint 1, joint 2).
    pub servo_outputs: [u8; 2],
    /// Joint angle at output -1 \[deg\], per servo.
    pub servo_min_deg: [f64; 2],
    /// Joint angle at output +1 \[deg\], per servo.
    pub servo_max_deg: [f64; 2],
    /// PX4's THR_MDL_FAC: thrust = T_min + (T_max - T_min) ((1 - f) u + f u^2) for a motor output
    /// `u` in \[0, 1\] (0: thrust linear in the output; set the airframe's THR_MDL_FAC alike).
    pub thrust_model_factor: f64,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self {
            motor_outputs: [1, 2, 3, 4],
            servo_outputs: [5, 6],
            servo_min_deg: [-90.0, -90.0],
            servo_max_deg: [90.0, 90.0],
            thrust_model_factor: 0.0,
        }
    }
}

/// The PX4 interface's parameters (the `--px4-params` file; every table optional).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Px4Params {
    /// Output mapping.
    pub actuators: ActuatorParams,
    /// Navigation sensors and the home.
    pub sensors: NavSensorParams,
}

/// PX4's outputs mapped onto the robot's rotors and servos.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorMap {
    /// `controls` index of each robot rotor.
    rotor_output: [usize; 4],
    /// Thrust range of each robot rotor \[N\].
    thrust_range_n: [(f64, f64); 4],
    /// `controls` index of each servo.
    servo_output: [usize; 2],
    /// Joint angle at output 0 and per unit output \[rad\].
    servo_center_rad: [f64; 2],
    servo_half_rad: [f64; 2],
    factor: f64,
}

/// PX4's quad-X motor (1-4) of a rotor at FLU position `(x, y)`:
/// 1 front-right ccw, 2 rear-left ccw, 3 front-left cw, 4 rear-right cw.
fn px4_motor_of(x: f64, y: f64) -> Option<usize> {
    match (x > 0.0, y > 0.0) {
        (true, false) => Some(1),
        (false, true) => Some(2),
        (true, true) => Some(3),
        (false, false) => Some(4),
    }
    .filter(|_| x != 0.0 && y != 0.0)
}

impl ActuatorMap {
    /// The mapping for `robot` (exactly four rotors in quad-X with PX4's spin directions, two
    /// joints); errors name the field.
    pub fn new(robot: &uam_model::RobotParams, p: &ActuatorParams) -> Result<Self, String> {
        let rotors = robot.rotors();
        if rotors.len() != 4 || robot.n_joints() != 2 {
            return Err(format!(
                "robot: {} rotors, {} joints (allowed: a quad-X with a 2-joint arm)",
                rotors.len(),
                robot.n_joints()
            ));
        }
        let mut rotor_output = [0; 4];
        let mut seen = [false; 5];
        let mut thrust_range_n = [(0.0, 0.0); 4];
        for (i, r) in rotors.iter().enumerate() {
            let m = px4_motor_of(r.position_B_m.x, r.position_B_m.y).ok_or_else(|| {
                format!("robot: rotors[{i}]: on an axis (allowed: quad-X, one rotor per quadrant)")
            })?;
            // PX4: motors 1 and 2 spin counter-clockwise (seen from above), 3 and 4 clockwise.
            let ccw = r.spin.drag_sign() < 0.0;
            if ccw != (m <= 2) || seen[m] {
                return Err(format!(
                    "robot: rotors[{i}]: PX4 motor {m} must spin {} and appear once",
                    if m <= 2 { "ccw" } else { "cw" }
                ));
            }
            seen[m] = true;
            let out = p.motor_outputs[m - 1];
            if !(1..=16).contains(&out) {
                return Err(format!("actuators.motor_outputs[{}] = {out} (allowed: 1-16)", m - 1));
            }
            rotor_output[i] = usize::from(out) - 1;
            thrust_range_n[i] = (r.thrust_min_n, r.thrust_max_n);
        }
        let mut servo_output = [0; 2];
        let mut servo_center_rad = [0.0; 2];
        let mut servo_half_rad = [0.0; 2];
        for j in 0..2 {
            let out = p.servo_outputs[j];
            if !(1..=16).contains(&out) || p.motor_outputs.contains(&out) {
                return Err(format!(
                    "actuators.servo_outputs[{j}] = {out} (allowed: 1-16, not a motor's output)"
                ));
            }
            servo_output[j] = usize::from(out) - 1;
            let (lo, hi) = (p.servo_min_deg[j], p.servo_max_deg[j]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi && lo >= -180.0 && hi <= 180.0) {
                return Err(format!(
                    "actuators.servo_min_deg/servo_max_deg[{j}] = {lo}/{hi} (allowed: \
                     -180 <= min < max <= 180)"
                ));
            }
            servo_center_rad[j] = (0.5 * (lo + hi)).to_radians();
            servo_half_rad[j] = (0.5 * (hi - lo)).to_radians();
        }
        if servo_output[0] == servo_output[1] {
            return Err("actuators.servo_outputs: the two servos share an output".into());
        }
        let f = p.thrust_model_factor;
        if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
            return Err(format!("actuators.thrust_model_factor = {f} (allowed: 0-1)"));
        }
        Ok(Self {
            rotor_output,
            thrust_range_n,
            servo_output,
            servo_center_rad,
            servo_half_rad,
            factor: f,
        })
    }

    /// The thrust command \[N\] of a rotor for a motor output (clamped to \[0, 1\]; NaN is 0).
    pub fn thrust_n(&self, rotor: usize, u: f32) -> f64 {
        let u = if u.is_nan() { 0.0 } else { f64::from(u).clamp(0.0, 1.0) };
        let (lo, hi) = self.thrust_range_n[rotor];
        lo + (hi - lo) * ((1.0 - self.factor) * u + self.factor * u * u)
    }

    /// The joint reference \[rad\] of a servo for an output (clamped to \[-1, 1\]; NaN is 0).
    pub fn joint_ref_rad(&self, servo: usize, u: f32) -> f64 {
        let u = if u.is_nan() { 0.0 } else { f64::from(u).clamp(-1.0, 1.0) };
        self.servo_center_rad[servo] + self.servo_half_rad[servo] * u
    }

    /// The plant input for one HIL_ACTUATOR_CONTROLS (motors stopped, zero thrust, while
    /// disarmed; armed, output 0 is the rotor's minimum thrust).
    pub fn input(&self, controls: &[f32; 16], armed: bool) -> VehicleInput {
        let mut u = VehicleInput::default();
        for i in 0..4 {
            u.rotor_thrust_cmd_n[i] =
                if armed { self.thrust_n(i, controls[self.rotor_output[i]]) } else { 0.0 };
        }
        for j in 0..2 {
            u.joint_pos_ref_rad[j] = self.joint_ref_rad(j, controls[self.servo_output[j]]);
        }
        u
    }
}

/// PX4's attitude `q_NED_FRD` of `R_WB` (body FLU to world ENU), through `uam_mavlink::frames`.
pub fn attitude_ned_frd(R_WB: &Rotation3<f64>) -> UnitQuaternion<f64> {
    frames::attitude_enu_flu_to_ned_frd(&UnitQuaternion::from_rotation_matrix(R_WB))
}

/// The truth the sensors see: base pose, velocity, classical acceleration (from the state
/// derivative `d`: `a_B = dv_lin + w_B x v_B`, rotated into W) and body rate.
pub fn nav_truth(x: &VehicleState, dv: &uam_model::VelocityVector) -> NavTruth {
    let R_WB = x.attitude().to_rotation_matrix();
    let v_B = Vector3::new(x.v[0], x.v[1], x.v[2]);
    let w_B = Vector3::new(x.v[3], x.v[4], x.v[5]);
    let a_B = Vector3::new(dv[0], dv[1], dv[2]) + w_B.cross(&v_B);
    NavTruth { p_W: x.position_W(), v_W: R_WB * v_B, a_W: R_WB * a_B, R_WB, w_B }
}

/// The vehicle at rest on its landing gear below `(x, y)`, level at `yaw_rad`, the arm at zero,
/// rotors stopped: settled by `settle_s` of physics with the motors off.
pub fn on_the_floor(
    plant: &mut World,
    structure: uam_sim::structures::StructureState,
    p_xy: [f64; 2],
    yaw_rad: f64,
    dt_s: f64,
) -> Result<WorldState, String> {
    let ground = plant.ground().cloned().ok_or("the plant has no floor")?;
    let (mut v, _) = plant
        .vehicle_mut()
        .hover(Vector3::new(p_xy[0], p_xy[1], ground.touchdown_height_m()), yaw_rad, &[0.0; 2])
        .map_err(|e| format!("robot: cannot place the vehicle: {e}"))?;
    v.rotor_speed_rad_s = [0.0; MAX_ROTORS];
    let mut x = WorldState { vehicle: v, structure };
    let u = VehicleInput::default();
    // The gear settles into the floor (about 1 mm) and the servos take the arm's weight.
    for _ in 0..(0.5 / dt_s).round() as usize {
        x = plant.step(&x, &u, dt_s).map_err(|e| format!("settling on the floor: {e}"))?;
    }
    Ok(x)
}

fn mav_err(e: impl std::fmt::Display) -> CliError {
    CliError::RunFailed(format!("PX4 link: {e}"))
}

/// Step timing statistics (wall clock, this process only: sensors + physics, not PX4's share).
#[derive(Debug, Clone, Default, serde::Serialize)]
struct StepStats {
    steps: u64,
    lockstep_steps: u64,
    first_actuator_step: Option<u64>,
    lockstep_flag: Option<bool>,
    actuator_messages: u64,
    step_s: f64,
    physics_substeps: u64,
    compute_mean_us: f64,
    compute_max_us: f64,
    wait_mean_us: f64,
    sim_time_s: f64,
    wall_time_s: f64,
    end: String,
    /// The lockstep's counters (frames applied, stale, replaced; steps timed out).
    lockstep: LockstepCounters,
}

/// How long a lockstep step waits for PX4's answer before it goes ahead on the held controls \[s\].
const LOCKSTEP_TIMEOUT_S: f64 = 0.5;
/// Unanswered lockstep steps in a row after which PX4 is taken to have stopped.
const LOCKSTEP_MAX_TIMEOUTS: u32 = 20;

/// Runs the PX4 simulator interface for a scenario.
pub fn run(
    scenario_path: &Path,
    out: Option<&Path>,
    duration_s: Option<f64>,
    o: &Px4Options,
    endpoint: &str,
) -> Result<(), CliError> {
    let ep = parse_endpoint(endpoint).map_err(CliError::BadInput)?;
    let scenario = uam_run::Scenario::from_file(scenario_path)?;
    if duration_s.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
        return Err(CliError::BadInput(
            "--duration-s: allowed: a positive number of seconds".into(),
        ));
    }
    let setup = prepare(&scenario)?;
    let params: Px4Params = match &o.px4_params {
        None => Px4Params::default(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| io_error(p, e))?;
            toml::from_str(&text)
                .map_err(|e| CliError::BadInput(format!("{}: {}", p.display(), e)))?
        }
    };
    let pfile = o.px4_params.as_deref().unwrap_or(Path::new("--px4-params"));
    params
        .sensors
        .validate()
        .map_err(|e| CliError::BadInput(format!("{}: sensors.{e}", pfile.display())))?;
    let map = ActuatorMap::new(&setup.robot, &params.actuators)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", pfile.display())))?;
    let dt = scenario.timing.physics_dt_s;
    let n_sub = period_steps(o.step_s, dt).ok_or_else(|| {
        CliError::BadInput(format!(
            "--step-s {}: not a multiple of the scenario's physics step {dt} s",
            o.step_s
        ))
    })?;
    if o.step_s.is_nan() || o.step_s > 0.02 {
        return Err(CliError::BadInput(format!(
            "--step-s {}: allowed a multiple of {dt} s up to 0.02 s",
            o.step_s
        )));
    }
    let out =
        out.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // SIGINT and SIGTERM (ctrlc's `termination` feature); fails only if a handler is set.
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .map_err(|e| CliError::RunFailed(format!("cannot handle SIGINT/SIGTERM: {e}")))?;
    }
    let addr = format!("{}:{}", ep.host, ep.port);
    let listener = TcpListener::bind(&addr).map_err(|e| mav_err(format!("bind {addr}: {e}")))?;
    listener.set_nonblocking(true).map_err(mav_err)?;
    eprintln!("uam sitl: waiting for PX4 on tcpin:{addr}");
    let wait0 = Instant::now();
    let stream = loop {
        let timed_out = duration_s.is_some_and(|d| wait0.elapsed().as_secs_f64() >= d);
        if stop.load(Ordering::Relaxed) || timed_out {
            let why = if timed_out { "no PX4 within --duration-s" } else { "signal" };
            eprintln!("uam sitl: stopped before PX4 connected ({why})");
            std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
            let path = out.join("sitl.json");
            let stats = StepStats {
                end: format!("stopped before PX4 connected: {why}"),
                ..StepStats::default()
            };
            let json = serde_json::to_string_pretty(&stats).map_err(|e| io_error(&path, e))?;
            std::fs::write(&path, json + "\n").map_err(|e| io_error(&path, e))?;
            return Ok(());
        }
        match listener.accept() {
            Ok((s, peer)) => {
                eprintln!("uam sitl: PX4 connected from {peer}");
                break s;
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(20))
            }
            Err(e) => return Err(mav_err(e)),
        }
    };
    let conn = connect(stream)?;
    let result = serve(&setup, &params, &map, duration_s, n_sub, &*conn, &stop);
    let (run, stats) = result?;
    write_run(&out, &run)?;
    let path = out.join("sitl.json");
    let json = serde_json::to_string_pretty(&stats).map_err(|e| io_error(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| io_error(&path, e))?;
    println!(
        "{}: PX4 SITL ended ({}) after {} steps ({:.3} s simulated, {} in lockstep), physics + \
         sensors {:.1} us per step; wrote {}",
        scenario.name,
        stats.end,
        stats.steps,
        stats.sim_time_s,
        stats.lockstep_steps,
        stats.compute_mean_us,
        out.display()
    );
    Ok(())
}

/// A MAVLink 2 connection over an accepted socket, with a short read timeout so the loop can
/// notice signals.
fn connect(
    stream: TcpStream,
) -> Result<Box<dyn MavConnection<MavMessage> + Sync + Send>, CliError> {
    stream.set_nodelay(true).map_err(mav_err)?;
    stream.set_nonblocking(false).map_err(mav_err)?;
    stream.set_read_timeout(Some(Duration::from_millis(20))).map_err(mav_err)?;
    let cfg = mavlink::TcpConfig::from_stream(stream).map_err(mav_err)?;
    let mut conn = mavlink::Connectable::connect::<MavMessage>(&cfg).map_err(mav_err)?;
    conn.set_protocol_version(mavlink::MavlinkVersion::V2);
    Ok(Box::new(conn))
}

/// Sends one message (header: system 1, component 51, as a simulator's).
fn send(conn: &dyn MavConnection<MavMessage>, m: &MavMessage) -> Result<(), CliError> {
    let h = MavHeader { system_id: 1, component_id: 51, sequence: 0 };
    conn.send(&h, m).map(|_| ()).map_err(mav_err)
}

/// What one poll of the link gave.
enum Inbound {
    /// Nothing (timeout).
    Nothing,
    /// An actuator message.
    Actuators(Box<HIL_ACTUATOR_CONTROLS_DATA>),
    /// PX4 closed the connection.
    Closed,
}

/// Receives one message; handles SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION.
fn poll(
    conn: &dyn MavConnection<MavMessage>,
    nonblocking: bool,
    state_interval_us: &mut f64,
) -> Result<Inbound, CliError> {
    let r = if nonblocking { conn.try_recv() } else { conn.recv() };
    match r {
        Ok((_, MavMessage::HIL_ACTUATOR_CONTROLS(a))) => Ok(Inbound::Actuators(Box::new(a))),
        Ok((_, MavMessage::COMMAND_LONG(c))) => {
            handle_command(&c, state_interval_us);
            Ok(Inbound::Nothing)
        }
        Ok(_) => Ok(Inbound::Nothing),
        Err(mavlink::error::MessageReadError::Io(e)) => match e.kind() {
            ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted => {
                Ok(Inbound::Nothing)
            }
            ErrorKind::UnexpectedEof | ErrorKind::ConnectionReset | ErrorKind::BrokenPipe => {
                Ok(Inbound::Closed)
            }
            _ => Err(mav_err(e)),
        },
        // A frame that does not parse (bad CRC, unknown message): skip it.
        Err(_) => Ok(Inbound::Nothing),
    }
}

fn handle_command(c: &COMMAND_LONG_DATA, state_interval_us: &mut f64) {
    if c.command == MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL && c.param1 as u32 == 115 {
        // HIL_STATE_QUATERNION (id 115): param2 the interval in us (-1 off, 0 default).
        *state_interval_us = match c.param2 {
            p if p < 0.0 => f64::INFINITY,
            0.0 => 20_000.0,
            p => f64::from(p),
        };
    }
}

/// The serving loop: lockstep steps until a stop condition; returns the run's log and stats.
fn serve(
    setup: &uam_run::runner::Setup,
    params: &Px4Params,
    map: &ActuatorMap,
    duration_s: Option<f64>,
    n_sub: u64,
    conn: &dyn MavConnection<MavMessage>,
    stop: &AtomicBool,
) -> Result<(RunResult, StepStats), CliError> {
    let clock = Instant::now();
    let sc = &setup.scenario;
    let dt = sc.timing.physics_dt_s;
    let step_s = n_sub as f64 * dt;
    let step_us = (step_s * 1e6).round() as u64;
    let mut plant = World::new(setup.robot.clone(), setup.structure.clone(), setup.contact.clone())
        .with_ground(uam_sim::ground::GroundParams::default());
    let mut x = on_the_floor(
        &mut plant,
        setup.structure.initial_state(),
        [sc.p_WB0_m[0], sc.p_WB0_m[1]],
        sc.yaw0_rad,
        dt,
    )
    .map_err(CliError::BadInput)?;
    let g = plant.vehicle().gravity_m_s2();
    let mut sensors = NavSensors::new(&params.sensors, sc.seed, g);
    let mut input = map.input(&[0.0; 16], false);
    let mut stats = StepStats { step_s, physics_substeps: n_sub, ..StepStats::default() };
    let mut state_interval_us = 20_000.0; // until PX4 asks (it asks for 5 ms)
    let mut next_state_us = 0.0;
    let mut lockstep = false;
    let mut ls = Lockstep::new(LOCKSTEP_TIMEOUT_S, LOCKSTEP_MAX_TIMEOUTS);
    let mut log = RunLog::default();
    let log_every = period_steps(sc.timing.position_period_s, step_s).unwrap_or(1).max(1);
    let m_c = setup.robot.total_mass_kg();
    let mut first_contact = None;
    let (mut compute_s, mut wait_s) = (0.0, 0.0);
    let mut outcome = Outcome::Completed;
    let max_steps = duration_s.map(|d| (d / step_s).round() as u64);
    let wall0 = Instant::now();
    let mut k: u64 = 0;
    let end = loop {
        let t = k as f64 * step_s;
        // PX4's clock: one step ahead of zero, so the first sample is not at time 0.
        let t_us = (k + 1) * step_us;
        let c0 = Instant::now();
        // 1. Sensors at t (the derivative under the held input gives the acceleration).
        let d = plant.derivative(&x, &input).map_err(|e| CliError::RunFailed(e.to_string()))?;
        let truth = nav_truth(&x.vehicle, &d.vehicle.dv);
        let msgs =
            sensor_messages(&mut sensors, t, t_us, &truth, &mut next_state_us, state_interval_us);
        let contact = plant.contact_at(&x);
        if contact.active && first_contact.is_none() {
            first_contact = Some(t);
        }
        if k.is_multiple_of(log_every) {
            log.rows.push(log_row(&mut plant, setup, &x, t, &contact, first_contact, &input, m_c));
        }
        compute_s += c0.elapsed().as_secs_f64();
        for m in &msgs {
            send(conn, m)?;
        }
        if stop.load(Ordering::Relaxed) {
            break "signal";
        }
        if max_steps.is_some_and(|n| k >= n) {
            break "duration";
        }
        // 2. Wait for PX4 (lockstep) or keep real time.
        let w0 = Instant::now();
        let mut got = None;
        let mut closed = false;
        let mut gave_up = false;
        if lockstep {
            // Answers matched to this step by PX4's time stamp; surplus and late ones dropped; a
            // lost one times out (uam_flight::lockstep).
            ls.sent(t_us, clock.elapsed().as_secs_f64());
            while !stop.load(Ordering::Relaxed) {
                match poll(conn, false, &mut state_interval_us)? {
                    Inbound::Actuators(a) => {
                        stats.actuator_messages += 1;
                        ls.receive(Frame {
                            time_usec: a.time_usec,
                            controls: a.controls,
                            armed: a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                        });
                    }
                    Inbound::Closed => {
                        closed = true;
                        break;
                    }
                    Inbound::Nothing => {}
                }
                match ls.next(clock.elapsed().as_secs_f64()) {
                    Next::Wait => {}
                    Next::Step(f) => {
                        if let Some(f) = f {
                            input = map.input(&f.controls, f.armed);
                        }
                        break;
                    }
                    Next::GiveUp => {
                        gave_up = true;
                        break;
                    }
                }
            }
        } else {
            let due = wall0 + Duration::from_secs_f64((k + 1) as f64 * step_s);
            loop {
                match poll(conn, true, &mut state_interval_us)? {
                    Inbound::Actuators(a) => got = Some(a),
                    Inbound::Closed => {
                        closed = true;
                        break;
                    }
                    Inbound::Nothing => {
                        if Instant::now() >= due {
                            break;
                        }
                        std::thread::sleep(Duration::from_micros(200));
                    }
                }
            }
        }
        wait_s += w0.elapsed().as_secs_f64();
        if closed {
            break "PX4 disconnected";
        }
        if gave_up {
            break "PX4 stopped answering (lockstep)";
        }
        if let Some(a) = got {
            stats.actuator_messages += 1;
            if stats.first_actuator_step.is_none() {
                stats.first_actuator_step = Some(k);
                let flag = a.flags.bits() & 1 == 1;
                stats.lockstep_flag = Some(flag);
                lockstep = flag;
            }
            let armed = a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            input = map.input(&a.controls, armed);
        }
        if stop.load(Ordering::Relaxed) {
            break "signal";
        }
        // 3. Physics to t + step.
        let c1 = Instant::now();
        for _ in 0..n_sub {
            match plant.step(&x, &input, dt) {
                Ok(y) if y.is_finite() => x = y,
                _ => {
                    outcome = Outcome::NonFinite { t_s: t, what: "plant state".into() };
                    break;
                }
            }
        }
        compute_s += c1.elapsed().as_secs_f64();
        if !outcome.is_completed() {
            break "non-finite state";
        }
        stats.steps += 1;
        stats.lockstep_steps += u64::from(lockstep);
        k += 1;
    };
    let n = stats.steps.max(1) as f64;
    stats.compute_mean_us = compute_s / n * 1e6;
    stats.wait_mean_us = wait_s / n * 1e6;
    stats.sim_time_s = k as f64 * step_s;
    stats.wall_time_s = clock.elapsed().as_secs_f64();
    stats.end = end.to_string();
    stats.lockstep = ls.counters;
    let meta = RunMeta {
        scenario: sc.name.clone(),
        structure: sc.structure.kind().to_string(),
        motion: setup.structure.motion(),
        controller: "px4".into(),
        seed: sc.seed,
        has_horizontal_dob: false,
        vehicle_mass_kg: m_c,
    };
    let summary = summarize(&log, &meta, &outcome, stats.wall_time_s);
    Ok((RunResult { log, outcome, summary }, stats))
}

/// HIL_SENSOR every step, HIL_GPS when a fix is due, HIL_STATE_QUATERNION at PX4's interval.
fn sensor_messages(
    s: &mut NavSensors,
    t_s: f64,
    t_us: u64,
    x: &NavTruth,
    next_state_us: &mut f64,
    state_interval_us: f64,
) -> Vec<MavMessage> {
    let mut out = Vec::with_capacity(3);
    let imu = s.imu(x);
    let mut bits = 0b111_111u32; // accel x y z, gyro x y z
    let mut m = HIL_SENSOR_DATA {
        time_usec: t_us,
        xacc: imu.accel_frd_m_s2.x as f32,
        yacc: imu.accel_frd_m_s2.y as f32,
        zacc: imu.accel_frd_m_s2.z as f32,
        xgyro: imu.gyro_frd_rad_s.x as f32,
        ygyro: imu.gyro_frd_rad_s.y as f32,
        zgyro: imu.gyro_frd_rad_s.z as f32,
        ..HIL_SENSOR_DATA::default()
    };
    if let Some(b) = s.mag(t_s, x) {
        m.xmag = b.x as f32;
        m.ymag = b.y as f32;
        m.zmag = b.z as f32;
        bits |= 0b111 << 6;
    }
    if let Some(b) = s.baro(t_s, x) {
        m.abs_pressure = (b.pressure_pa / 100.0) as f32; // hPa
        m.pressure_alt = b.pressure_alt_m as f32;
        m.temperature = b.temperature_degc as f32;
        // PX4 takes a baro sample only with abs_pressure (9), pressure_alt (11) and temperature (12).
        bits |= (1 << 9) | (1 << 11) | (1 << 12);
    }
    m.fields_updated = HilSensorUpdatedFlags::from_bits_truncate(bits);
    m.id = 0;
    out.push(MavMessage::HIL_SENSOR(m));
    if let Some(f) = s.gps(t_s, x) {
        let v = f.vel_ned_m_s;
        let ground = v.xy().norm();
        let cog = if ground > 0.05 {
            let c = v.y.atan2(v.x).to_degrees().rem_euclid(360.0);
            (c * 100.0).round().min(35_999.0) as u16
        } else {
            u16::MAX
        };
        let cm = |x: f64| (x * 100.0).round().clamp(-32_767.0, 32_767.0) as i16;
        out.push(MavMessage::HIL_GPS(HIL_GPS_DATA {
            time_usec: t_us,
            lat: (f.latitude_deg * 1e7).round() as i32,
            lon: (f.longitude_deg * 1e7).round() as i32,
            alt: (f.altitude_m * 1e3).round() as i32,
            eph: (f.eph_m * 100.0).round() as u16,
            epv: (f.epv_m * 100.0).round() as u16,
            vel: (ground * 100.0).round().min(65_534.0) as u16,
            vn: cm(v.x),
            ve: cm(v.y),
            vd: cm(v.z),
            cog,
            fix_type: f.fix_type,
            satellites_visible: f.satellites,
            ..HIL_GPS_DATA::default()
        }));
    }
    if (t_us as f64) + 1e-3 >= *next_state_us {
        // The interval on average (5 ms from 4 ms steps: 8 or 4 ms apart), never bunched.
        *next_state_us = (*next_state_us + state_interval_us).max(t_us as f64);
        out.push(MavMessage::HIL_STATE_QUATERNION(state_quaternion(s, t_us, x)));
    }
    out
}

/// Ground truth for PX4: attitude NED/FRD, body rates FRD, position, NED velocity, acceleration.
fn state_quaternion(s: &NavSensors, t_us: u64, x: &NavTruth) -> HIL_STATE_QUATERNION_DATA {
    let q = attitude_ned_frd(&x.R_WB);
    let (lat, lon, alt) = s.plane().to_geodetic(&x.p_W);
    let v = frames::enu_to_ned(&x.v_W);
    let w = frames::flu_to_frd(&x.w_B);
    let cm = |x: f64| (x * 100.0).round().clamp(-32_767.0, 32_767.0) as i16;
    // Accelerations in mG, body FRD, as the interface's xacc (specific force, like an IMU).
    let ideal = s.ideal_imu(x).accel_frd_m_s2 / uam_sim::nav_sensors::G0_M_S2 * 1000.0;
    let mg = |a: f64| a.round().clamp(-32_767.0, 32_767.0) as i16;
    HIL_STATE_QUATERNION_DATA {
        time_usec: t_us,
        attitude_quaternion: frames::quat_to_mavlink(&q),
        rollspeed: w.x as f32,
        pitchspeed: w.y as f32,
        yawspeed: w.z as f32,
        lat: (lat * 1e7).round() as i32,
        lon: (lon * 1e7).round() as i32,
        alt: (alt * 1e3).round() as i32,
        vx: cm(v.x),
        vy: cm(v.y),
        vz: cm(v.z),
        ind_airspeed: 0,
        true_airspeed: 0,
        xacc: mg(ideal.x),
        yacc: mg(ideal.y),
        zacc: mg(ideal.z),
    }
}

/// One log row of the truth (the PX4 run has no controller internals: references are the
/// servo references and the commanded thrust).
fn log_row(
    plant: &mut World,
    setup: &uam_run::runner::Setup,
    x: &WorldState,
    t: f64,
    contact: &uam_sim::contact::ContactResult,
    first_contact: Option<f64>,
    u: &VehicleInput,
    m_c: f64,
) -> LogRow {
    LogRow {
        theta1_ref_rad: u.joint_pos_ref_rad[0],
        theta2_ref_rad: u.joint_pos_ref_rad[1],
        thrust_n: u.rotor_thrust_cmd_n.iter().sum(),
        ..truth_row(plant, &setup.structure, x, t, contact, first_contact.is_some(), m_c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_sim::vehicle::VehiclePlant;

    fn robot() -> uam_model::RobotParams {
        uam_model::RobotParams::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap()
    }

    /// HIL_SENSOR as PX4's simulator_mavlink reads it: at rest and level, the accelerometer's
    /// specific force points up, which is -z in FRD (about -9.81 m/s^2); the barometer's pressure
    /// is sent in hPa (the ISA pressure at the home's altitude plus the vehicle's, divided by 100,
    /// within five noise sigmas), its ISA temperature in deg C, and `fields_updated` carries bits
    /// 0-5 (accel, gyro) always, 6-8 with a magnetometer sample and 9, 11, 12 (PX4 takes a baro
    /// sample only with all three) exactly when a barometer sample is due, never bit 10.
    #[test]
    fn hil_sensor_encodes_units_and_update_bits_as_px4_reads_them() {
        use uam_sim::nav_sensors::{NavSensorParams, isa_pressure_pa};
        let params = NavSensorParams::default();
        let mut s = NavSensors::new(&params, 7, 9.81);
        let x = NavTruth {
            p_W: Vector3::new(0.0, 0.0, 1.5),
            v_W: Vector3::zeros(),
            a_W: Vector3::zeros(),
            R_WB: Rotation3::identity(),
            w_B: Vector3::zeros(),
        };
        let hil = |msgs: &[MavMessage]| {
            msgs.iter()
                .find_map(
                    |m| if let MavMessage::HIL_SENSOR(d) = m { Some(d.clone()) } else { None },
                )
                .expect("a HIL_SENSOR every step")
        };
        let mut next_state_us = 0.0;
        let m0 = hil(&sensor_messages(&mut s, 0.0, 0, &x, &mut next_state_us, 2.0e5));
        let bits = m0.fields_updated.bits();
        assert_eq!(bits & 0b11_1111, 0b11_1111, "accel and gyro: {bits:#b}");
        assert_eq!(bits & (1 << 9 | 1 << 11 | 1 << 12), 1 << 9 | 1 << 11 | 1 << 12, "{bits:#b}");
        assert_eq!(bits & (1 << 10), 0, "no differential pressure: {bits:#b}");
        assert!((f64::from(m0.zacc) + 9.81).abs() < 0.5, "FRD z specific force {}", m0.zacc);
        assert!(f64::from(m0.xacc).abs() < 0.5 && f64::from(m0.yacc).abs() < 0.5);
        let alt_msl = params.home.altitude_m + 1.5;
        let p_hpa = isa_pressure_pa(alt_msl) / 100.0;
        let sigma_hpa = params.baro.noise_pa / 100.0;
        assert!(
            (f64::from(m0.abs_pressure) - p_hpa).abs() < 5.0 * sigma_hpa + 1e-3,
            "pressure {} hPa, ISA {p_hpa} hPa",
            m0.abs_pressure
        );
        assert!((900.0..1100.0).contains(&m0.abs_pressure), "hPa, not Pa: {}", m0.abs_pressure);
        let t_isa_c = 15.0 - 0.0065 * alt_msl;
        assert!((f64::from(m0.temperature) - t_isa_c).abs() < 0.05, "{} deg C", m0.temperature);
        assert!((f64::from(m0.pressure_alt) - alt_msl).abs() < 1.0, "{} m", m0.pressure_alt);
        // 1 ms later no barometer sample is due (50 Hz): its bits are clear.
        let m1 = hil(&sensor_messages(&mut s, 0.001, 1000, &x, &mut next_state_us, 2.0e5));
        let bits = m1.fields_updated.bits();
        assert_eq!(bits & 0b11_1111, 0b11_1111);
        assert_eq!(bits & (1 << 9 | 1 << 11 | 1 << 12), 0, "no baro sample due: {bits:#b}");
        assert_eq!(m1.time_usec, 1000);
    }

    #[test]
    fn endpoints() {
        assert_eq!(
            parse_endpoint("tcpin:127.0.0.1:4561").unwrap(),
            Endpoint { host: "127.0.0.1".into(), port: 4561 }
        );
        assert_eq!(parse_endpoint("tcpin:0.0.0.0").unwrap().port, 4560);
        for bad in ["udpin:0.0.0.0:4560", "tcpin::4560", "tcpin:h:0", "tcpin:h:99999", "tcpin:"] {
            assert!(parse_endpoint(bad).is_err(), "{bad}");
        }
    }

    /// The robot file is in PX4's quad-X order, so output k drives robot rotor k-1; thrust is
    /// linear in the output at factor 0 and quadratic at 1; disarmed, the motors stop; servos map
    /// -1, 0, 1 to min, centre, max; NaN and out-of-range outputs are clamped.
    #[test]
    fn outputs_map_to_rotors_and_servos() {
        let r = robot();
        let m = ActuatorMap::new(&r, &ActuatorParams::default()).unwrap();
        assert_eq!(m.rotor_output, [0, 1, 2, 3]);
        let mut c = [0.0f32; 16];
        c[1] = 0.5;
        c[4] = -1.0;
        c[5] = 0.5;
        let u = m.input(&c, true);
        let t_max = r.rotors()[1].thrust_max_n;
        assert_eq!(u.rotor_thrust_cmd_n[..4], [0.0, 0.5 * t_max, 0.0, 0.0]);
        assert!((u.joint_pos_ref_rad[0] + 90f64.to_radians()).abs() < 1e-12);
        assert!((u.joint_pos_ref_rad[1] - 45f64.to_radians()).abs() < 1e-12);
        assert_eq!(m.input(&c, false).rotor_thrust_cmd_n[1], 0.0, "disarmed: motors stop");
        // Disarmed is zero thrust even for a rotor whose minimum thrust is not zero (the old map
        // gave `thrust_min_n`).
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap();
        assert!(text.contains("thrust_min_n = 0.0"), "the robot file's rotor minimum");
        let r_min = uam_model::RobotParams::from_toml_str(
            &text.replace("thrust_min_n = 0.0", "thrust_min_n = 0.5"),
        )
        .expect("the robot with a rotor minimum of 0.5 N");
        assert_eq!(r_min.rotors()[0].thrust_min_n, 0.5);
        let mm = ActuatorMap::new(&r_min, &ActuatorParams::default()).unwrap();
        assert!(mm.input(&c, false).rotor_thrust_cmd_n[..4].iter().all(|t| *t == 0.0));
        assert_eq!(mm.input(&[0.0; 16], true).rotor_thrust_cmd_n[0], 0.5);
        assert_eq!(m.thrust_n(0, 2.0), t_max);
        assert_eq!(m.thrust_n(0, f32::NAN), 0.0);
        assert_eq!(m.joint_ref_rad(0, f32::NAN), 0.0);
        let quad = ActuatorMap::new(
            &r,
            &ActuatorParams { thrust_model_factor: 1.0, ..ActuatorParams::default() },
        )
        .unwrap();
        assert!((quad.thrust_n(0, 0.5) - 0.25 * t_max).abs() < 1e-12);
        // A robot whose file lists the rotors in another order still gets PX4's numbering.
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap();
        let mut parts: Vec<&str> = text.split("[[rotors]]").collect();
        assert_eq!(parts.len(), 5);
        // Blocks 1..4 are the rotors; the last one also holds the servos and the end effector.
        let (last, tail) = parts[4].split_at(parts[4].find("\n#").unwrap());
        let first = parts[1];
        parts[1] = last;
        let last_block = format!("{first}{tail}");
        parts[4] = &last_block;
        let shuffled = uam_model::RobotParams::from_toml_str(&parts.join("[[rotors]]")).unwrap();
        assert_eq!(shuffled.rotors()[0].position_B_m, r.rotors()[3].position_B_m);
        let m = ActuatorMap::new(&shuffled, &ActuatorParams::default()).unwrap();
        assert_eq!(m.rotor_output, [3, 1, 2, 0]);
    }

    /// Bad mappings are refused with the field's name.
    #[test]
    fn bad_mappings_are_refused() {
        let r = robot();
        let e =
            ActuatorMap::new(&r, &ActuatorParams { servo_outputs: [4, 6], ..Default::default() })
                .unwrap_err();
        assert!(e.contains("actuators.servo_outputs[0]"), "{e}");
        let e = ActuatorMap::new(
            &r,
            &ActuatorParams { motor_outputs: [1, 2, 3, 17], ..Default::default() },
        )
        .unwrap_err();
        assert!(e.contains("actuators.motor_outputs[3]"), "{e}");
        let e = ActuatorMap::new(
            &r,
            &ActuatorParams {
                servo_min_deg: [10.0, -90.0],
                servo_max_deg: [0.0, 90.0],
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.contains("servo_min_deg"), "{e}");
    }

    /// PX4's attitude of the ENU/FLU identity is a yaw of +90 deg (x_B east) rolled by 180 deg
    /// about x (FRD); a vehicle facing north level is the NED identity; a nose-up pitch in FLU (a
    /// negative rotation about y_FLU = left) is a positive pitch in FRD.
    #[test]
    fn attitude_in_ned_frd() {
        let north = Rotation3::from_euler_angles(0.0, 0.0, core::f64::consts::FRAC_PI_2);
        assert!(attitude_ned_frd(&north).angle() < 1e-12);
        let east = attitude_ned_frd(&Rotation3::identity());
        let (r, p, y) = east.euler_angles();
        assert!(
            r.abs() < 1e-12 && p.abs() < 1e-12 && (y - core::f64::consts::FRAC_PI_2).abs() < 1e-12
        );
        let nose_up = north * Rotation3::from_euler_angles(0.0, -0.2, 0.0);
        let (_, p, _) = attitude_ned_frd(&nose_up).euler_angles();
        assert!((p - 0.2).abs() < 1e-12, "{p}");
    }

    /// The acceleration the sensors see is the derivative of the world velocity: against a finite
    /// difference over one small RK4 step, on a moving, rotating, tilted free vehicle.
    #[test]
    fn nav_truth_acceleration_is_the_velocity_derivative() {
        let mut p = VehiclePlant::new(robot());
        let (mut s, u) = p.hover(Vector3::new(0.0, 0.0, 2.0), 0.3, &[0.1, -0.2]).unwrap();
        let q = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3);
        s.q[3] = q.coords.x;
        s.q[4] = q.coords.y;
        s.q[5] = q.coords.z;
        s.q[6] = q.coords.w;
        for i in 0..8 {
            s.v[i] = 0.3 * (i as f64 - 3.0);
        }
        let d = p.derivative(&s, &u, &[]).unwrap();
        let a = nav_truth(&s, &d.dv).a_W;
        let h = 1e-5;
        let step = |s: &VehicleState, h: f64| {
            let mut pp = VehiclePlant::new(robot());
            uam_sim::integrator::rk4_step(s, h, |x| pp.derivative(x, &u, &[]).unwrap())
        };
        let v = |s: &VehicleState| {
            s.attitude().to_rotation_matrix() * Vector3::new(s.v[0], s.v[1], s.v[2])
        };
        let fd = (v(&step(&s, h)) - v(&step(&s, -h))) / (2.0 * h);
        assert!((fd - a).norm() < 1e-5 * a.norm().max(1.0), "{fd} vs {a}");
    }

    /// The airframe in px4/airframes matches the robot file: rotor positions FRD about the whole
    /// vehicle's centre of mass (arm at zero), KM signs (ccw positive) and sizes, thrust scale,
    /// hover thrust `m g / (4 T_max)` at THR_MDL_FAC 0, and the outputs of the default mapping.
    #[test]
    fn airframe_matches_the_robot_file() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../px4/airframes/22001_uam_s500_arm"
        ))
        .unwrap();
        let params: std::collections::BTreeMap<&str, f64> = text
            .lines()
            .filter_map(|l| l.strip_prefix("param set-default "))
            .map(|l| {
                let (k, v) = l.split_once(' ').unwrap();
                (k, v.trim().parse::<f64>().unwrap())
            })
            .collect();
        let r = robot();
        let mut p = VehiclePlant::new(r.clone());
        let (s, _) = p.hover(Vector3::zeros(), 0.0, &[0.0; 2]).unwrap();
        let com = uam_model::com_position_W(&r, p.kinematics(&s));
        assert!(com.x > 0.01, "the arm moves the centre of mass forward: {com}");
        let map = ActuatorMap::new(&r, &ActuatorParams::default()).unwrap();
        for (i, rotor) in r.rotors().iter().enumerate() {
            // PX4 motor m (1-based) is CA_ROTOR{m-1}; the default mapping puts it on output m.
            let m = px4_motor_of(rotor.position_B_m.x, rotor.position_B_m.y).unwrap();
            assert_eq!(map.rotor_output[i], m - 1);
            let rel = frames::flu_to_frd(&(rotor.position_B_m - com));
            let get = |f: &str| params[format!("CA_ROTOR{}_{f}", m - 1).as_str()];
            for (f, want) in [("PX", rel.x), ("PY", rel.y), ("PZ", rel.z)] {
                assert!((get(f) - want).abs() < 1e-6, "motor {m} {f}: {} vs {want}", get(f));
            }
            let km = -rotor.spin.drag_sign() * rotor.drag_to_thrust_m;
            assert!((get("KM") - km).abs() < 1e-12, "motor {m} KM");
            assert_eq!(get("CT"), rotor.thrust_max_n);
            assert_eq!(params[format!("PWM_MAIN_FUNC{m}").as_str()], 100.0 + m as f64);
        }
        assert_eq!(params["CA_ROTOR_COUNT"], 4.0);
        assert_eq!(params["THR_MDL_FAC"], ActuatorParams::default().thrust_model_factor);
        let t_max: f64 = r.rotors().iter().map(|x| x.thrust_max_n).sum();
        let hover = r.total_mass_kg() * uam_model::GRAVITY_M_S2 / t_max;
        assert!((params["MPC_THR_HOVER"] - hover).abs() < 5e-4, "{hover}");
        // The servos: outputs 5 and 6 as Peripheral via Actuator Set 1 and 2 (functions 301, 302).
        let servos = ActuatorParams::default().servo_outputs;
        assert_eq!(params[format!("PWM_MAIN_FUNC{}", servos[0]).as_str()], 301.0);
        assert_eq!(params[format!("PWM_MAIN_FUNC{}", servos[1]).as_str()], 302.0);
    }
}
