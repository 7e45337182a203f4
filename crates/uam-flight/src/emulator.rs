//! The vehicle `uam sitl` emulates: the simulator's plant on the floor (`uam_sim::ground`) with a
//! PX4-like flight stack on top (modes, offboard rules, commands, parameters, position and attitude
//! control), as MAVLink messages in and out. No I/O here: [`SitlVehicle::handle`] takes a received
//! message and returns the replies, [`SitlVehicle::step`] advances the physics one step,
//! [`SitlVehicle::telemetry`] gives the messages due (cmd_sitl.rs does the sockets and the clock).
//!
//! PX4 behaviour followed (docs/FLYING.md): offboard entry refused unless a setpoint arrived within
//! COM_OF_LOSS_T; offboard loss after COM_OF_LOSS_T -> hold, then land after UAM_OBL_HOLD_T;
//! auto-disarm COM_DISARM_LAND after landing and COM_DISARM_PRFLT after arming without taking
//! off; normalized thrust `u` gives `u` times the rotors' total maximum thrust (so MPC_THR_HOVER is
//! `m g / T_max`).

#![allow(non_snake_case)]
// PX4 still accepts the superseded SET_MODE, REQUEST_AUTOPILOT_CAPABILITIES and GET_MESSAGE_INTERVAL.
#![allow(deprecated)]

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use uam_control::{Controller, ControllerParams, Variant};
use uam_mavlink::frames::{
    attitude_enu_flu_to_ned_frd, attitude_ned_frd_to_enu_flu, enu_to_ned, flu_to_frd, frd_to_flu,
    quat_from_mavlink, quat_to_mavlink, time_boot_ms, time_usec, yaw_ned_to_enu,
};
use uam_mavlink::mavlink::dialects::common::*;
pub use uam_mavlink::px4::ACTUATOR_RANGE_RAD;
use uam_mavlink::px4::{FORCE_ARM_MAGIC, FlightMode, MAIN_AUTO, MAIN_OFFBOARD};
use uam_run::estimator::euler_zyx;
use uam_run::log::RunLog;
use uam_run::metrics::Summary;
use uam_run::outcome::Outcome;
use uam_run::runner::{RunResult, Setup};
use uam_run::sim::{NavEstimate, Sim, Start};
use uam_sim::ground::GroundParams;
/// Our system id.
pub const SYSTEM_ID: u8 = 1;
/// The autopilot's component id.
pub const AUTOPILOT_COMPONENT: u8 = 1;
/// Component id of the vehicle's motion-capture stream (the structure's is configurable).
pub const VEHICLE_MOCAP_COMPONENT: u8 = 196;

/// The inner (attitude) loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InnerLoop {
    /// PX4-style P-PID attitude controller (stock firmware).
    Px4,
    /// The paper's, with the attitude DOB (its modified firmware).
    Dob,
}

impl InnerLoop {
    /// The name `uam sitl --inner-loop` takes and `sitl.json` writes: `px4` or `dob`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Px4 => "px4",
            Self::Dob => "dob",
        }
    }
}

/// One parameter of the PARAM protocol.
#[derive(Debug, Clone, Copy)]
struct Param {
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
    int: bool,
}

/// An offboard setpoint, converted to the project's frames.
#[derive(Debug, Clone, Copy)]
enum Setpoint {
    /// PX4's trajectory setpoint (SET_POSITION_TARGET_LOCAL_NED), axis by axis in ENU: a position
    /// (with the velocity and acceleration as feed-forward), or a velocity (with the acceleration
    /// as feed-forward), or an acceleration; `None` where the field was masked out or NaN.
    Local {
        p_W: [Option<f64>; 3],
        v_W: [Option<f64>; 3],
        a_W: [Option<f64>; 3],
        yaw: Option<f64>,
    },
    Attitude {
        q_WB: UnitQuaternion<f64>,
        thrust_n: f64,
    },
    /// Body rates (FLU) for the rate controller; `given[i]` false where the type mask ignores
    /// the axis (held at zero rate).
    Rates {
        w_B: [f64; 3],
        given: [bool; 3],
        thrust_n: f64,
    },
}

/// Counters of what was received and refused.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct SitlCounters {
    /// Messages handled.
    pub handled: u64,
    /// Messages refused for content (non-finite, out of range, unsupported frame or type mask).
    pub rejected_content: u64,
    /// Messages addressed to another system.
    pub not_for_us: u64,
    /// Commands answered MAV_RESULT_UNSUPPORTED.
    pub unsupported_commands: u64,
    /// Offboard entries refused (no fresh setpoint).
    pub offboard_refused: u64,
    /// Offboard losses (failsafe).
    pub offboard_losses: u64,
    /// Events not kept (beyond [`MAX_EVENTS`]).
    pub events_dropped: u64,
    /// Interval changes refused (HEARTBEAT's, as PX4; unknown ids).
    pub interval_refused: u64,
}

/// Largest number of events kept; later ones are counted in [`SitlCounters::events_dropped`].
pub const MAX_EVENTS: usize = 1000;
/// Largest number of log rows kept (a run of any length: the log is thinned when full,
/// [`uam_run::sim::Sim::with_max_log_rows`]).
pub const MAX_LOG_ROWS: usize = 200_000;

/// The emulated vehicle: the stepping core ([`uam_run::sim::Sim`], on the floor) with a PX4-like
/// flight stack that sees what PX4 would see: the sensors' samples through the estimator, never
/// the truth.
pub struct SitlVehicle {
    sim: Sim,
    ground: GroundParams,
    /// Steps done (the core stops stepping once the run has ended; the vehicle's clock goes on).
    k: u64,
    dt: f64,
    ctrl: Controller,
    inner: InnerLoop,
    params: Vec<Param>,
    mass_kg: f64,
    max_thrust_n: f64,
    /// Position-controller velocity integral [m/s^2].
    vel_int: Vector3<f64>,
    /// Attitude and thrust the position controller or the setpoint asks for.
    att_target: (UnitQuaternion<f64>, f64),
    /// Body-rate setpoint (FLU) and per-axis "given" flags, with the thrust, from an offboard
    /// rate setpoint: fed to the rate controller.
    rate_target: Option<([f64; 3], [bool; 3], f64)>,
    /// Whether the position controller clamped its thrust on its last tick.
    thrust_clamped: bool,
    armed: bool,
    armed_at: f64,
    flew_since_arming: bool,
    mode: FlightMode,
    on_ground: bool,
    on_ground_since: f64,
    hold_p_W: Vector3<f64>,
    hold_yaw: f64,
    takeoff_z: f64,
    setpoint: Option<Setpoint>,
    last_setpoint_t: Option<f64>,
    failsafe_since: Option<f64>,
    joint_cmd_rad: [f64; 2],
    structure_component: u8,
    failure_noted: bool,
    /// Message id -> (interval s, next due s).
    streams: Vec<(u32, f64, f64)>,
    /// Counters.
    pub counters: SitlCounters,
    /// Notable events (mode changes, arming, failsafes), with their time (at most [`MAX_EVENTS`]).
    pub events: Vec<(f64, String)>,
}

fn p(name: &'static str, value: f64, min: f64, max: f64) -> Param {
    Param { name, value, min, max, int: false }
}

impl SitlVehicle {
    /// The vehicle disarmed on the floor below the scenario's initial position, the structure
    /// where the scenario puts it.
    pub fn new(setup: &Setup, inner: InnerLoop, structure_component: u8) -> Self {
        let robot = setup.robot.clone();
        let ground = GroundParams::default();
        let mut sim = Sim::new(setup, Start::OnFloor(ground.clone()))
            .continuing_after_end()
            .with_max_log_rows(MAX_LOG_ROWS);
        sim.set_task_active(false);
        let sc = &setup.scenario;
        let p0 = sim.vehicle().position_W();
        let mass_kg = robot.total_mass_kg();
        let max_thrust_n: f64 = robot.rotors().iter().map(|r| r.thrust_max_n).sum();
        let hover_u = mass_kg * uam_model::GRAVITY_M_S2 / max_thrust_n;
        let mut s = Self {
            ctrl: Controller::new(Self::inner_params(&setup.controller, inner)),
            inner,
            sim,
            ground,
            k: 0,
            dt: sc.timing.physics_dt_s,
            params: vec![
                p("COM_OF_LOSS_T", 1.0, 0.0, 60.0),
                p("COM_DISARM_LAND", 2.0, -1.0, 20.0),
                p("COM_DISARM_PRFLT", 10.0, -1.0, 60.0),
                p("MPC_THR_HOVER", hover_u, 0.1, 0.8),
                p("MIS_TAKEOFF_ALT", 1.0, 0.3, 10.0),
                p("MPC_LAND_SPEED", 0.7, 0.2, 2.0),
                p("MPC_XY_VEL_MAX", 2.0, 0.1, 10.0),
                p("MPC_TILTMAX_AIR", 35.0, 5.0, 60.0),
                p("UAM_OBL_HOLD_T", 5.0, 0.0, 60.0),
                Param {
                    name: "UAM_ATT_CTRL",
                    value: if inner == InnerLoop::Dob { 1.0 } else { 0.0 },
                    min: 0.0,
                    max: 1.0,
                    int: true,
                },
            ],
            mass_kg,
            max_thrust_n,
            vel_int: Vector3::zeros(),
            att_target: (UnitQuaternion::from_euler_angles(0.0, 0.0, sc.yaw0_rad), 0.0),
            rate_target: None,
            thrust_clamped: false,
            armed: false,
            armed_at: 0.0,
            flew_since_arming: false,
            mode: FlightMode::Hold,
            on_ground: true,
            on_ground_since: 0.0,
            hold_p_W: p0,
            hold_yaw: sc.yaw0_rad,
            takeoff_z: p0.z,
            setpoint: None,
            last_setpoint_t: None,
            failsafe_since: None,
            joint_cmd_rad: [0.0; 2],
            structure_component,
            failure_noted: false,
            streams: vec![
                (0, 1.0, 0.0),    // HEARTBEAT
                (1, 0.5, 0.0),    // SYS_STATUS
                (245, 0.2, 0.0),  // EXTENDED_SYS_STATE
                (30, 0.02, 0.0),  // ATTITUDE
                (31, 0.02, 0.0),  // ATTITUDE_QUATERNION
                (32, 0.02, 0.0),  // LOCAL_POSITION_NED
                (331, 0.02, 0.0), // ODOMETRY
            ],
            counters: SitlCounters::default(),
            events: Vec::new(),
        };
        s.event("disarmed on the floor".into());
        s
    }

