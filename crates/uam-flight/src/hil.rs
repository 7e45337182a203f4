//! PX4 SITL's simulator interface (`uam sitl --px4`, docs/PX4_SITL.md) without I/O: the world on
//! the stepping core ([`uam_run::sim::Sim`]), PX4's sensors, the messages both ways and the
//! lockstep ([`crate::lockstep`]), on a clock its caller gives. The CLI keeps the socket
//! (`uam_mavlink::link`), the signals and the wall clock.
//!
//! Protocol (PX4's `SimulatorMavlink.cpp`): PX4 connects as a TCP client and sends HEARTBEAT, a
//! COMMAND_LONG SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION, then HIL_ACTUATOR_CONTROLS each
//! time its mixer runs (controls\[16\]: motors in \[0, 1\], other outputs in \[-1, 1\]; all zero
//! while disarmed; `mode` bit 128 armed, `flags` bit 0 lockstep). The simulator sends HIL_SENSOR
//! (`time_usec` sets PX4's clock), HIL_GPS and HIL_STATE_QUATERNION.
//!
//! One interface step of a [`HilBridge`] (`step_s`, 4 ms by default):
//! 1. [`HilBridge::sensors`]: PX4's sensors ([`NavSensors`]: IMU, magnetometer, barometer, GPS) at
//!    the step's start, from the truth at that instant (a physics step boundary), as HIL_SENSOR,
//!    HIL_GPS when a fix is due and HIL_STATE_QUATERNION at PX4's interval;
//! 2. every message read from PX4 goes to [`HilBridge::receive`]; in lockstep (from PX4's first
//!    actuator message with the lockstep flag on) [`HilBridge::next`] says whether the step's
//!    answer came, timed out or PX4 stopped answering; before that (or without the flag) the
//!    newest controls are held and the caller keeps real time;
//! 3. [`HilBridge::advance`]: `step_s / physics_dt_s` steps of the core with the controls held:
//!    the scenario's end conditions judged at every physics step, a log row on every
//!    position-loop tick, the same `summary.json` fields as `uam run` ([`HilBridge::finish`]).
//!
//! The world keeps going after an end condition (PX4 flies on and has its own failure detector);
//! the outcome is the first one. The scenario's loss-of-control rules hold from the first
//! pad-structure contact, as in `uam run`; PX4's yaw setpoint is not on this interface, so the
//! heading is judged against the heading at that contact.

// Frame-annotated names (p_WB, R_WB, w_B) follow the project's convention.
#![allow(non_snake_case)]

use crate::lockstep::{Frame, Lockstep, LockstepCounters, Next};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use uam_mavlink::frames;
use uam_mavlink::mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA, HilSensorUpdatedFlags, MavCmd, MavMessage, MavModeFlag,
};
use uam_run::outcome::Outcome;
use uam_run::runner::{RunResult, Setup};
use uam_run::scenario::period_steps;
use uam_run::sim::{Sim, Start, Status};
use uam_sim::ground::GroundParams;
use uam_sim::nav_sensors::{NavSensorParams, NavSensors, NavTruth};
use uam_sim::vehicle::{VehicleInput, VehicleState};

/// How long a lockstep step waits for PX4's answer before it goes ahead on the held controls \[s\].
pub const LOCKSTEP_TIMEOUT_S: f64 = 0.5;
/// Unanswered lockstep steps in a row after which PX4 is taken to have stopped.
pub const LOCKSTEP_MAX_TIMEOUTS: u32 = 20;
/// Largest interface step \[s\].
pub const MAX_STEP_S: f64 = 0.02;
/// Log rows kept over an open-ended session (older rows thinned: [`Sim::with_max_log_rows`]).
pub const MAX_LOG_ROWS: usize = crate::emulator::MAX_LOG_ROWS;
/// HIL_STATE_QUATERNION's interval until PX4 asks for another \[us\] (it asks for 5 ms).
const DEFAULT_STATE_INTERVAL_US: f64 = 20_000.0;
/// HIL_STATE_QUATERNION's message id.
const MSG_HIL_STATE_QUATERNION: f32 = 115.0;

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