    fn inner_params(p: &ControllerParams, inner: InnerLoop) -> ControllerParams {
        let mut config = p.config;
        let v = match inner {
            InnerLoop::Dob => Variant::Dob,
            InnerLoop::Px4 => {
                config.attitude = px4_default_attitude(&p.nominal);
                Variant::Pd
            }
        };
        ControllerParams::new(config, p.nominal, v).expect("validated configuration")
    }

    /// Simulated time \[s\].
    pub fn t_s(&self) -> f64 {
        self.k as f64 * self.dt
    }
    /// Physics step \[s\].
    pub fn dt_s(&self) -> f64 {
        self.dt
    }
    /// Armed.
    pub fn armed(&self) -> bool {
        self.armed
    }
    /// Flight mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }
    /// The stepping core (truth, log, outcome), for tests and reports.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }
    /// The inner loop running.
    pub fn inner_loop(&self) -> InnerLoop {
        self.inner
    }

    fn param(&self, name: &str) -> f64 {
        self.params.iter().find(|p| p.name == name).map_or(0.0, |p| p.value)
    }

    fn event(&mut self, what: String) {
        if self.events.len() < MAX_EVENTS {
            self.events.push((self.t_s(), what));
        } else {
            self.counters.events_dropped += 1;
        }
    }

    /// The estimated base position and yaw, or the start's before the first estimate.
    fn estimated_pose(&self) -> (Vector3<f64>, f64) {
        match self.sim.nav_estimate() {
            Some(n) => (n.p_W, euler_zyx(&n.q_WB)[2]),
            None => (self.hold_p_W, self.hold_yaw),
        }
    }

    fn set_mode(&mut self, m: FlightMode) {
        if m != self.mode {
            let what = format!("mode {} -> {}", self.mode.name(), m.name());
            self.event(what);
        }
        if m == FlightMode::Hold || m == FlightMode::Position {
            (self.hold_p_W, self.hold_yaw) = self.estimated_pose();
        }
        if m == FlightMode::Takeoff {
            self.hold_p_W = self.estimated_pose().0;
            self.takeoff_z = self.ground.touchdown_height_m() + self.param("MIS_TAKEOFF_ALT");
        }
        if m != FlightMode::Hold {
            self.failsafe_since = None;
        }
        self.mode = m;
    }

    fn arm(&mut self, on: bool) {
        if on != self.armed {
            self.event(if on { "armed".into() } else { "disarmed".into() });
        }
        self.armed = on;
        if on {
            self.armed_at = self.t_s();
            self.flew_since_arming = false;
            self.vel_int = Vector3::zeros();
            self.ctrl.reset();
            (self.hold_p_W, self.hold_yaw) = self.estimated_pose();
        }
    }

    /// Advances the physics one step (and the flight stack's loops on their ticks), through the
    /// stepping core: the flight stack runs on the sensors' samples and the estimate.
    pub fn step(&mut self) {
        let t = self.t_s();
        self.sim.observe();
        if self.sim.position_due() {
            self.supervise(t);
            self.position_loop();
            let yaw_ref = euler_zyx(&self.att_target.0)[2];
            // The loss-of-control rules hold while the companion pushes (offboard attitude or
            // rate setpoints), as they hold in `uam run` during its task.
            let pushing = self.is_pushing();
            self.sim.set_task_active(pushing);
            if pushing {
                self.sim.judge_loss_of_control(yaw_ref, None);
            }
            let er = euler_zyx(&self.att_target.0);
            let (j, thrust) = (self.joint_cmd_rad, self.att_target.1);
            self.sim.record(|row| {
                (row.roll_ref_rad, row.pitch_ref_rad, row.yaw_ref_rad) = (er[0], er[1], er[2]);
                (row.theta1_ref_rad, row.theta2_ref_rad) = (j[0], j[1]);
                row.thrust_n = thrust;
            });
        }
        if self.sim.position_due() || self.sim.attitude_due() {
            self.note_failure();
        }
        if self.sim.attitude_due() {
            self.attitude_loop();
        }
        self.sim.set_joint_refs(self.joint_cmd_rad);
        self.sim.advance();
        self.note_failure();
        self.k += 1;
    }

    /// The first end condition the core judged: an event; and for a crash (the tilt beyond its
    /// limit, as PX4's failure detector sees it, the floor, a non-finite state) the motors off.
    /// A task's loss of control (heading, pad off the surface, contact lost, thrust saturated)
    /// is the run's outcome but nothing an autopilot detects: the vehicle flies on.
    fn note_failure(&mut self) {
        if !self.failure_noted && !self.sim.outcome().is_completed() {
            self.failure_noted = true;
            let o = self.sim.outcome().clone();
            self.event(format!("failure: {}", o.reason()));
            if matches!(
                o,
                Outcome::TiltExceeded { .. }
                    | Outcome::FloorCrash { .. }
                    | Outcome::NonFinite { .. }
            ) {
                self.arm(false);
                self.sim.set_rotor_thrusts(&[0.0; 4]);
            }
        }
    }

    /// Whether the last setpoint is an attitude or rate setpoint in offboard (the companion
    /// pushes).
    fn is_pushing(&self) -> bool {
        self.armed
            && self.mode == FlightMode::Offboard
            && matches!(self.setpoint, Some(Setpoint::Attitude { .. } | Setpoint::Rates { .. }))
    }

    /// The log and summary up to `t_end_s` (the same fields as `uam run`).
    pub fn result_until(&self, t_end_s: f64) -> RunResult {
        let name = match self.inner {
            InnerLoop::Px4 => "sitl-px4-attitude",
            InnerLoop::Dob => "sitl-dob-attitude",
        };
        self.sim.finish_until(t_end_s, name, false, 0.0)
    }

    /// Land detection (from the estimate, as PX4's land detector: near the floor and not moving),
    /// auto-disarm, offboard loss.
    fn supervise(&mut self, t: f64) {
        let on_ground = match self.sim.nav_estimate() {
            Some(n) => {
                let low = n.p_W.z < self.ground.touchdown_height_m() + 0.05;
                let still = n.v_W.norm() < 0.25;
                let idle = !self.armed || self.att_target.1 < 0.3 * self.mass_kg * 9.81;
                low && (still || idle)
            }
            None => self.on_ground,
        };
        if on_ground != self.on_ground {
            self.on_ground = on_ground;
            self.on_ground_since = t;
            self.event(if on_ground { "on ground".into() } else { "in air".into() });
        }
        if !on_ground && self.armed {
            self.flew_since_arming = true;
        }
        if self.armed && on_ground {
            let (land, prflt) = (self.param("COM_DISARM_LAND"), self.param("COM_DISARM_PRFLT"));
            let landed_for = t - self.on_ground_since;
            let after_flight = self.flew_since_arming && land >= 0.0 && landed_for > land;
            let never_flew = !self.flew_since_arming && prflt > 0.0 && t - self.armed_at > prflt;
            // Landing after flight: disarm (unless offboard still commands a climb).
            let climbing = self.mode == FlightMode::Offboard || self.mode == FlightMode::Takeoff;
            if (after_flight && !climbing) || never_flew {
                self.event("auto-disarm".into());
                self.arm(false);
                self.set_mode(FlightMode::Hold);
            }
        }
        if self.mode == FlightMode::Offboard {
            let loss = self.param("COM_OF_LOSS_T");
            if self.last_setpoint_t.is_none_or(|ts| t - ts > loss) {
                self.counters.offboard_losses += 1;
                self.event("offboard lost: hold".into());
                self.set_mode(FlightMode::Hold);
                self.failsafe_since = Some(t);
            }
        }
        if let Some(since) = self.failsafe_since
            && self.mode == FlightMode::Hold
            && t - since > self.param("UAM_OBL_HOLD_T")
        {
            self.event("offboard lost: land".into());
            self.set_mode(FlightMode::Land);
        }
        if self.mode == FlightMode::Takeoff
            && (self.estimated_pose().0.z - self.takeoff_z).abs() < 0.05
        {
            self.set_mode(FlightMode::Hold);
        }
    }

    /// The position side (PX4-like cascade: position P -> velocity PID -> thrust vector), on the
    /// estimate.
    fn position_loop(&mut self) {
        self.rate_target = None;
        let Some(nav) = self.sim.nav_estimate() else { return };
        let pos = nav.p_W;
        let v_W = nav.v_W;
        let yaw_now = euler_zyx(&nav.q_WB)[2];
        // Axis by axis, as PX4's PositionControl: position target, velocity target (feed-forward
        // where a position is given), acceleration feed-forward; `None` = not given.
        let all = |v: Vector3<f64>| [Some(v.x), Some(v.y), Some(v.z)];
        let (p_sp, v_sp_ff, a_ff, yaw): Axes = match self.mode {
            FlightMode::Offboard => match self.setpoint {
                Some(Setpoint::Local { p_W, v_W, a_W, yaw }) => {
                    (p_W, v_W, a_W, yaw.unwrap_or(yaw_now))
                }
                Some(Setpoint::Attitude { q_WB, thrust_n }) => {
                    self.att_target = (q_WB, thrust_n);
                    self.thrust_clamped = false;
                    return;
                }
                Some(Setpoint::Rates { w_B, given, thrust_n }) => {
                    // PX4 feeds body rates to its rate controller; an axis not given holds zero
                    // rate. The attitude target follows the estimate (for the log and the yaw
                    // reference).
                    self.rate_target = Some((w_B, given, thrust_n));
                    self.att_target = (nav.q_WB, thrust_n);
                    self.thrust_clamped = false;
                    return;
                }
                None => (all(self.hold_p_W), [None; 3], [None; 3], self.hold_yaw),
            },
            FlightMode::Takeoff => {
                let mut p = self.hold_p_W;
                p.z = self.takeoff_z;
                (all(p), [None; 3], [None; 3], self.hold_yaw)
            }
            FlightMode::Land => {
                let p = self.hold_p_W;
                let v = Some(-self.param("MPC_LAND_SPEED"));
                ([Some(p.x), Some(p.y), None], [None, None, v], [None; 3], self.hold_yaw)
            }
            FlightMode::Hold | FlightMode::Position => {
                (all(self.hold_p_W), [None; 3], [None; 3], self.hold_yaw)
            }
        };
        let h = self.sim.setup().position_steps as f64 * self.dt;
        // PX4's defaults: MPC_XY_P 0.95, MPC_Z_P 1, MPC_XY_VEL_P_ACC 1.8, I 0.4, MPC_Z_VEL_P_ACC 4, I 2.
        let kp = [0.95, 0.95, 1.0];
        let (kv, ki) = ([1.8, 1.8, 4.0], [0.4, 0.4, 2.0]);
        // Position P (where a position is given) plus the velocity setpoint as feed-forward.
        let mut v_sp: [Option<f64>; 3] = core::array::from_fn(|i| match (p_sp[i], v_sp_ff[i]) {
            (Some(p), v) => Some(kp[i] * (p - pos[i]) + v.unwrap_or(0.0)),
            (None, v) => v,
        });
        let vmax = self.param("MPC_XY_VEL_MAX");
        if let (Some(vx), Some(vy)) = (v_sp[0], v_sp[1]) {
            let vxy = vx.hypot(vy);
            if vxy > vmax {
                v_sp[0] = Some(vx * vmax / vxy);
                v_sp[1] = Some(vy * vmax / vxy);
            }
        }
        v_sp[2] = v_sp[2].map(|v| v.clamp(-1.0, 1.5));
        // On the ground, idle unless the setpoint asks to go up.
        let climb = match (p_sp[2], v_sp_ff[2], a_ff[2]) {
            (Some(pz), _, _) => pz >= pos.z + 0.05,
            (None, Some(vz), _) => vz > 0.0,
            (None, None, az) => az.is_some_and(|a| a > 0.0),
        };
        let idle = self.on_ground && !climb;
        let mut a = Vector3::zeros();
        for i in 0..3 {
            match v_sp[i] {
                Some(v) if !idle => {
                    let ev = v - v_W[i];
                    self.vel_int[i] = (self.vel_int[i] + ki[i] * ev * h).clamp(-3.0, 3.0);
                    a[i] = kv[i] * ev + self.vel_int[i];
                }
                _ => self.vel_int[i] = 0.0,
            }
            a[i] += a_ff[i].unwrap_or(0.0);
        }
        let g = uam_model::GRAVITY_M_S2;
        let mut f = self.mass_kg * (a + Vector3::new(0.0, 0.0, g));
        f.z = f.z.max(0.1 * self.mass_kg * g);
        // Tilt limit.
        let tmax = self.param("MPC_TILTMAX_AIR").to_radians();
        let fxy = f.x.hypot(f.y);
        if fxy > f.z * tmax.tan() {
            let s = f.z * tmax.tan() / fxy;
            f.x *= s;
            f.y *= s;
        }
        self.thrust_clamped = !idle && f.norm() > self.max_thrust_n;
        let thrust = if idle { 0.0 } else { f.norm().min(self.max_thrust_n) };
        self.att_target = (attitude_from_thrust_and_yaw(&f, yaw), thrust);
    }

    /// The attitude (or, for a rate setpoint, the rate) controller on the estimate and the gyro,
    /// then the allocation.
    fn attitude_loop(&mut self) {
        if !self.armed {
            self.sim.set_rotor_thrusts(&[0.0; 4]);
            self.sim.note_thrust_clamped(false);
            self.sim.note_collective(0.0, 0.0);
            return;
        }
        let (q, thrust) = self.att_target;
        if thrust <= 0.0 && self.on_ground {
            // Idle on the ground.
            self.sim.set_rotor_thrusts(&[0.02 * self.max_thrust_n / 4.0; 4]);
            self.sim.note_thrust_clamped(false);
            self.sim.note_collective(0.0, 0.0);
            self.ctrl.reset();
            return;
        }
        let Some(m) = self.sim.attitude_measurement() else { return };
        let out = match self.rate_target {
            Some((w, given, thrust_n)) => {
                let w_sp: [f64; 3] = core::array::from_fn(|i| if given[i] { w[i] } else { 0.0 });
                let kp = self.ctrl.params().config.attitude.kp_per_s;
                let q_now = euler_to_quat(&m.euler_rad);
                let q_r = attitude_for_rate(&q_now, &w_sp, &kp);
                let c = q_r.coords;
                self.ctrl.set_attitude_target([c.w, c.x, c.y, c.z], thrust_n);
                self.ctrl.attitude_tick(&m)
            }
            None => {
                let c = q.coords;
                self.ctrl.set_attitude_target([c.w, c.x, c.y, c.z], thrust);
                self.ctrl.attitude_tick(&m)
            }
        };
        self.sim.set_rotor_thrusts(&out.rotor_thrust_n);
        self.sim.note_thrust_clamped(self.thrust_clamped);
        self.sim.note_collective(out.internals.achieved_thrust_n, thrust);
    }

    /// The log and its summary (the same fields as `uam run`, judged by the same core).
    pub fn result(&self, wall_time_s: f64) -> (RunLog, Outcome, Summary) {
        let name = match self.inner {
            InnerLoop::Px4 => "sitl-px4-attitude",
            InnerLoop::Dob => "sitl-dob-attitude",
        };
        let r = self.sim.finish(name, false, wall_time_s);
        (r.log, r.outcome, r.summary)
    }

    // ----- MAVLink in -----