/// HIL_SENSOR every step, HIL_GPS when a fix is due, HIL_STATE_QUATERNION at PX4's interval
/// (`next_state_us` the time it is next due, updated).
pub fn sensor_messages(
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
pub fn state_quaternion(s: &NavSensors, t_us: u64, x: &NavTruth) -> HIL_STATE_QUATERNION_DATA {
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

/// The lockstep flag (`flags` bit 0) and the frame of one HIL_ACTUATOR_CONTROLS.
pub fn actuator_frame(a: &HIL_ACTUATOR_CONTROLS_DATA) -> (Frame, bool) {
    let f = Frame {
        time_usec: a.time_usec,
        controls: a.controls,
        armed: a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
    };
    (f, a.flags.bits() & 1 == 1)
}

/// The HIL_STATE_QUATERNION interval \[us\] a COMMAND_LONG asks for (SET_MESSAGE_INTERVAL for
/// id 115: param2 the interval, -1 off, 0 the default), `None` for any other command.
pub fn state_interval_us(c: &COMMAND_LONG_DATA) -> Option<f64> {
    if c.command != MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL || c.param1 != MSG_HIL_STATE_QUATERNION {
        return None;
    }
    Some(match c.param2 {
        p if p < 0.0 => f64::INFINITY,
        p if p == 0.0 || p.is_nan() => DEFAULT_STATE_INTERVAL_US,
        p => f64::from(p),
    })
}

/// What the bridge counted (`sitl.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct HilCounters {
    /// Interface steps taken.
    pub steps: u64,
    /// Of them, in lockstep with PX4.
    pub lockstep_steps: u64,
    /// The step of PX4's first actuator message.
    pub first_actuator_step: Option<u64>,
    /// PX4's lockstep flag in its first actuator message.
    pub lockstep_flag: Option<bool>,
    /// HIL_ACTUATOR_CONTROLS received.
    pub actuator_messages: u64,
}

/// PX4's side of the world over one interface (see the module documentation).
pub struct HilBridge {
    sim: Sim,
    nav: NavSensors,
    map: ActuatorMap,
    n_sub: u64,
    step_us: u64,
    state_interval_us: f64,
    next_state_us: f64,
    lockstep: bool,
    /// The current step's sensors went out in lockstep: its answer is awaited.
    awaiting: bool,
    ls: Lockstep,
    /// The heading at the first contact \[rad\] (the loss-of-control rules' yaw reference).
    contact_yaw_rad: Option<f64>,
    /// Counters.
    pub counters: HilCounters,
}

impl HilBridge {
    /// The world of a prepared scenario, the vehicle disarmed on the floor below the scenario's
    /// initial position, the arm at zero, rotors stopped; `step_s` a multiple of the physics step
    /// up to [`MAX_STEP_S`]. Errors name the problem (`--step-s`, the parameters' fields).
    pub fn new(setup: &Setup, params: &Px4Params, step_s: f64) -> Result<Self, String> {
        params.sensors.validate().map_err(|e| format!("sensors.{e}"))?;
        let map = ActuatorMap::new(&setup.robot, &params.actuators)?;
        let dt = setup.scenario.timing.physics_dt_s;
        let n_sub = period_steps(step_s, dt).filter(|_| step_s <= MAX_STEP_S).ok_or_else(|| {
            format!("--step-s {step_s}: allowed a multiple of {dt} s up to {MAX_STEP_S} s")
        })?;
        let mut sim = Sim::new(setup, Start::OnFloor(GroundParams::default()))
            .continuing_after_end()
            .with_max_log_rows(MAX_LOG_ROWS);
        let g = sim.world_mut().vehicle().gravity_m_s2();
        let mut b = Self {
            nav: NavSensors::new(&params.sensors, setup.scenario.seed, g),
            sim,
            map,
            n_sub,
            step_us: (n_sub as f64 * dt * 1e6).round() as u64,
            state_interval_us: DEFAULT_STATE_INTERVAL_US,
            next_state_us: 0.0,
            lockstep: false,
            awaiting: false,
            ls: Lockstep::new(LOCKSTEP_TIMEOUT_S, LOCKSTEP_MAX_TIMEOUTS),
            contact_yaw_rad: None,
            counters: HilCounters::default(),
        };
        b.apply(&[0.0; 16], false);
        Ok(b)
    }

    /// The interface step \[s\].
    pub fn step_s(&self) -> f64 {
        self.n_sub as f64 * self.sim.dt_s()
    }
    /// Physics steps per interface step.
    pub fn physics_substeps(&self) -> u64 {
        self.n_sub
    }
    /// Simulated time \[s\] at the current step's start.
    pub fn t_s(&self) -> f64 {
        self.sim.t_s()
    }
    /// PX4's time of the current step's sensors \[us\]: one step ahead of zero, so that the first
    /// sample is not at time 0.
    pub fn t_us(&self) -> u64 {
        (self.counters.steps + 1) * self.step_us
    }
    /// Whether the steps wait for PX4's answers.
    pub fn in_lockstep(&self) -> bool {
        self.lockstep
    }
    /// The lockstep's frame counters.
    pub fn lockstep_counters(&self) -> LockstepCounters {
        self.ls.counters
    }
    /// The stepping core (truth, outcome, log).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    fn apply(&mut self, controls: &[f32; 16], armed: bool) {
        let u = self.map.input(controls, armed);
        self.sim.set_rotor_thrusts(&[
            u.rotor_thrust_cmd_n[0],
            u.rotor_thrust_cmd_n[1],
            u.rotor_thrust_cmd_n[2],
            u.rotor_thrust_cmd_n[3],
        ]);
        self.sim.set_servo_refs([u.joint_pos_ref_rad[0], u.joint_pos_ref_rad[1]]);
    }

    /// The sensors at the current step's start (HIL_SENSOR, HIL_GPS when due, HIL_STATE_QUATERNION
    /// at PX4's interval), sent at wall time `now_s` (the lockstep's timeout counts from it).
    pub fn sensors(&mut self, now_s: f64) -> Vec<MavMessage> {
        self.sim.observe();
        let (x, u) = (*self.sim.state(), *self.sim.input());
        // The classical acceleration under the held input (the IMU's specific force).
        let truth = match self.sim.world_mut().derivative(&x, &u) {
            Ok(d) => nav_truth(&x.vehicle, &d.vehicle.dv),
            Err(_) => nav_truth(&x.vehicle, &uam_model::VelocityVector::zeros()),
        };
        let t_us = self.t_us();
        let msgs = sensor_messages(
            &mut self.nav,
            self.sim.t_s(),
            t_us,
            &truth,
            &mut self.next_state_us,
            self.state_interval_us,
        );
        self.awaiting = self.lockstep;
        if self.awaiting {
            self.ls.sent(t_us, now_s);
        }
        msgs
    }

    /// A message read from PX4: SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION, or
    /// HIL_ACTUATOR_CONTROLS (in lockstep to the lockstep, else applied at once; the first one's
    /// lockstep flag decides the rest of the session). Anything else is ignored.
    pub fn receive(&mut self, m: &MavMessage) {
        match m {
            MavMessage::COMMAND_LONG(c) => {
                if let Some(i) = state_interval_us(c) {
                    self.state_interval_us = i;
                }
            }
            MavMessage::HIL_ACTUATOR_CONTROLS(a) => {
                self.counters.actuator_messages += 1;
                let (f, flag) = actuator_frame(a);
                if self.lockstep {
                    self.ls.receive(f);
                    return;
                }
                if self.counters.first_actuator_step.is_none() {
                    self.counters.first_actuator_step = Some(self.counters.steps);
                    self.counters.lockstep_flag = Some(flag);
                    self.lockstep = flag;
                }
                self.apply(&f.controls, f.armed);
            }
            _ => {}
        }
    }

    /// Whether the current step waits for PX4's answer (its sensors went out in lockstep).
    pub fn awaiting_answer(&self) -> bool {
        self.awaiting
    }

    /// What to do at wall time `now_s`: while the step's answer is awaited, the lockstep's
    /// verdict (the answer applied on [`Next::Step`]); otherwise `Step(None)` (outside lockstep,
    /// the caller keeps real time).
    pub fn next(&mut self, now_s: f64) -> Next {
        if !self.awaiting {
            return Next::Step(None);
        }
        let n = self.ls.next(now_s);
        match n {
            Next::Wait => {}
            Next::Step(f) => {
                self.awaiting = false;
                if let Some(f) = f {
                    self.apply(&f.controls, f.armed);
                }
            }
            Next::GiveUp => self.awaiting = false,
        }
        n
    }

    /// The physics to the next interface step with the controls held: each physics step judged,
    /// a log row on each position-loop tick. `Ended` only when the state is no longer finite.
    pub fn advance(&mut self) -> Status {
        for i in 0..self.n_sub {
            if i > 0 {
                self.sim.observe();
            }
            if self.sim.position_due() {
                self.judge();
                let u = *self.sim.input();
                self.sim.record(|row| {
                    row.theta1_ref_rad = u.joint_pos_ref_rad[0];
                    row.theta2_ref_rad = u.joint_pos_ref_rad[1];
                    row.thrust_n = u.rotor_thrust_cmd_n.iter().sum();
                });
            }
            if self.sim.advance() == Status::Ended
                && matches!(self.sim.outcome(), Outcome::NonFinite { .. })
            {
                return Status::Ended;
            }
        }
        self.counters.steps += 1;
        self.counters.lockstep_steps += u64::from(self.lockstep);
        Status::Running
    }

    /// The loss-of-control rules from the first contact on, the heading against the one at it.
    fn judge(&mut self) {
        if self.sim.first_contact_s().is_none() {
            return;
        }
        let yaw = uam_run::estimator::euler_zyx(&self.sim.vehicle().attitude())[2];
        let yaw_ref = *self.contact_yaw_rad.get_or_insert(yaw);
        self.sim.judge_loss_of_control(yaw_ref, None);
    }

    /// The session's log, outcome and summary (the fields of `uam run`; controller `px4`).
    pub fn finish(&self, wall_time_s: f64) -> RunResult {
        self.sim.finish("px4", false, wall_time_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_mavlink::mavlink::dialects::common::HilActuatorControlsFlags;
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

    /// The prepared scenario `name`.
    fn setup(name: &str) -> Setup {
        let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let sc = uam_run::Scenario::from_file(std::path::Path::new(&path)).unwrap();
        uam_run::runner::prepare(&sc).unwrap()
    }

    /// PX4's side in-process: asks for ground truth every 5 ms, then answers each HIL_SENSOR
    /// with the controls `px4(step, sensor, latest ground truth)` (lockstep flag set, armed),
    /// on a wall clock of 1 ms per step; `steps` interface steps.
    fn fly(
        b: &mut HilBridge,
        steps: u64,
        mut px4: impl FnMut(u64, &HIL_SENSOR_DATA, &HIL_STATE_QUATERNION_DATA) -> [f32; 16],
    ) {
        b.receive(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: 115.0,
            param2: 5000.0,
            ..COMMAND_LONG_DATA::default()
        }));
        let mut state = None;
        for k in 0..steps {
            let now = k as f64 * 1e-3;
            let mut sensor = None;
            for m in b.sensors(now) {
                match m {
                    MavMessage::HIL_SENSOR(d) => sensor = Some(d),
                    MavMessage::HIL_STATE_QUATERNION(d) => state = Some(d),
                    _ => {}
                }
            }
            let (sensor, st) = (sensor.expect("a HIL_SENSOR every step"), state.as_ref().unwrap());
            let controls = px4(k, &sensor, st);
            b.receive(&MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
                time_usec: sensor.time_usec,
                controls,
                mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                    | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            }));
            // The first answer starts the lockstep (applied at once); then each step's own.
            let want_frame = k > 0;
            assert!(
                matches!(b.next(now + 1e-4), Next::Step(f) if f.is_some() == want_frame),
                "step {k}"
            );
            assert_eq!(b.advance(), Status::Running, "step {k}");
        }
    }

    /// PX4's quad-X motor shares for no pitch moment (the arm moves the centre of mass forward):
    /// front motors (1, 3) and rear (2, 4), as scripts/px4_standin.py has them.
    fn shares() -> [f64; 4] {
        let (front, rear) = (0.150881, 0.188531);
        let (f, r) = (2.0 * rear / (front + rear), 2.0 * front / (front + rear));
        [f, r, f, r]
    }

    /// A PD hover through the messages alone (HIL_STATE_QUATERNION's attitude and altitude, the
    /// HIL_SENSOR gyro; PX4's quad-X mixer): holds 1 m above where it started.
    fn hover(
        r: &uam_model::RobotParams,
    ) -> impl FnMut(u64, &HIL_SENSOR_DATA, &HIL_STATE_QUATERNION_DATA) -> [f32; 16] + use<> {
        let (mass, t_max) = (r.total_mass_kg(), r.rotors()[0].thrust_max_n);
        let g = uam_model::GRAVITY_M_S2;
        let share = shares();
        let mut z0 = None;
        let mut yaw0 = None;
        move |_, m, st| {
            let q = st.attitude_quaternion.map(f64::from);
            let rot =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
            let (roll, pitch, yaw) = rot.euler_angles();
            let yaw0 = *yaw0.get_or_insert(yaw);
            let alt = f64::from(st.alt) / 1e3;
            let z = alt - *z0.get_or_insert(alt);
            let vz = -f64::from(st.vz) / 100.0;
            let (p, q_, r_) = (f64::from(m.xgyro), f64::from(m.ygyro), f64::from(m.zgyro));
            let tr = 0.22 * -roll - 0.031 * p;
            let tp = 0.22 * -pitch - 0.031 * q_;
            let ty = 0.35 * uam_control::math::wrap_angle(yaw0 - yaw) - 0.16 * r_;
            let az = 4.0 * (1.0 - z) - 3.2 * vz;
            let u = mass * (g + az) / (4.0 * t_max) / (roll.cos() * pitch.cos()).max(0.5);
            let (f, rr) = (u * share[0], u * share[1]);
            let mix = [f - tr + tp + ty, rr + tr - tp + ty, f + tr + tp - ty, rr - tr - tp - ty];
            let mut c = [0.0f32; 16];
            for i in 0..4 {
                c[i] = mix[i].clamp(0.0, 1.0) as f32;
            }
            c
        }
    }

    /// A closed loop on the messages alone takes off from the floor and holds 1 m, the run judged
    /// `completed` by the core's rules; the same scenario and seed give a bit-identical log
    /// (in simulated time, no socket).
    #[test]
    fn a_closed_loop_on_the_messages_hovers_deterministically() {
        let s = setup("cart-42kg");
        let run = || {
            let mut b = HilBridge::new(&s, &Px4Params::default(), 0.004).unwrap();
            let ctl = hover(&s.robot);
            fly(&mut b, 2000, ctl);
            b
        };
        let b = run();
        assert!(b.in_lockstep());
        assert_eq!(b.counters.steps, 2000);
        assert_eq!(b.lockstep_counters().applied, 1999);
        let r = b.finish(0.0);
        assert!(r.outcome.is_completed(), "{:?}", r.outcome);
        let z0 = r.log.rows[0].pe_z_m;
        let late: Vec<f64> =
            r.log.rows.iter().filter(|x| x.t_s > 6.0).map(|x| x.pe_z_m - z0).collect();
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        assert!((mean - 1.0).abs() < 0.05, "hover at {mean} m above the start");
        let again = run().finish(0.0);
        assert_eq!(r.log.rows, again.log.rows);
    }

    /// The core's end conditions judge a PX4 session as they judge `uam run`: a vehicle rolled
    /// hard after take-off ends `tilt_exceeded` at the step the tilt passes the scenario's limit
    /// (the old loop knew only a non-finite state), and the world goes on for PX4.
    #[test]
    fn a_roll_beyond_the_limit_is_tilt_exceeded() {
        let s = setup("cart-42kg");
        let mut b = HilBridge::new(&s, &Px4Params::default(), 0.004).unwrap();
        let r = &s.robot;
        let u_hover =
            r.total_mass_kg() * uam_model::GRAVITY_M_S2 / (4.0 * r.rotors()[0].thrust_max_n);
        let share = shares();
        fly(&mut b, 250, |k, _, _| {
            let mut c = [0.0f32; 16];
            for i in 0..4 {
                // 0.5 s climb, then motors 2 and 3 (left) up, 1 and 4 (right) down: roll right.
                let d = if k < 125 {
                    0.0
                } else if i == 1 || i == 2 {
                    0.25
                } else {
                    -0.25
                };
                c[i] = ((1.3 * u_hover * share[i]) + d).clamp(0.0, 1.0) as f32;
            }
            c
        });
        let res = b.finish(0.0);
        let limit = s.scenario.end.max_tilt_deg;
        match res.outcome {
            Outcome::TiltExceeded { tilt_deg, limit_deg, .. } => {
                assert_eq!(limit_deg, limit);
                assert!(tilt_deg > limit && tilt_deg < limit + 5.0, "{tilt_deg}");
            }
            ref o => panic!("{o:?}"),
        }
        assert_eq!(res.summary.outcome_detail, res.outcome, "summary.json says so");
        assert_eq!(b.counters.steps, 250, "the session goes on after the outcome");
    }

    /// Bad steps are refused with the option's name.
    #[test]
    fn step_must_be_a_multiple_of_the_physics_step() {
        let s = setup("cart-42kg");
        for bad in [0.003, 0.0, -0.004, 0.04, f64::NAN] {
            let e = HilBridge::new(&s, &Px4Params::default(), bad).err().expect("refused");
            assert!(e.contains("--step-s"), "{e}");
        }
        assert_eq!(HilBridge::new(&s, &Px4Params::default(), 0.004).unwrap().physics_substeps(), 2);
    }
}