    fn ack(&self, cmd: MavCmd, r: MavResult, to: (u8, u8)) -> MavMessage {
        MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: cmd,
            result: r,
            progress: 0,
            result_param2: 0,
            target_system: to.0,
            target_component: to.1,
        })
    }

    fn reject(&mut self) -> Vec<(u8, MavMessage)> {
        self.counters.rejected_content += 1;
        Vec::new()
    }

    /// Handles a received message from `(system, component)`; returns the replies (with the
    /// component id each is sent from).
    pub fn handle(&mut self, from: (u8, u8), m: &MavMessage) -> Vec<(u8, MavMessage)> {
        let ours = |ts: u8| ts == 0 || ts == SYSTEM_ID;
        self.counters.handled += 1;
        if std::env::var_os("UAM_SITL_TRACE").is_some() {
            eprintln!("rx {from:?}: {m:?}");
        }
        let t = self.t_s();
        match m {
            MavMessage::HEARTBEAT(_) => Vec::new(),
            MavMessage::COMMAND_LONG(c) => {
                if !ours(c.target_system) {
                    self.counters.not_for_us += 1;
                    return Vec::new();
                }
                let p = [c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7];
                self.command(from, c.command, p)
            }
            MavMessage::COMMAND_INT(c) => {
                if !ours(c.target_system) {
                    self.counters.not_for_us += 1;
                    return Vec::new();
                }
                let p = [c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z];
                self.command(from, c.command, p)
            }
            MavMessage::SET_MODE(s) => {
                if !ours(s.target_system) {
                    self.counters.not_for_us += 1;
                    return Vec::new();
                }
                let main = ((s.custom_mode >> 16) & 0xff) as u8;
                let sub = ((s.custom_mode >> 24) & 0xff) as u8;
                self.mode_request(main, sub);
                Vec::new()
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => {
                if !ours(s.target_system) {
                    self.counters.not_for_us += 1;
                    return Vec::new();
                }
                match local_setpoint(s) {
                    Some(sp) => {
                        self.setpoint_in(sp, t);
                        Vec::new()
                    }
                    None => self.reject(),
                }
            }
            MavMessage::SET_ATTITUDE_TARGET(s) => {
                if !ours(s.target_system) {
                    self.counters.not_for_us += 1;
                    return Vec::new();
                }
                let mask = s.type_mask.bits();
                let u = if mask & 32 != 0 {
                    -f64::from(s.thrust_body[2])
                } else if mask & 64 == 0 {
                    f64::from(s.thrust)
                } else {
                    return self.reject();
                };
                if !(0.0..=1.0).contains(&u) {
                    return self.reject();
                }
                let thrust_n = u * self.max_thrust_n;
                let sp = if mask & 128 == 0 {
                    let Some(q) = quat_from_mavlink(&s.q) else { return self.reject() };
                    Setpoint::Attitude { q_WB: attitude_ned_frd_to_enu_flu(&q), thrust_n }
                } else {
                    // Bits 0-2: body roll, pitch, yaw rate ignored.
                    let given_frd = [mask & 1 == 0, mask & 2 == 0, mask & 4 == 0];
                    let w = Vector3::new(s.body_roll_rate, s.body_pitch_rate, s.body_yaw_rate)
                        .map(f64::from);
                    let bad =
                        (0..3).any(|i| given_frd[i] && !(w[i].is_finite() && w[i].abs() <= 20.0));
                    if bad || !given_frd.iter().any(|g| *g) {
                        return self.reject();
                    }
                    let w = Vector3::from_fn(|i, _| if given_frd[i] { w[i] } else { 0.0 });
                    let w = frd_to_flu(&w);
                    // FRD -> FLU flips y and z; the flags follow their axes.
                    Setpoint::Rates { w_B: [w.x, w.y, w.z], given: given_frd, thrust_n }
                };
                self.setpoint_in(sp, t);
                Vec::new()
            }
            MavMessage::PARAM_REQUEST_LIST(r) => {
                if !ours(r.target_system) {
                    return Vec::new();
                }
                (0..self.params.len()).map(|i| (AUTOPILOT_COMPONENT, self.param_value(i))).collect()
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                if !ours(r.target_system) {
                    return Vec::new();
                }
                let i = if r.param_index >= 0 {
                    Some(r.param_index as usize).filter(|i| *i < self.params.len())
                } else {
                    let id = r.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_string();
                    self.params.iter().position(|p| p.name == id)
                };
                match i {
                    Some(i) => vec![(AUTOPILOT_COMPONENT, self.param_value(i))],
                    None => self.reject(),
                }
            }
            MavMessage::PARAM_SET(s) => {
                if !ours(s.target_system) {
                    return Vec::new();
                }
                let id = s.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_string();
                let Some(i) = self.params.iter().position(|p| p.name == id) else {
                    return self.reject();
                };
                let v = if self.params[i].int {
                    f64::from(s.param_value.to_bits() as i32)
                } else {
                    f64::from(s.param_value)
                };
                let par = self.params[i];
                if !v.is_finite() || v < par.min || v > par.max {
                    // Refused: answer with the unchanged value (as PX4 does).
                    self.counters.rejected_content += 1;
                    return vec![(AUTOPILOT_COMPONENT, self.param_value(i))];
                }
                self.params[i].value = v;
                if par.name == "UAM_ATT_CTRL" {
                    let inner = if v >= 0.5 { InnerLoop::Dob } else { InnerLoop::Px4 };
                    if inner != self.inner {
                        self.inner = inner;
                        self.ctrl = Controller::new(Self::inner_params(
                            &self.sim.setup().controller,
                            inner,
                        ));
                        self.event(format!("inner loop {}", inner.name()));
                    }
                }
                vec![(AUTOPILOT_COMPONENT, self.param_value(i))]
            }
            _ => Vec::new(),
        }
    }

    /// A COMMAND_LONG / COMMAND_INT whose id the dialect does not know (it did not parse): counted;
    /// `true` if it is addressed to this system, to be answered MAV_RESULT_UNSUPPORTED (as PX4's
    /// commander answers every command it does not handle).
    pub fn unknown_command(&mut self, target_system: u8) -> bool {
        if target_system == 0 || target_system == SYSTEM_ID {
            self.counters.unsupported_commands += 1;
            true
        } else {
            self.counters.not_for_us += 1;
            false
        }
    }

    fn setpoint_in(&mut self, sp: Setpoint, t: f64) {
        self.setpoint = Some(sp);
        self.last_setpoint_t = Some(t);
        // As PX4: an offboard attitude setpoint goes to the attitude controller when it arrives
        // (its next tick), not at the position loop's next tick.
        if let Setpoint::Attitude { q_WB, thrust_n } = sp
            && self.mode == FlightMode::Offboard
        {
            self.att_target = (q_WB, thrust_n);
        }
        if let Setpoint::Rates { w_B, given, thrust_n } = sp
            && self.mode == FlightMode::Offboard
        {
            self.rate_target = Some((w_B, given, thrust_n));
        }
    }

    fn param_value(&self, i: usize) -> MavMessage {
        let p = &self.params[i];
        let (value, ty) = if p.int {
            (f32::from_bits(p.value as i32 as u32), MavParamType::MAV_PARAM_TYPE_INT32)
        } else {
            (p.value as f32, MavParamType::MAV_PARAM_TYPE_REAL32)
        };
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value,
            param_count: self.params.len() as u16,
            param_index: i as u16,
            param_id: p.name.into(),
            param_type: ty,
        })
    }

    /// A mode switch by PX4 main/sub mode; returns the result.
    fn mode_request(&mut self, main: u8, sub: u8) -> MavResult {
        let Some(m) = FlightMode::from_main_sub(main, sub) else {
            return MavResult::MAV_RESULT_DENIED;
        };
        if m == FlightMode::Offboard {
            let t = self.t_s();
            let fresh =
                self.last_setpoint_t.is_some_and(|ts| t - ts <= self.param("COM_OF_LOSS_T"));
            if !fresh {
                self.counters.offboard_refused += 1;
                self.event("offboard refused: no fresh setpoint".into());
                return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
            }
        }
        if m == FlightMode::Takeoff && !self.armed {
            return MavResult::MAV_RESULT_DENIED;
        }
        self.set_mode(m);
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn command(&mut self, from: (u8, u8), cmd: MavCmd, p: [f32; 7]) -> Vec<(u8, MavMessage)> {
        use MavCmd::*;
        let mut out = Vec::new();
        let r = match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                let force = p[1] == FORCE_ARM_MAGIC;
                if p[0] == 1.0 {
                    if self.armed {
                        MavResult::MAV_RESULT_ACCEPTED
                    } else if self.on_ground || force {
                        self.arm(true);
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_DENIED
                    }
                } else if p[0] == 0.0 {
                    if self.on_ground || force || !self.armed {
                        self.arm(false);
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_DENIED
                    }
                } else {
                    self.counters.rejected_content += 1;
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_DO_SET_MODE => {
                let main = p[1];
                let sub = p[2];
                let ok = main.is_finite() && (0.0..256.0).contains(&main);
                let sub =
                    if sub.is_finite() && (0.0..256.0).contains(&sub) { sub as u8 } else { 0 };
                if !ok {
                    self.counters.rejected_content += 1;
                    MavResult::MAV_RESULT_DENIED
                } else {
                    let main = main as u8;
                    let sub = if main == MAIN_AUTO || main == MAIN_OFFBOARD { sub } else { 0 };
                    self.mode_request(main, sub)
                }
            }
            MAV_CMD_NAV_TAKEOFF => self.mode_request(MAIN_AUTO, uam_mavlink::px4::SUB_TAKEOFF),
            MAV_CMD_NAV_LAND => self.mode_request(MAIN_AUTO, uam_mavlink::px4::SUB_LAND),
            MAV_CMD_DO_SET_ACTUATOR => {
                let vals = [p[0], p[1]];
                if vals.iter().any(|v| v.is_finite() && v.abs() > 1.0) {
                    self.counters.rejected_content += 1;
                    MavResult::MAV_RESULT_DENIED
                } else {
                    for j in 0..2 {
                        if vals[j].is_finite() {
                            self.joint_cmd_rad[j] = f64::from(vals[j]) * ACTUATOR_RANGE_RAD;
                        }
                    }
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            MAV_CMD_REQUEST_MESSAGE => {
                match message_id(p[0]).and_then(|id| self.make_message(id)) {
                    Some(m) => {
                        out.push((AUTOPILOT_COMPONENT, m));
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    None => {
                        self.counters.rejected_content += 1;
                        MavResult::MAV_RESULT_DENIED
                    }
                }
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                out.push((AUTOPILOT_COMPONENT, self.make_message(148).expect("autopilot version")));
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                // PX4 (mavlink_main.cpp): HEARTBEAT's interval cannot be changed; -1 stops a
                // stream, 0 restores its default, a positive value sets it.
                let us = p[1];
                match message_id(p[0])
                    .filter(|id| matches!(id, 0 | 1 | 245 | 30 | 31 | 32 | 331 | 148))
                {
                    Some(0) => {
                        self.counters.interval_refused += 1;
                        MavResult::MAV_RESULT_DENIED
                    }
                    Some(id) if us.is_finite() && (us == -1.0 || us >= 0.0) => {
                        let interval = if us < 0.0 {
                            f64::INFINITY
                        } else if us == 0.0 {
                            self.default_interval(id)
                        } else {
                            (f64::from(us) * 1e-6).max(0.005)
                        };
                        let now = self.t_s();
                        match self.streams.iter_mut().find(|s| s.0 == id) {
                            Some(s) => s.1 = interval,
                            None => self.streams.push((id, interval, now)),
                        }
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    _ => {
                        self.counters.interval_refused += 1;
                        self.counters.rejected_content += 1;
                        MavResult::MAV_RESULT_DENIED
                    }
                }
            }
            MAV_CMD_GET_MESSAGE_INTERVAL => {
                let Some(id) = message_id(p[0]) else {
                    self.counters.rejected_content += 1;
                    out.insert(
                        0,
                        (AUTOPILOT_COMPONENT, self.ack(cmd, MavResult::MAV_RESULT_DENIED, from)),
                    );
                    return out;
                };
                let us = self
                    .streams
                    .iter()
                    .find(|s| s.0 == id)
                    .map_or(0, |s| if s.1.is_finite() { (s.1 * 1e6) as i32 } else { -1 });
                out.push((
                    AUTOPILOT_COMPONENT,
                    MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                        interval_us: us,
                        message_id: id as u16,
                    }),
                ));
                MavResult::MAV_RESULT_ACCEPTED
            }
            _ => {
                self.counters.unsupported_commands += 1;
                MavResult::MAV_RESULT_UNSUPPORTED
            }
        };
        out.insert(0, (AUTOPILOT_COMPONENT, self.ack(cmd, r, from)));
        out
    }

    fn default_interval(&self, id: u32) -> f64 {
        match id {
            0 => 1.0,
            1 => 0.5,
            245 => 0.2,
            30 | 31 | 32 | 331 => 0.02,
            _ => f64::INFINITY,
        }
    }

    // ----- MAVLink out -----

    fn landed_state(&self) -> MavLandedState {
        if self.on_ground && !(self.armed && self.mode == FlightMode::Takeoff) {
            MavLandedState::MAV_LANDED_STATE_ON_GROUND
        } else if self.mode == FlightMode::Takeoff {
            MavLandedState::MAV_LANDED_STATE_TAKEOFF
        } else if self.mode == FlightMode::Land {
            MavLandedState::MAV_LANDED_STATE_LANDING
        } else {
            MavLandedState::MAV_LANDED_STATE_IN_AIR
        }
    }

    /// One message by id, now (`None` for ids this vehicle does not produce, and for the
    /// estimate's messages before the first estimate). Attitude, position and odometry are the
    /// autopilot's estimate ([`uam_run::sim::Sim::nav_estimate`]), never the truth.
    pub fn make_message(&self, id: u32) -> Option<MavMessage> {
        let t = self.t_s();
        let nav = self.sim.nav_estimate();
        let needs_nav = matches!(id, 30 | 31 | 32 | 331);
        if needs_nav && nav.is_none() {
            return None;
        }
        let n = nav.unwrap_or(NavEstimate {
            p_W: Vector3::zeros(),
            v_W: Vector3::zeros(),
            q_WB: UnitQuaternion::identity(),
            w_B: Vector3::zeros(),
            t_capture_s: 0.0,
        });
        let q_nf = attitude_enu_flu_to_ned_frd(&n.q_WB);
        let w_frd = flu_to_frd(&n.w_B);
        let v_ned = enu_to_ned(&n.v_W);
        let p_ned = enu_to_ned(&n.p_W);
        Some(match id {
            0 => {
                let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
                if self.armed {
                    base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
                }
                MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    custom_mode: self.mode.custom_mode(),
                    mavtype: MavType::MAV_TYPE_QUADROTOR,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
                    base_mode: base,
                    system_status: if self.armed {
                        MavState::MAV_STATE_ACTIVE
                    } else {
                        MavState::MAV_STATE_STANDBY
                    },
                    mavlink_version: 3,
                })
            }
            1 => MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                voltage_battery: 16_000,
                current_battery: -1,
                battery_remaining: 90,
                ..Default::default()
            }),
            245 => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                vtol_state: MavVtolState::MAV_VTOL_STATE_MC,
                landed_state: self.landed_state(),
            }),
            30 => {
                let (r, p, y) = q_nf.euler_angles();
                MavMessage::ATTITUDE(ATTITUDE_DATA {
                    time_boot_ms: time_boot_ms(t),
                    roll: r as f32,
                    pitch: p as f32,
                    yaw: y as f32,
                    rollspeed: w_frd.x as f32,
                    pitchspeed: w_frd.y as f32,
                    yawspeed: w_frd.z as f32,
                })
            }
            31 => {
                let q = quat_to_mavlink(&q_nf);
                MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
                    time_boot_ms: time_boot_ms(t),
                    q1: q[0],
                    q2: q[1],
                    q3: q[2],
                    q4: q[3],
                    rollspeed: w_frd.x as f32,
                    pitchspeed: w_frd.y as f32,
                    yawspeed: w_frd.z as f32,
                    repr_offset_q: [1.0, 0.0, 0.0, 0.0],
                })
            }
            32 => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: time_boot_ms(t),
                x: p_ned.x as f32,
                y: p_ned.y as f32,
                z: p_ned.z as f32,
                vx: v_ned.x as f32,
                vy: v_ned.y as f32,
                vz: v_ned.z as f32,
            }),
            331 => {
                // The autopilot's estimate (child frame BODY_FRD: the velocity in the body's FRD
                // axes, as MAVLink's ODOMETRY specifies and PX4 sends it).
                let v_frd = flu_to_frd(&(n.q_WB.inverse() * n.v_W));
                odometry(
                    time_usec(t),
                    &p_ned,
                    &q_nf,
                    Some((&v_frd, &w_frd)),
                    MavEstimatorType::MAV_ESTIMATOR_TYPE_AUTOPILOT,
                )
            }
            148 => MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
                capabilities: MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
                flight_sw_version: (1 << 24) | (15 << 16) | 0xff,
                uid: 0x75616d,
                ..Default::default()
            }),
            _ => return None,
        })
    }

    /// The messages due now (streams and the motion-capture bridge), each with its component id.
    pub fn telemetry(&mut self) -> Vec<(u8, MavMessage)> {
        let t = self.t_s();
        let mut out = Vec::new();
        for i in 0..self.streams.len() {
            let (id, interval, due) = self.streams[i];
            if interval.is_finite() && t >= due {
                self.streams[i].2 = if t - due > interval { t + interval } else { due + interval };
                if let Some(m) = self.make_message(id) {
                    out.push((AUTOPILOT_COMPONENT, m));
                }
            }
        }
        out
    }

    /// Motion-capture ODOMETRY messages for samples delivered since the last call (structure on
    /// the configured component, vehicle on [`VEHICLE_MOCAP_COMPONENT`]).
    pub fn mocap(&mut self, last_sent: &mut [f64; 2]) -> Vec<(u8, MavMessage)> {
        let mut out = Vec::new();
        for (i, m, comp) in [
            (0usize, self.sim.structure_mocap(), self.structure_component),
            (1, self.sim.vehicle_mocap(), VEHICLE_MOCAP_COMPONENT),
        ] {
            if let Some(m) = m
                && m.t_capture_s > last_sent[i]
            {
                last_sent[i] = m.t_capture_s;
                out.push((
                    comp,
                    odometry(
                        time_usec(m.t_capture_s),
                        &enu_to_ned(&m.p_W),
                        &attitude_enu_flu_to_ned_frd(&m.q_WB),
                        None,
                        MavEstimatorType::MAV_ESTIMATOR_TYPE_MOCAP,
                    ),
                ));
            }
        }
        out
    }
}

/// A MAVLink message id from a command's float parameter: finite, integral, in 0..2^24 (`None`
/// otherwise: -1 is not HEARTBEAT).
pub fn message_id(p: f32) -> Option<u32> {
    (p.is_finite() && p >= 0.0 && p.fract() == 0.0 && p < 16_777_216.0).then_some(p as u32)
}

/// Stock PX4's attitude and rate controller defaults (mc_att_control, mc_rate_control, v1.14/1.15)
/// in this vehicle's units, for the PX4-style inner loop: MC_ROLL_P = MC_PITCH_P 6.5, MC_YAW_P
/// 2.8; rate P 0.15 / 0.15 / 0.2, I 0.2 / 0.2 / 0.1, D 0.003 / 0.003 / 0, integrator limits
/// MC_RR/PR/YR_INT_LIM 0.3; rate limits 220 / 220 / 200 deg/s. PX4's rate gains act on the
/// normalized torque (1 = the mixer's full authority), so they are scaled by `tau_max / J`: the
/// largest torque about the axis (half the rotors at their maximum, half at their minimum thrust)
/// over the nominal inertia. Without this, the stock loop would run the paper's attitude gains
/// (tuned to sit under the attitude DOB), whose rate integral holds at most 10 rad/s^2 (about
/// 0.4 N m here, a tenth of what pushing the cart puts on the pitch axis).
pub fn px4_default_attitude(n: &uam_control::VehicleNominal) -> uam_control::AttitudeGains {
    let half_span: f64 = n.rotors.iter().map(|r| 0.5 * (r.thrust_max_n - r.thrust_min_n)).sum();
    let mean_abs = |f: &dyn Fn(&uam_control::RotorNominal) -> f64| {
        n.rotors.iter().map(|r| f(r).abs()).sum::<f64>() / n.rotors.len() as f64
    };
    let tau_max = [
        half_span * mean_abs(&|r| r.y_m),
        half_span * mean_abs(&|r| r.x_m),
        half_span * mean_abs(&|r| r.yaw_m),
    ];
    let scale: [f64; 3] = core::array::from_fn(|i| tau_max[i] / n.inertia_kg_m2[i]);
    let (p, i, d) = ([0.15, 0.15, 0.2], [0.2, 0.2, 0.1], [0.003, 0.003, 0.0]);
    let lim = 0.3 * scale[0].min(scale[1]);
    uam_control::AttitudeGains {
        kp_per_s: [6.5, 6.5, 2.8],
        rate_kp_per_s: core::array::from_fn(|k| p[k] * scale[k]),
        rate_ki_per_s2: core::array::from_fn(|k| i[k] * scale[k]),
        rate_kd: core::array::from_fn(|k| d[k] * scale[k]),
        rate_integral_limit_rad_s2: lim,
        max_rate_rad_s: [220f64.to_radians(), 220f64.to_radians(), 200f64.to_radians()],
    }
}

/// The attitude from Euler angles `[roll, pitch, yaw]` (ZYX), as the controller builds it.
fn euler_to_quat(e: &[f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(e[0], e[1], e[2])
}

/// The attitude reference whose attitude error makes the controller's P stage ask exactly for
/// the body rate `w_sp` (FLU) at attitude `q`: the stage gives `2 K_p vec(q^* q_r)`, so
/// `q_r = q (sqrt(1 - |e|^2), e)` with `e = w_sp / (2 K_p)` (scaled to a unit quaternion if
/// larger; the rate limit then applies as PX4's). This feeds a body-rate setpoint to the rate
/// controller, as PX4 does with SET_ATTITUDE_TARGET's rates.
pub fn attitude_for_rate(
    q: &UnitQuaternion<f64>,
    w_sp: &[f64; 3],
    kp_per_s: &[f64; 3],
) -> UnitQuaternion<f64> {
    let mut e = Vector3::from_fn(|i, _| w_sp[i] / (2.0 * kp_per_s[i]));
    if e.norm() > 0.999 {
        e *= 0.999 / e.norm();
    }
    let w = (1.0 - e.norm_squared()).sqrt();
    q * UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, e.x, e.y, e.z))
}

/// Position, velocity and acceleration targets axis by axis (`None`: not given), and the yaw.
type Axes = ([Option<f64>; 3], [Option<f64>; 3], [Option<f64>; 3], f64);

/// SET_POSITION_TARGET_LOCAL_NED as PX4 reads it (mavlink_receiver.cpp,
/// `handle_message_set_position_target_local_ned`, and PositionControl's `_inputValid`): a field is
/// given unless its type_mask bit is set or it is NaN, one by one (so a NaN position with a finite
/// velocity is a velocity setpoint); every axis needs a position, velocity or acceleration, x and y
/// come in pairs; FORCE_SET with an acceleration is refused. `None`: refused (also for a frame
/// other than LOCAL_NED, an infinite or out-of-range value: |position| > 1 km, |velocity| >
/// 20 m/s, |acceleration| > 20 m/s^2). PX4 would publish a setpoint with an axis missing and then
/// fail in the position controller; this vehicle does not take it.
fn local_setpoint(s: &SET_POSITION_TARGET_LOCAL_NED_DATA) -> Option<Setpoint> {
    if s.coordinate_frame != MavFrame::MAV_FRAME_LOCAL_NED {
        return None;
    }
    let mask = s.type_mask.bits();
    // NED field, mask bit, range; NaN or masked -> None; infinite or out of range -> refused.
    let field = |v: f32, bit: u16, max: f64| -> Result<Option<f64>, ()> {
        let v = f64::from(v);
        if mask & (1 << bit) != 0 || v.is_nan() {
            Ok(None)
        } else if v.is_finite() && v.abs() <= max {
            Ok(Some(v))
        } else {
            Err(())
        }
    };
    let ned = |x: f32, y: f32, z: f32, bit0: u16, max: f64| -> Result<[Option<f64>; 3], ()> {
        let (n, e, d) = (field(x, bit0, max)?, field(y, bit0 + 1, max)?, field(z, bit0 + 2, max)?);
        // NED -> ENU: (east, north, up).
        Ok([e, n, d.map(|d| -d)])
    };
    let p = ned(s.x, s.y, s.z, 0, 1e3).ok()?;
    let v = ned(s.vx, s.vy, s.vz, 3, 20.0).ok()?;
    let a = ned(s.afx, s.afy, s.afz, 6, 20.0).ok()?;
    const FORCE_SET: u16 = 512;
    if mask & FORCE_SET != 0 && a.iter().any(Option::is_some) {
        return None;
    }
    let every_axis = (0..3).all(|i| p[i].is_some() || v[i].is_some() || a[i].is_some());
    let pairs = [p, v, a].iter().all(|q| q[0].is_some() == q[1].is_some());
    if !(every_axis && pairs) {
        return None;
    }
    let yaw = match field(s.yaw, 10, 1e3) {
        Ok(y) => y.map(yaw_ned_to_enu),
        Err(()) => return None,
    };
    Some(Setpoint::Local { p_W: p, v_W: v, a_W: a, yaw })
}

/// An ODOMETRY message (LOCAL_NED frame, BODY_FRD child: `vel` is the body-FRD velocity and
/// rate); unknown velocities are NaN, as MAVLink specifies.
fn odometry(
    t_us: u64,
    p_ned: &Vector3<f64>,
    q_nf: &UnitQuaternion<f64>,
    vel: Option<(&Vector3<f64>, &Vector3<f64>)>,
    est: MavEstimatorType,
) -> MavMessage {
    let nan = f32::NAN;
    let (v, w) = match vel {
        Some((v, w)) => {
            ([v.x as f32, v.y as f32, v.z as f32], [w.x as f32, w.y as f32, w.z as f32])
        }
        None => ([nan; 3], [nan; 3]),
    };
    let mut vc = [0.0f32; 21];
    if vel.is_none() {
        vc[0] = nan;
    }
    MavMessage::ODOMETRY(ODOMETRY_DATA {
        time_usec: t_us,
        x: p_ned.x as f32,
        y: p_ned.y as f32,
        z: p_ned.z as f32,
        q: quat_to_mavlink(q_nf),
        vx: v[0],
        vy: v[1],
        vz: v[2],
        rollspeed: w[0],
        pitchspeed: w[1],
        yawspeed: w[2],
        pose_covariance: [0.0; 21],
        velocity_covariance: vc,
        frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
        child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
        reset_counter: 0,
        estimator_type: est,
        quality: 100,
    })
}

/// The attitude whose body z axis is along the thrust vector `f_W` with yaw `yaw` (ENU), as PX4's
/// `bodyzToAttitude`.
pub fn attitude_from_thrust_and_yaw(f_W: &Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let z = if f_W.norm() > 1e-9 { f_W.normalize() } else { Vector3::z() };
    let y_c = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let mut x = y_c.cross(&z);
    if x.norm() < 1e-6 {
        x = Vector3::x();
    }
    let x = x.normalize();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle() -> SitlVehicle {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/cart-42kg.toml");
        let sc = uam_run::Scenario::from_file(std::path::Path::new(path)).unwrap();
        let setup = uam_run::runner::prepare(&sc).unwrap();
        SitlVehicle::new(&setup, InnerLoop::Dob, 197)
    }

    fn cmd(v: &mut SitlVehicle, c: MavCmd, p: [f32; 7]) -> MavResult {
        let m = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command: c,
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        });
        match &v.handle((255, 190), &m)[0].1 {
            MavMessage::COMMAND_ACK(a) => a.result,
            other => panic!("{other:?}"),
        }
    }

    fn pos_sp(v: &mut SitlVehicle, z_ned: f32) {
        let m = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            x: 0.0,
            y: 0.0,
            z: z_ned,
            yaw: core::f32::consts::FRAC_PI_2,
            type_mask: PositionTargetTypemask::from_bits_truncate(2552),
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        });
        v.handle((255, 190), &m);
    }

    fn run(v: &mut SitlVehicle, s: f64, mut each: impl FnMut(&mut SitlVehicle)) {
        let n = (s / v.dt_s()).round() as usize;
        for k in 0..n {
            if k % 20 == 0 {
                each(v);
            }
            v.step();
        }
    }

    /// Starts disarmed on the floor and stays there; the floor holds it.
    #[test]
    fn rests_on_the_floor_disarmed() {
        let mut v = vehicle();
        let z0 = v.sim().vehicle().q[2];
        run(&mut v, 2.0, |_| {});
        assert!(!v.armed());
        assert!((v.sim().vehicle().q[2] - z0).abs() < 1e-3, "{} {z0}", v.sim().vehicle().q[2]);
        assert!(v.sim().outcome().is_completed());
    }

    /// PX4's offboard rules: refused without a fresh setpoint; accepted after streaming; climbs to
    /// the setpoint; loss -> hold -> land -> auto-disarm on the ground.
    #[test]
    fn offboard_rules_take_off_loss_land_disarm() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off),
            MavResult::MAV_RESULT_TEMPORARILY_REJECTED
        );
        pos_sp(&mut v, -1.0);
        assert_eq!(cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        run(&mut v, 6.0, |v| pos_sp(v, -1.0));
        assert!((v.sim().vehicle().q[2] - 1.0).abs() < 0.1, "z = {}", v.sim().vehicle().q[2]);
        assert_eq!(v.mode(), FlightMode::Offboard);
        // Disarming in the air is refused without force.
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7]),
            MavResult::MAV_RESULT_DENIED
        );
        // Loss: 1 s -> hold.
        run(&mut v, 1.2, |_| {});
        assert_eq!(v.mode(), FlightMode::Hold);
        run(&mut v, 5.0, |_| {});
        assert_eq!(v.mode(), FlightMode::Land);
        run(&mut v, 6.0, |_| {});
        assert!(!v.armed(), "auto-disarmed after landing: {:?}", v.events);
        assert!(v.sim().vehicle().q[2] < 0.25, "on the floor: {}", v.sim().vehicle().q[2]);
    }

    /// Malformed setpoints are refused and counted, never obeyed; unknown commands are UNSUPPORTED.
    #[test]
    fn malformed_input_is_dropped_and_counted() {
        let mut v = vehicle();
        pos_sp(&mut v, f32::NAN);
        let bad_att = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [0.0, 0.0, 0.0, 0.0],
            thrust: 0.5,
            target_system: 1,
            ..Default::default()
        });
        v.handle((255, 190), &bad_att);
        let bad_thrust = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            thrust: 3.0,
            target_system: 1,
            ..Default::default()
        });
        v.handle((255, 190), &bad_thrust);
        assert_eq!(v.counters.rejected_content, 3);
        assert!(v.last_setpoint_t.is_none(), "no setpoint taken");
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_SERVO, [0.0; 7]),
            MavResult::MAV_RESULT_UNSUPPORTED
        );
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_ACTUATOR, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_DENIED
        );
    }

    fn local_sp(p: [f32; 3], v: [f32; 3], mask: u16) -> SET_POSITION_TARGET_LOCAL_NED_DATA {
        SET_POSITION_TARGET_LOCAL_NED_DATA {
            x: p[0],
            y: p[1],
            z: p[2],
            vx: v[0],
            vy: v[1],
            vz: v[2],
            yaw: f32::NAN,
            type_mask: PositionTargetTypemask::from_bits_truncate(mask),
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        }
    }

    /// PX4's reading of SET_POSITION_TARGET_LOCAL_NED: NaN fields are ignored one by one, like
    /// masked ones (mavlink_receiver.cpp), every axis needs a target and x, y come in pairs
    /// (PositionControl::_inputValid); NED -> ENU axis by axis.
    #[test]
    fn local_setpoints_ignore_nan_fields_one_by_one() {
        let nan = f32::NAN;
        // Nothing masked (mask 0): NaN position x, y with a velocity there, position z.
        let Some(Setpoint::Local { p_W, v_W, a_W, yaw }) =
            local_setpoint(&local_sp([nan, nan, -1.5], [0.3, 0.2, nan], 0))
        else {
            panic!("a velocity in x, y and a position in z is a valid setpoint")
        };
        assert_eq!(p_W, [None, None, Some(1.5)]);
        // NED (north 0.3, east 0.2) -> ENU (east 0.2, north 0.3).
        assert_eq!(v_W, [Some(f64::from(0.2f32)), Some(f64::from(0.3f32)), None]);
        // Acceleration fields are 0 (not NaN) and not masked: given, as PX4 reads them.
        assert_eq!(a_W, [Some(0.0), Some(0.0), Some(-0.0)]);
        assert_eq!(yaw, None, "NaN yaw: hold the current one");
        // The same with the acceleration masked out and velocity feed-forward under a position.
        let acc_ignored = 0b111 << 6;
        let Some(Setpoint::Local { p_W, v_W, a_W, .. }) =
            local_setpoint(&local_sp([1.0, 2.0, -1.0], [nan, nan, 0.5], acc_ignored))
        else {
            panic!()
        };
        assert_eq!(p_W, [Some(2.0), Some(1.0), Some(1.0)]);
        assert_eq!(v_W, [None, None, Some(-0.5)]);
        assert_eq!(a_W, [None; 3]);
        // Refused: every field NaN or masked; an axis without any target; x without y; an
        // infinite or out-of-range value; FORCE_SET with an acceleration; another frame.
        let all_masked = 0b1_1111_1111;
        assert!(local_setpoint(&local_sp([nan; 3], [nan; 3], acc_ignored)).is_none());
        assert!(local_setpoint(&local_sp([1.0; 3], [1.0; 3], all_masked)).is_none());
        assert!(local_setpoint(&local_sp([1.0, 1.0, nan], [nan; 3], acc_ignored)).is_none());
        assert!(local_setpoint(&local_sp([1.0, nan, -1.0], [nan; 3], acc_ignored)).is_none());
        assert!(
            local_setpoint(&local_sp([nan, nan, -1.0], [0.1, nan, nan], acc_ignored)).is_none()
        );
        let inf = f32::INFINITY;
        assert!(local_setpoint(&local_sp([inf, 0.0, -1.0], [nan; 3], acc_ignored)).is_none());
        assert!(local_setpoint(&local_sp([2e3, 0.0, -1.0], [nan; 3], acc_ignored)).is_none());
        assert!(
            local_setpoint(&local_sp([0.0, 0.0, -1.0], [30.0, 0.0, 0.0], acc_ignored)).is_none()
        );
        assert!(local_setpoint(&local_sp([0.0, 0.0, -1.0], [nan; 3], 512)).is_none());
        let mut body = local_sp([0.0, 0.0, -1.0], [nan; 3], acc_ignored);
        body.coordinate_frame = MavFrame::MAV_FRAME_BODY_NED;
        assert!(local_setpoint(&body).is_none());
    }

    /// A velocity setpoint given through NaN positions (nothing masked) is flown: climbs, then
    /// moves north at the asked speed.
    #[test]
    fn nan_position_with_velocity_is_flown_as_velocity() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        pos_sp(&mut v, -1.0);
        assert_eq!(cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off), MavResult::MAV_RESULT_ACCEPTED);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        run(&mut v, 5.0, |v| pos_sp(v, -1.0));
        let nan = f32::NAN;
        let m = MavMessage::SET_POSITION_TARGET_LOCAL_NED(local_sp(
            [nan, nan, -1.0],
            [0.5, 0.0, nan],
            0,
        ));
        run(&mut v, 4.0, |v| {
            v.handle((255, 190), &m);
        });
        let x = v.sim().vehicle();
        let w = x.attitude() * Vector3::new(x.v[0], x.v[1], x.v[2]);
        // North is ENU y.
        assert!((w.y - 0.5).abs() < 0.1 && w.x.abs() < 0.1, "velocity {w:?}");
        assert!((v.sim().vehicle().q[2] - 1.0).abs() < 0.1, "z = {}", v.sim().vehicle().q[2]);
        assert_eq!(v.counters.rejected_content, 0);
    }

    /// The stock inner loop's gains are PX4's defaults scaled to this vehicle: positive, finite,
    /// the integrator able to hold several N m on the pitch axis (the cart's push needs about 4).
    #[test]
    fn px4_defaults_in_vehicle_units() {
        let v = vehicle();
        let n = v.sim().setup().controller.nominal;
        let a = px4_default_attitude(&n);
        let all = a.rate_kp_per_s.iter().chain(&a.rate_ki_per_s2).chain(&a.kp_per_s);
        assert!(all.clone().all(|g| g.is_finite() && *g > 0.0), "{a:?}");
        let held_n_m = a.rate_integral_limit_rad_s2 * n.inertia_kg_m2[1];
        assert!(held_n_m > 1.5, "integrator holds {held_n_m} N m: {a:?}");
        // The paper's configuration validates with these gains.
        let p = SitlVehicle::inner_params(&v.sim().setup().controller, InnerLoop::Px4);
        assert_eq!(p.config.attitude, a);
    }

    /// Commands the dialect does not know are counted and answered when addressed to us.
    #[test]
    fn unknown_commands_are_answered_when_ours() {
        let mut v = vehicle();
        assert!(v.unknown_command(1));
        assert!(v.unknown_command(0));
        assert!(!v.unknown_command(7));
        assert_eq!(v.counters.unsupported_commands, 2);
        assert_eq!(v.counters.not_for_us, 1);
    }

    /// Telemetry: HEARTBEAT in PX4's encoding, attitude in NED/FRD (level, nose east = yaw 90 deg).
    #[test]
    fn telemetry_encodes_px4_conventions() {
        let mut v = vehicle();
        assert!(v.make_message(30).is_none(), "no attitude before the first estimate");
        run(&mut v, 0.1, |_| {});
        let Some(MavMessage::HEARTBEAT(h)) = v.make_message(0) else { panic!() };
        assert_eq!(h.custom_mode, FlightMode::Hold.custom_mode());
        assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
        let Some(MavMessage::ATTITUDE(a)) = v.make_message(30) else { panic!() };
        // (The estimate: motion capture's 0.1 deg noise.)
        assert!((a.yaw - core::f32::consts::FRAC_PI_2).abs() < 1e-2, "{a:?}");
        let out = v.telemetry();
        assert!(out.iter().any(|(_, m)| matches!(m, MavMessage::EXTENDED_SYS_STATE(_))));
    }

    /// The heartbeat cannot be switched off: SET_MESSAGE_INTERVAL for HEARTBEAT (id 0) is refused,
    /// and so is id -1 (which a saturating cast made 0); heartbeats keep coming (4 in 4 s).
    /// REQUEST_MESSAGE -1 is refused, not answered with a heartbeat.
    #[test]
    fn heartbeat_cannot_be_switched_off() {
        let mut v = vehicle();
        let smi = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
        for id in [0.0, -1.0, 0.5] {
            assert_eq!(
                cmd(&mut v, smi, [id, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
                MavResult::MAV_RESULT_DENIED,
                "id {id}"
            );
        }
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_REQUEST_MESSAGE, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_DENIED
        );
        // Another stream can still be stopped.
        assert_eq!(
            cmd(&mut v, smi, [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let mut beats = 0;
        let mut att = 0;
        run(&mut v, 4.0, |v| {
            for (_, m) in v.telemetry() {
                beats += usize::from(matches!(m, MavMessage::HEARTBEAT(_)));
                att += usize::from(matches!(m, MavMessage::ATTITUDE(_)));
            }
        });
        assert!(beats >= 4, "{beats} heartbeats in 4 s");
        assert_eq!(att, 0, "ATTITUDE stopped");
    }

    /// ODOMETRY's velocity is in its child frame BODY_FRD: the NED velocity of LOCAL_POSITION_NED
    /// rotated into the body (here yawed 90 deg: north velocity is body -y FRD... i.e. along the
    /// body axes, not NED's).
    #[test]
    fn odometry_velocity_is_in_body_frd() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        pos_sp(&mut v, -1.0);
        cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        run(&mut v, 4.0, |v| pos_sp(v, -1.0));
        let nan = f32::NAN;
        let m = MavMessage::SET_POSITION_TARGET_LOCAL_NED(local_sp(
            [nan, nan, -1.0],
            [0.5, 0.0, nan],
            0,
        ));
        run(&mut v, 3.0, |v| {
            v.handle((255, 190), &m);
        });
        let (Some(MavMessage::ODOMETRY(o)), Some(MavMessage::LOCAL_POSITION_NED(l))) =
            (v.make_message(331), v.make_message(32))
        else {
            panic!()
        };
        assert_eq!(o.child_frame_id, MavFrame::MAV_FRAME_BODY_FRD);
        let q = quat_from_mavlink(&o.q).unwrap();
        let v_ned = Vector3::new(l.vx, l.vy, l.vz).map(f64::from);
        let v_frd = q.inverse() * v_ned;
        let got = Vector3::new(o.vx, o.vy, o.vz).map(f64::from);
        assert!(v_ned.x > 0.3, "flying north: {v_ned}");
        assert!((got - v_frd).norm() < 1e-4, "{got} vs {v_frd}");
        // Nose east (yaw 90 deg): north is the body's left, FRD -y.
        assert!(got.y < -0.3, "{got}");
    }

    /// Switching the inner loop by its parameter logs the loop by the name `--inner-loop` takes
    /// (`px4`, `dob`), not a Rust identifier.
    #[test]
    fn inner_loop_switch_event_names_the_loop() {
        let mut v = vehicle();
        for (value, name) in [(0_i32, "px4"), (1, "dob")] {
            let m = MavMessage::PARAM_SET(PARAM_SET_DATA {
                // An integer parameter travels bytewise in the float (PX4's encoding).
                param_value: f32::from_bits(value as u32),
                target_system: 1,
                target_component: 1,
                param_id: "UAM_ATT_CTRL".into(),
                param_type: MavParamType::MAV_PARAM_TYPE_INT32,
            });
            let _ = v.handle((255, 190), &m);
            let (_, last) = v.events.last().unwrap();
            assert_eq!(last, &format!("inner loop {name}"), "{:?}", v.events);
        }
        assert_eq!((InnerLoop::Px4.name(), InnerLoop::Dob.name()), ("px4", "dob"));
    }

    /// Network input cannot grow the event list without bound: 5000 refused offboard requests
    /// keep at most MAX_EVENTS events and count the rest.
    #[test]
    fn events_are_bounded() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for _ in 0..5000 {
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off);
        }
        assert!(v.events.len() <= MAX_EVENTS);
        assert_eq!(v.counters.offboard_refused, 5000);
        assert!(v.counters.events_dropped >= 5000 - MAX_EVENTS as u64);
    }

    /// A test flight that touches the structure outside any push (a velocity setpoint into the
    /// cart) and then flies an attitude setpoint away from it for longer than the lost-contact
    /// limit (2 s): the touch is not the task's first contact, so no loss-of-control rule
    /// judges that flight, and the vehicle holds the commanded 0.1 rad roll, armed. (Counting
    /// the touch as the first contact judged the attitude flight as a push: lost contact after
    /// 2 s, and the motors cut.)
    #[test]
    fn attitude_setpoint_after_touching_the_structure_is_flown() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        pos_sp(&mut v, -1.2);
        assert_eq!(cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off), MavResult::MAV_RESULT_ACCEPTED);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        run(&mut v, 5.0, |v| pos_sp(v, -1.2));
        // East (ENU +x) at 0.3 m/s into the cart's face, 0.17 m ahead of the pad.
        let nan = f32::NAN;
        let east = MavMessage::SET_POSITION_TARGET_LOCAL_NED(local_sp(
            [nan, nan, -1.2],
            [0.0, 0.3, nan],
            0,
        ));
        run(&mut v, 2.0, |v| {
            v.handle((255, 190), &east);
        });
        assert!(v.sim().log().rows.iter().any(|r| r.in_contact == 1), "the pad touched the cart");
        run(&mut v, 3.0, |v| pos_sp(v, -1.2));
        let hover = v.param("MPC_THR_HOVER");
        let (roll, yaw_ned) = (0.1_f64, core::f64::consts::FRAC_PI_2);
        let (cr, sr, cy, sy) =
            ((roll / 2.0).cos(), (roll / 2.0).sin(), (yaw_ned / 2.0).cos(), (yaw_ned / 2.0).sin());
        let att = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [(cr * cy) as f32, (sr * cy) as f32, (sr * sy) as f32, (cr * sy) as f32],
            thrust: (hover / roll.cos()) as f32,
            target_system: 1,
            type_mask: AttitudeTargetTypemask::from_bits_truncate(7),
            ..Default::default()
        });
        run(&mut v, 2.5, |v| {
            v.handle((255, 190), &att);
        });
        assert!(v.armed(), "{:?}", v.events);
        assert!(v.sim().outcome().is_completed(), "{:?}", v.sim().outcome());
        let MavMessage::ATTITUDE(a) = v.make_message(30).unwrap() else { panic!() };
        assert!((f64::from(a.roll) - roll).abs() < 0.04, "estimated roll {}", a.roll);
        let r = euler_zyx(&v.sim().vehicle().attitude())[0];
        assert!((r - roll).abs() < 0.04, "true roll {r}");
    }

    /// A body-rate setpoint (attitude ignored) is flown by the rate controller: a yaw-rate-only
    /// setpoint (roll and pitch rates ignored, bits 0-1) turns the vehicle at that rate.
    #[test]
    fn body_rate_setpoints_feed_the_rate_controller() {
        let mut v = vehicle();
        let off = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        pos_sp(&mut v, -1.0);
        cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, off);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        run(&mut v, 4.0, |v| pos_sp(v, -1.0));
        let hover = v.param("MPC_THR_HOVER") as f32;
        // FRD yaw rate +0.5 rad/s (clockwise from above: ENU yaw decreases).
        let m = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            body_yaw_rate: 0.5,
            body_roll_rate: 3.0,
            thrust: hover,
            target_system: 1,
            type_mask: AttitudeTargetTypemask::from_bits_truncate(128 | 1 | 2),
            ..Default::default()
        });
        let yaw0 = euler_zyx(&v.sim().vehicle().attitude())[2];
        run(&mut v, 1.0, |v| {
            v.handle((255, 190), &m);
        });
        let w = v.sim().vehicle().v;
        assert!((w[5] + 0.5).abs() < 0.1, "FLU yaw rate {}", w[5]);
        assert!(w[3].abs() < 0.2, "roll rate ignored (bit 0): {}", w[3]);
        let yaw1 = euler_zyx(&v.sim().vehicle().attitude())[2];
        assert!(yaw1 < yaw0 - 0.3, "{yaw0} -> {yaw1}");
        assert_eq!(v.counters.rejected_content, 0);
    }
}
