//! `uam fly`'s companion-computer logic as a state machine without I/O: messages in
//! ([`Companion::handle`]), messages out ([`Companion::poll`]), on a clock the caller gives (the
//! monotonic clock in `uam fly`, simulated time in a rehearsal).
//!
//! The flight: wait for an autopilot's heartbeat (component 1; its system is then the only one
//! listened to), ask for odometry at the motion-capture rate, read MPC_THR_HOVER, wait for the
//! vehicle's odometry and the structure's pose, stream position setpoints, switch to offboard,
//! arm, take off to the scenario's initial pose (a 0.5 m/s ramp, then 3 s of hover), run the
//! scenario's task with the position side of the paper's controller at its loop rate (attitude +
//! thrust by SET_ATTITUDE_TARGET, the arm by MAV_CMD_DO_SET_ACTUATOR), back away, land and wait
//! for the disarm. Failsafes: odometry or structure pose older than `stale_s`, or a setpoint that
//! would be non-finite or out of limits -> stop pushing, back off, hold, land; the reason is the
//! result.
//!
//! The task is clocked by the vehicle: tick k is due when the vehicle's time (the newest
//! odometry's time stamp, carried on by the clock since it arrived for at most two odometry
//! periods) reaches the task's start plus k periods; a tick more than a period late skips the
//! ticks it missed.

#![allow(non_snake_case)]

use nalgebra::{UnitQuaternion, Vector3};
use uam_control::{Controller, FlightController, PositionMeasurement, SurfaceMeasurement};
use uam_mavlink::frames::{
    ThrustScale, attitude_enu_flu_to_ned_frd, attitude_ned_frd_to_enu_flu, enu_to_ned, ned_to_enu,
    quat_from_mavlink, quat_to_mavlink, time_boot_ms, yaw_enu_to_ned,
};
use uam_mavlink::mavlink::MavHeader;
use uam_mavlink::mavlink::dialects::common::*;
use uam_mavlink::px4::{ACTUATOR_RANGE_RAD, MAIN_OFFBOARD};
use uam_run::estimator::{com_and_pad_W, euler_zyx, surface_target};
use uam_run::runner::Setup;

/// The autopilot's component id.
pub const AUTOPILOT: u8 = 1;
/// The companion's component id (MAV_COMP_ID_ONBOARD_COMPUTER).
pub const COMPANION: u8 = 191;
/// The companion's system id: the vehicle's own (PX4 counts an onboard controller's heartbeat
/// and offboard setpoints from its own system; the default vehicle is system 1).
pub const COMPANION_SYSTEM: u8 = 1;

/// A pose received in an ODOMETRY message.
#[derive(Debug, Clone, Copy)]
struct Pose {
    p_W: Vector3<f64>,
    q_WB: UnitQuaternion<f64>,
    t_us: u64,
    /// When it arrived (the companion's clock) \[s\].
    rx_s: f64,
}

/// One row of the fly log (what the companion measured and sent).
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct Row {
    /// Companion clock \[s\].
    pub t_s: f64,
    /// Phase of the flight.
    pub phase: &'static str,
    /// Odometry position \[m\] (ENU).
    pub p_x_m: f64,
    /// Odometry position \[m\].
    pub p_y_m: f64,
    /// Odometry position \[m\].
    pub p_z_m: f64,
    /// Odometry attitude \[rad\].
    pub roll_rad: f64,
    /// Odometry attitude \[rad\].
    pub pitch_rad: f64,
    /// Odometry attitude \[rad\].
    pub yaw_rad: f64,
    /// Age of the odometry \[s\].
    pub odometry_age_s: f64,
    /// Structure pose \[m\].
    pub structure_x_m: f64,
    /// Structure pose \[m\].
    pub structure_y_m: f64,
    /// Structure yaw \[rad\].
    pub structure_yaw_rad: f64,
    /// Age of the structure pose \[s\].
    pub structure_age_s: f64,
    /// Pad from the measured pose \[m\].
    pub pe_x_m: f64,
    /// CoM from the measured pose \[m\].
    pub pc_x_m: f64,
    /// Attitude reference \[rad\].
    pub roll_ref_rad: f64,
    /// Attitude reference \[rad\].
    pub pitch_ref_rad: f64,
    /// Attitude reference \[rad\].
    pub yaw_ref_rad: f64,
    /// Thrust \[N\].
    pub thrust_n: f64,
    /// Normalized thrust sent.
    pub thrust_normalized: f64,
    /// Joint reference \[rad\].
    pub theta1_ref_rad: f64,
    /// Joint reference \[rad\].
    pub theta2_ref_rad: f64,
    /// Force-correction `delta` \[m\].
    pub delta_m: f64,
    /// Horizontal DOB estimate \[m/s^2\].
    pub d_u_hat_x_m_s2: f64,
    /// Reference phase.
    pub ref_phase: u8,
    /// The vehicle's time at the tick (task rows) \[s\].
    pub vehicle_t_s: f64,
    /// Ticks skipped so far.
    pub ticks_skipped: u64,
}

/// How far short of the face's touching point the measured pad centre may be and count as
/// touching it (the heading rule's first contact) \[m\].
const TOUCH_M: f64 = 0.01;

/// The phases of the flight.
#[derive(Debug, Clone, PartialEq)]
enum Phase {
    WaitHeartbeat,
    SetInterval,
    ReadHover,
    WaitPoses,
    Stream,
    Offboard,
    Arm,
    Takeoff,
    Task,
    BackOff,
    Land,
    WaitDisarm,
    ForceDisarm,
    Done,
}

/// A command waiting for its ACK: sent up to three times, one second apart.
#[derive(Debug, Clone, Copy)]
struct Pending {
    cmd: MavCmd,
    tries: u32,
    sent_s: f64,
}

/// Counters of what the companion ignored.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct CompanionCounters {
    /// Messages from another system than the vehicle's (after the first heartbeat).
    pub foreign_system: u64,
    /// ODOMETRY from a component that is neither the autopilot nor the structure's bridge.
    pub foreign_component: u64,
}

/// The companion (see the module documentation).
pub struct Companion {
    setup: Setup,
    structure_component: u8,
    stale_s: f64,
    phase: Phase,
    phase_t0_s: f64,
    target_system: Option<u32>,
    vehicle: Option<Pose>,
    structure: Option<Pose>,
    heartbeat: Option<(f64, u32, bool)>,
    landed: Option<MavLandedState>,
    acks: Vec<(MavCmd, MavResult)>,
    hover: Option<f64>,
    pending: Option<Pending>,
    keepalive: Option<MavMessage>,
    last_keepalive_s: f64,
    last_heartbeat_sent_s: Option<f64>,
    ctrl: Box<dyn FlightController>,
    data: uam_model::Data,
    joints: [f64; 2],
    push_yaw: f64,
    scale: Option<ThrustScale>,
    v0: Vector3<f64>,
    climb_s: f64,
    task_t0_s: f64,
    k: u64,
    /// The tick the position loop last ran on.
    last_tick: Option<u64>,
    n_ticks: u64,
    skipped: u64,
    back_target: Vector3<f64>,
    back_m: f64,
    failsafe: Option<String>,
    /// The first loss of control the companion saw in the vehicle's own odometry (its tilt over
    /// `end.max_tilt_deg`, or its heading over `end.max_heading_error_deg` off the push's yaw
    /// reference while pushing): the flight's result is an error whatever follows.
    lost_control: Option<String>,
    /// The measured pad has reached the face (the heading rule applies from then on).
    touched: bool,
    result: Option<Result<(), String>>,
    out: Vec<MavMessage>,
    /// What was ignored.
    pub counters: CompanionCounters,
    /// The log (one row per take-off, back-off and landing pass and per task tick).
    pub rows: Vec<Row>,
    /// Messages for the operator (what `uam fly` prints), with the clock.
    pub notes: Vec<(f64, String)>,
}

impl Companion {
    /// A companion for a prepared scenario; `structure_component` sends the structure's pose,
    /// `stale_s` is the failsafe's largest age of odometry and structure pose.
    pub fn new(setup: &Setup, structure_component: u8, stale_s: f64) -> Self {
        let ctrl: Box<dyn FlightController> = match &setup.scenario.custom_controller {
            Some(c) => c.build(setup),
            None => Box::new(Controller::new(setup.controller)),
        };
        Self::with_controller(setup, ctrl, structure_component, stale_s)
    }

    /// [`Companion::new`] flying `ctrl`'s position loop (the autopilot flies its attitude and
    /// thrust setpoints; its attitude loop is not called).
    pub fn with_controller(
        setup: &Setup,
        ctrl: Box<dyn FlightController>,
        structure_component: u8,
        stale_s: f64,
    ) -> Self {
        let sc = &setup.scenario;
        Self {
            setup: setup.clone(),
            structure_component,
            stale_s,
            phase: Phase::WaitHeartbeat,
            phase_t0_s: 0.0,
            target_system: None,
            vehicle: None,
            structure: None,
            heartbeat: None,
            landed: None,
            acks: Vec::new(),
            hover: None,
            pending: None,
            keepalive: None,
            last_keepalive_s: f64::NEG_INFINITY,
            last_heartbeat_sent_s: None,
            ctrl,
            data: uam_model::Data::new(),
            joints: [0.0; 2],
            push_yaw: sc.yaw0_rad,
            scale: None,
            v0: Vector3::zeros(),
            climb_s: 0.0,
            task_t0_s: 0.0,
            k: 0,
            last_tick: None,
            n_ticks: (sc.duration_s / sc.timing.position_period_s).round() as u64,
            skipped: 0,
            back_target: Vector3::zeros(),
            back_m: 0.5,
            failsafe: None,
            lost_control: None,
            touched: false,
            result: None,
            out: Vec::new(),
            counters: CompanionCounters::default(),
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// The flight's result once it is over: `Ok` after landing and disarming, `Err` with the
    /// reason (after the failsafe's back-off, hold and landing, or when it could not start).
    pub fn result(&self) -> Option<&Result<(), String>> {
        self.result.as_ref()
    }

    /// The system listened to (the first autopilot heartbeat's).
    pub fn target_system(&self) -> Option<u32> {
        self.target_system
    }

    /// Whether the task (the push) is running.
    pub fn in_task(&self) -> bool {
        self.phase == Phase::Task
    }

    /// Ticks of the task done and skipped.
    pub fn ticks(&self) -> (u64, u64) {
        (self.k, self.skipped)
    }

    /// A received message, at `now_s`. Only the vehicle's system is listened to: the first
    /// heartbeat of an autopilot (component 1) fixes it; everything from another system is
    /// counted and dropped.
    pub fn handle(&mut self, h: &MavHeader, m: &MavMessage, now_s: f64) {
        let sys = h.system_id;
        match self.target_system {
            None => {
                if let MavMessage::HEARTBEAT(hb) = m
                    && h.component_id == AUTOPILOT
                    && hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                {
                    self.target_system = Some(sys);
                } else {
                    return;
                }
            }
            Some(t) if t != sys => {
                self.counters.foreign_system += 1;
                return;
            }
            Some(_) => {}
        }
        match m {
            MavMessage::HEARTBEAT(hb) if h.component_id == AUTOPILOT => {
                let armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.heartbeat = Some((now_s, hb.custom_mode, armed));
            }
            MavMessage::EXTENDED_SYS_STATE(s) if h.component_id == AUTOPILOT => {
                self.landed = Some(s.landed_state)
            }
            MavMessage::COMMAND_ACK(a) if h.component_id == AUTOPILOT => {
                self.acks.push((a.command, a.result))
            }
            MavMessage::PARAM_VALUE(p) if h.component_id == AUTOPILOT => {
                let id = p.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_string();
                if id == "MPC_THR_HOVER" {
                    self.hover = Some(f64::from(p.param_value));
                }
            }
            MavMessage::ODOMETRY(o) => {
                let p = Vector3::new(o.x, o.y, o.z).map(f64::from);
                let Some(q) = quat_from_mavlink(&o.q) else { return };
                if !p.iter().all(|c| c.is_finite() && c.abs() < 1e4) {
                    return;
                }
                let pose = Pose {
                    p_W: ned_to_enu(&p),
                    q_WB: attitude_ned_frd_to_enu_flu(&q),
                    t_us: o.time_usec,
                    rx_s: now_s,
                };
                let slot = if h.component_id == AUTOPILOT {
                    &mut self.vehicle
                } else if h.component_id == self.structure_component {
                    &mut self.structure
                } else {
                    self.counters.foreign_component += 1;
                    return;
                };
                if slot.is_none_or(|s| s.t_us < pose.t_us) {
                    *slot = Some(pose);
                }
            }
            _ => {}
        }
    }

    fn send(&mut self, m: MavMessage) {
        self.out.push(m);
    }

    fn note(&mut self, now_s: f64, what: String) {
        self.notes.push((now_s, what));
    }

    fn target(&self) -> u8 {
        self.target_system.map_or(1, |s| s.min(255) as u8)
    }

    fn enter(&mut self, p: Phase, now_s: f64) {
        self.phase = p;
        self.phase_t0_s = now_s;
    }

    fn ages(&self, now_s: f64) -> (f64, f64) {
        let age = |p: &Option<Pose>| p.map_or(f64::INFINITY, |p| now_s - p.rx_s);
        (age(&self.vehicle), age(&self.structure))
    }

    /// A command, sent until acknowledged (three tries, one second apart): `None` while waiting,
    /// then the result (`None` inside: no ACK).
    fn command(&mut self, now_s: f64, cmd: MavCmd, p: [f32; 7]) -> Option<Option<MavResult>> {
        if let Some(pd) = self.pending.filter(|pd| pd.cmd == cmd) {
            if let Some(r) = self.acks.iter().find(|a| a.0 == cmd).map(|a| a.1) {
                self.pending = None;
                self.acks.clear();
                return Some(Some(r));
            }
            if now_s - pd.sent_s < 1.0 {
                return None;
            }
            if pd.tries >= 3 {
                self.pending = None;
                return Some(None);
            }
        }
        let tries = self.pending.filter(|pd| pd.cmd == cmd).map_or(0, |pd| pd.tries);
        self.acks.clear();
        self.pending = Some(Pending { cmd, tries: tries + 1, sent_s: now_s });
        let t = self.target();
        self.send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command: cmd,
            target_system: t,
            target_component: AUTOPILOT,
            confirmation: (tries) as u8,
        }));
        None
    }

    fn position_setpoint(&self, now_s: f64, p_W: &Vector3<f64>, yaw: f64) -> MavMessage {
        let n = enu_to_ned(p_W);
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: time_boot_ms(now_s),
            x: n.x as f32,
            y: n.y as f32,
            z: n.z as f32,
            yaw: yaw_enu_to_ned(yaw) as f32,
            type_mask: PositionTargetTypemask::from_bits_truncate(2552),
            target_system: self.target(),
            target_component: AUTOPILOT,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        })
    }

    fn actuators(&mut self, j: [f64; 2]) {
        let v = |a: f64| (a / ACTUATOR_RANGE_RAD).clamp(-1.0, 1.0) as f32;
        let t = self.target();
        self.send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: v(j[0]),
            param2: v(j[1]),
            param3: f32::NAN,
            param4: f32::NAN,
            param5: f32::NAN,
            param6: f32::NAN,
            param7: 0.0,
            command: MavCmd::MAV_CMD_DO_SET_ACTUATOR,
            target_system: t,
            target_component: AUTOPILOT,
            confirmation: 0,
        }));
    }

    fn row(&self, now_s: f64, phase: &'static str) -> Row {
        let (av, as_) = self.ages(now_s);
        let mut r =
            Row { t_s: now_s, phase, odometry_age_s: av, structure_age_s: as_, ..Row::default() };
        if let Some(v) = self.vehicle {
            let e = euler_zyx(&v.q_WB);
            (r.p_x_m, r.p_y_m, r.p_z_m) = (v.p_W.x, v.p_W.y, v.p_W.z);
            (r.roll_rad, r.pitch_rad, r.yaw_rad) = (e[0], e[1], e[2]);
        }
        if let Some(s) = self.structure {
            r.structure_x_m = s.p_W.x;
            r.structure_y_m = s.p_W.y;
            r.structure_yaw_rad = euler_zyx(&s.q_WB)[2];
        }
        r
    }

    fn vehicle_time(&self, now_s: f64) -> Option<f64> {
        let carry_max = 2.0 / self.setup.sensors.mocap_vehicle.rate_hz;
        self.vehicle.map(|v| v.t_us as f64 * 1e-6 + (now_s - v.rx_s).clamp(0.0, carry_max))
    }

    fn finish_with(&mut self, now_s: f64, r: Result<(), String>) {
        let lost = self.lost_control.take();
        if lost.is_some() && self.failsafe.as_deref() == lost.as_deref() {
            self.failsafe = None;
        }
        let r = match (r, self.failsafe.take()) {
            (Ok(()), Some(reason)) => Err(format!("failsafe (landed): {reason}")),
            (Err(e), Some(reason)) => Err(format!("failsafe: {reason}; then: {e}")),
            (r, None) => r,
        };
        let r = match (r, lost) {
            (Ok(()), Some(l)) => Err(format!("{l}; then landed and disarmed")),
            (Err(e), Some(l)) => Err(format!("{l}; then: {e}")),
            (r, None) => r,
        };
        let done = match &r {
            Ok(()) => "done: ok".to_string(),
            Err(e) => format!("done: {e}"),
        };
        self.note(now_s, done);
        self.result = Some(r);
        self.keepalive = None;
        self.enter(Phase::Done, now_s);
    }

    /// The failsafe: stop pushing, back off, hold, land; the reason becomes the result.
    fn start_failsafe(&mut self, now_s: f64, reason: String, back_m: f64) {
        self.note(now_s, format!("failsafe: {reason}"));
        self.failsafe = Some(reason);
        self.start_back_off(now_s, back_m);
    }

    fn start_back_off(&mut self, now_s: f64, back_m: f64) {
        self.actuators([0.0, 0.0]);
        self.back_m = back_m;
        let Some(v) = self.vehicle else {
            self.finish_with(now_s, Err("no odometry".into()));
            return;
        };
        let yaw = euler_zyx(&v.q_WB)[2];
        let py = self.push_yaw;
        self.back_target = v.p_W - Vector3::new(py.cos(), py.sin(), 0.0) * back_m;
        self.keepalive = Some(self.position_setpoint(now_s, &self.back_target.clone(), yaw));
        self.enter(Phase::BackOff, now_s);
    }

    /// The messages to send at `now_s` (call often: at least every few milliseconds).
    pub fn poll(&mut self, now_s: f64) -> Vec<MavMessage> {
        if self.phase != Phase::Done {
            self.run_phase(now_s);
        }
        if self.last_heartbeat_sent_s.is_none_or(|t| now_s - t >= 1.0) {
            self.last_heartbeat_sent_s = Some(now_s);
            self.send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        if let Some(k) = &self.keepalive
            && now_s - self.last_keepalive_s >= 0.02
        {
            let k = k.clone();
            self.last_keepalive_s = now_s;
            self.send(k);
        }
        std::mem::take(&mut self.out)
    }

    /// The loss-of-control rule on the vehicle's own odometry, from the task's start to the end
    /// of the flight: its tilt above the scenario's `end.max_tilt_deg` (the rule `uam run` ends a
    /// run with). During the task it starts the failsafe; later (back-off, landing) the flight's
    /// result becomes an error whatever follows. Times are the task's (`uam run`'s clock).
    fn judge_tilt(&mut self, now_s: f64) {
        if self.lost_control.is_some()
            || !matches!(
                self.phase,
                Phase::Task | Phase::BackOff | Phase::Land | Phase::WaitDisarm | Phase::ForceDisarm
            )
        {
            return;
        }
        let Some(v) = self.vehicle else { return };
        let limit_deg = self.setup.scenario.end.max_tilt_deg;
        if let Some(tilt_deg) =
            uam_run::sim::tilt_exceeded_deg(uam_run::sim::r22(&v.q_WB), limit_deg)
        {
            let t = self.vehicle_time(now_s).unwrap_or(now_s) - self.task_t0_s;
            self.lose_control(
                now_s,
                format!(
                    "loss of control: tilt {tilt_deg:.1} deg (limit {limit_deg} deg) at t = {t:.2} s"
                ),
            );
        }
    }

    /// Records the first loss of control; during the task the failsafe starts.
    fn lose_control(&mut self, now_s: f64, reason: String) {
        self.lost_control = Some(reason.clone());
        if self.phase == Phase::Task {
            self.start_failsafe(now_s, reason, 0.5);
        } else {
            self.note(now_s, reason);
        }
    }

    fn run_phase(&mut self, now: f64) {
        self.judge_tilt(now);
        if self.phase == Phase::Done {
            return;
        }
        let dt_phase = now - self.phase_t0_s;
        let sc = self.setup.scenario.clone();
        match self.phase {
            Phase::WaitHeartbeat => {
                if self.heartbeat.is_some() {
                    self.note(now, "vehicle's heartbeat".into());
                    self.enter(Phase::SetInterval, now);
                } else if dt_phase > 15.0 {
                    self.finish_with(
                        now,
                        Err("no heartbeat from an autopilot (component 1) within 15 s".into()),
                    );
                }
            }
            Phase::SetInterval => {
                let interval_us = (1e6 / self.setup.sensors.mocap_vehicle.rate_hz) as f32;
                let p = [331.0, interval_us, 0.0, 0.0, 0.0, 0.0, 0.0];
                if self.command(now, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, p).is_some() {
                    self.hover = None;
                    let t = self.target();
                    self.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                        param_index: -1,
                        target_system: t,
                        target_component: AUTOPILOT,
                        param_id: "MPC_THR_HOVER".into(),
                    }));
                    self.enter(Phase::ReadHover, now);
                }
            }
            Phase::ReadHover => {
                if self.hover.is_some() || dt_phase > 3.0 {
                    let nominal = self.setup.controller.nominal;
                    let t_max: f64 = nominal.rotors.iter().map(|r| r.thrust_max_n).sum();
                    let hover = self
                        .hover
                        .unwrap_or_else(|| nominal.mass_kg * uam_model::GRAVITY_M_S2 / t_max);
                    if self.hover.is_none() {
                        self.note(
                            now,
                            "MPC_THR_HOVER not read; using the nominal m g / T_max".into(),
                        );
                    }
                    match ThrustScale::new(nominal.mass_kg, uam_model::GRAVITY_M_S2, hover) {
                        Some(s) => {
                            self.scale = Some(s);
                            self.enter(Phase::WaitPoses, now);
                        }
                        None => self.finish_with(
                            now,
                            Err(format!("MPC_THR_HOVER = {hover}: allowed (0, 1)")),
                        ),
                    }
                }
            }
            Phase::WaitPoses => {
                if let (Some(v), Some(_)) = (self.vehicle, self.structure) {
                    self.v0 = v.p_W;
                    self.keepalive = Some(self.position_setpoint(now, &v.p_W, sc.yaw0_rad));
                    self.enter(Phase::Stream, now);
                } else if dt_phase > 5.0 {
                    let c = self.structure_component;
                    self.finish_with(
                        now,
                        Err(format!(
                            "no odometry (autopilot) or structure pose (component {c}) within 5 s"
                        )),
                    );
                }
            }
            Phase::Stream => {
                // Setpoints stream before offboard (PX4 refuses the switch otherwise).
                if dt_phase >= 1.0 {
                    self.enter(Phase::Offboard, now);
                }
            }
            Phase::Offboard => {
                let p = [1.0, f32::from(MAIN_OFFBOARD), 0.0, 0.0, 0.0, 0.0, 0.0];
                match self.command(now, MavCmd::MAV_CMD_DO_SET_MODE, p) {
                    None => {}
                    Some(Some(MavResult::MAV_RESULT_ACCEPTED)) => self.enter(Phase::Arm, now),
                    Some(r) => {
                        self.finish_with(now, Err(format!("offboard refused: {}", answer(r))))
                    }
                }
            }
            Phase::Arm => {
                let p = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
                match self.command(now, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, p) {
                    None => {}
                    Some(Some(MavResult::MAV_RESULT_ACCEPTED)) => {
                        let p_init = Vector3::from(sc.p_WB0_m);
                        self.climb_s = ((p_init - self.v0).norm() / 0.5).max(1.0);
                        self.enter(Phase::Takeoff, now);
                    }
                    Some(r) => self.finish_with(now, Err(format!("arming refused: {}", answer(r)))),
                }
            }
            Phase::Takeoff => {
                // A ramp of position setpoints at 0.5 m/s, then 3 s of hover.
                let p_init = Vector3::from(sc.p_WB0_m);
                let s = (dt_phase / self.climb_s).min(1.0);
                let p = self.v0 + (p_init - self.v0) * s;
                self.keepalive = Some(self.position_setpoint(now, &p, sc.yaw0_rad));
                if self.rows.last().is_none_or(|r| now - r.t_s >= 0.02) {
                    let r = self.row(now, "takeoff");
                    self.rows.push(r);
                }
                let (av, _) = self.ages(now);
                if av > self.stale_s {
                    self.start_failsafe(
                        now,
                        format!("odometry {av:.3} s old during take-off"),
                        0.0,
                    );
                } else if dt_phase >= self.climb_s + 3.0 {
                    self.keepalive = None;
                    match self.vehicle_time(now) {
                        Some(t) => {
                            self.task_t0_s = t;
                            self.k = 0;
                            self.last_tick = None;
                            self.note(now, format!("task started ({} ticks)", self.n_ticks));
                            self.enter(Phase::Task, now);
                        }
                        None => self.finish_with(now, Err("no odometry".into())),
                    }
                }
            }
            Phase::Task => self.task(now),
            Phase::BackOff => {
                if self.rows.last().is_none_or(|r| now - r.t_s >= 0.02) {
                    let r = self.row(now, "back-off");
                    self.rows.push(r);
                }
                if dt_phase >= 3.0 {
                    self.enter(Phase::Land, now);
                }
            }
            Phase::Land => {
                let p = [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN];
                match self.command(now, MavCmd::MAV_CMD_NAV_LAND, p) {
                    None => {}
                    Some(Some(MavResult::MAV_RESULT_ACCEPTED)) => {
                        self.keepalive = None;
                        self.enter(Phase::WaitDisarm, now);
                    }
                    Some(r) => {
                        self.keepalive = None;
                        self.finish_with(now, Err(format!("land refused: {}", answer(r))))
                    }
                }
            }
            Phase::WaitDisarm => {
                if self.rows.last().is_none_or(|r| now - r.t_s >= 0.02) {
                    let r = self.row(now, "land");
                    self.rows.push(r);
                }
                let disarmed = self.heartbeat.is_some_and(|h| !h.2);
                if disarmed {
                    self.note(now, "landed and disarmed".into());
                    self.finish_with(now, Ok(()));
                } else if dt_phase > 30.0 {
                    if self.landed == Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND) {
                        self.enter(Phase::ForceDisarm, now);
                    } else {
                        self.finish_with(
                            now,
                            Err("not disarmed 30 s after the land command".into()),
                        );
                    }
                }
            }
            Phase::ForceDisarm => {
                let _ = self.command(now, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7]);
                if self.heartbeat.is_some_and(|h| !h.2) {
                    self.finish_with(now, Ok(()));
                } else if dt_phase > 3.0 {
                    self.finish_with(now, Err("not disarmed 30 s after the land command".into()));
                }
            }
            Phase::Done => {}
        }
    }

    /// One pass of the task: a tick when the vehicle's time has reached the next one.
    fn task(&mut self, now: f64) {
        let h = self.setup.scenario.timing.position_period_s;
        if self.k >= self.n_ticks {
            self.note(
                now,
                format!("task done ({} of {} ticks skipped)", self.skipped, self.n_ticks),
            );
            self.start_back_off(now, 0.5);
            return;
        }
        let (av, as_) = self.ages(now);
        if av > self.stale_s || as_ > self.stale_s {
            let limit = self.stale_s;
            self.start_failsafe(
                now,
                format!(
                    "stale input while pushing: odometry {av:.3} s, structure pose {as_:.3} s old (limit {limit} s)"
                ),
                0.5,
            );
            return;
        }
        let due = self.task_t0_s + self.k as f64 * h;
        let Some(t_v) = self.vehicle_time(now).filter(|t| *t >= due) else { return };
        let late = ((t_v - due) / h).floor();
        if late >= 1.0 {
            let n = (late as u64).min(self.n_ticks - 1 - self.k);
            self.skipped += n;
            self.k += n;
        }
        let (Some(v), Some(s)) = (self.vehicle, self.structure) else { return };
        let setup = &self.setup;
        let pad_r = setup.robot.end_effector().pad_radius_m;
        let (p_c, p_e) =
            com_and_pad_W(&setup.nominal_robot, &mut self.data, &v.p_W, &v.q_WB, &self.joints);
        let s_state = setup.structure.state_from_pose(&s.p_W, &s.q_WB);
        let (p_s, yaw_s) = surface_target(&setup.structure, &s_state, pad_r);
        self.push_yaw = yaw_s;
        // The altitude DOB's applied thrust: on `uam run`'s schedule the attitude ticks since the
        // last position tick feed it the collective through the nominal rotor lag; here the
        // autopilot's attitude loop flies the thrust sent, so the same periods are fed that thrust
        // (taken as applied at once, the DOB reads the rotors' lag as an altitude disturbance: the
        // cart rehearsal pushed 6-11 % less than `uam run`).
        if let Some(k0) = self.last_tick {
            let (ps, as_) = (self.setup.position_steps, self.setup.attitude_steps.max(1));
            let n = (self.k * ps).div_ceil(as_) - (k0 * ps).div_ceil(as_);
            let thrust_n = self.ctrl.last_position_output().thrust_n;
            for _ in 0..n {
                self.ctrl.note_collective_command(thrust_n);
            }
        }
        self.last_tick = Some(self.k);
        let out = self.ctrl.position_tick(&PositionMeasurement {
            t_s: t_v - self.task_t0_s,
            p_WC: p_c.into(),
            p_WE: p_e.into(),
            euler_rad: euler_zyx(&v.q_WB),
            surface: Some(SurfaceMeasurement { p_WS: p_s.into(), yaw_s_rad: yaw_s }),
        });
        let scale = self.scale.expect("read before the task");
        let [r, p, y] = out.attitude_ref_rad;
        let q = UnitQuaternion::from_euler_angles(r, p, y);
        let u = scale.normalize(out.thrust_n);
        let tilt = (r.cos() * p.cos()).clamp(-1.0, 1.0).acos();
        let tilt_limit = self.setup.controller.tilt_limit_rad + 1e-9;
        let ok = [r, p, y, out.thrust_n, out.joint_ref_rad[0], out.joint_ref_rad[1]]
            .iter()
            .all(|x| x.is_finite())
            && tilt <= tilt_limit
            && out.thrust_n > 0.0
            && out.thrust_n <= scale.max_thrust_n()
            && out.joint_ref_rad.iter().all(|j| j.abs() <= ACTUATOR_RANGE_RAD);
        if !ok {
            self.start_failsafe(
                now,
                format!(
                    "setpoint out of limits: attitude [{:.3}, {:.3}, {:.3}] rad, thrust {:.3} N, \
                     joints [{:.3}, {:.3}] rad",
                    r, p, y, out.thrust_n, out.joint_ref_rad[0], out.joint_ref_rad[1]
                ),
                0.5,
            );
            return;
        }
        // The heading rule of `uam run`: after the first contact, the heading more than
        // `end.max_heading_error_deg` off the push's yaw reference. The companion sees no contact
        // force: the first touch is the first tick with the measured pad centre at most
        // `TOUCH_M` short of the face's touching point along the face's inward normal.
        let n_in = Vector3::new(yaw_s.cos(), yaw_s.sin(), 0.0);
        if (p_s - p_e).dot(&n_in) <= TOUCH_M {
            self.touched = true;
        }
        let heading_err_deg =
            uam_control::math::wrap_angle(euler_zyx(&v.q_WB)[2] - y).abs().to_degrees();
        let heading_limit_deg = self.setup.scenario.end.max_heading_error_deg;
        if self.touched && heading_err_deg > heading_limit_deg {
            self.lose_control(
                now,
                format!(
                    "loss of control: heading {heading_err_deg:.1} deg off the push's yaw reference \
                     (limit {heading_limit_deg} deg) at t = {:.2} s",
                    t_v - self.task_t0_s
                ),
            );
            return;
        }
        let qn = quat_to_mavlink(&attitude_enu_flu_to_ned_frd(&q));
        let t = self.target();
        self.send(MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            time_boot_ms: time_boot_ms(now),
            q: qn,
            thrust: u as f32,
            target_system: t,
            target_component: AUTOPILOT,
            type_mask: AttitudeTargetTypemask::from_bits_truncate(7),
            ..Default::default()
        }));
        // The arm's reference on every tick: sent on every second one, it lagged the vehicle's
        // tilt when the structure gave way (over six seeds the largest gap to `uam run`'s door
        // angle was 6.0 %, 3.9 % on every tick).
        self.joints = out.joint_ref_rad;
        self.actuators(self.joints);
        let mut row = self.row(now, "task");
        row.pe_x_m = p_e.x;
        row.pc_x_m = p_c.x;
        (row.roll_ref_rad, row.pitch_ref_rad, row.yaw_ref_rad) = (r, p, y);
        row.thrust_n = out.thrust_n;
        row.thrust_normalized = u;
        (row.theta1_ref_rad, row.theta2_ref_rad) = (self.joints[0], self.joints[1]);
        row.delta_m = out.internals.delta_m;
        row.d_u_hat_x_m_s2 = out.internals.d_u_hat_m_s2[0];
        row.ref_phase = out.internals.phase.as_index();
        row.vehicle_t_s = t_v;
        row.ticks_skipped = self.skipped;
        self.rows.push(row);
        self.k += 1;
    }
}

/// A command's answer in words: the MAVLink result's name (`MAV_RESULT_DENIED`, ...), or that
/// none came before the command's retries ran out.
fn answer(r: Option<MavResult>) -> String {
    match r {
        Some(r) => format!("{r:?}"),
        None => "no answer".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refused command reads as the MAVLink result's name or "no answer", no Rust `Some(..)`.
    #[test]
    fn refused_commands_read_in_words() {
        assert_eq!(super::answer(Some(MavResult::MAV_RESULT_DENIED)), "MAV_RESULT_DENIED");
        assert_eq!(super::answer(None), "no answer");
    }

    fn companion() -> Companion {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/cart-42kg.toml");
        let sc = uam_run::Scenario::from_file(std::path::Path::new(path)).unwrap();
        let setup = uam_run::runner::prepare(&sc).unwrap();
        Companion::new(&setup, 197, 0.2)
    }

    fn hb(armed: bool) -> MavMessage {
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: base,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    fn h(sys: u32, comp: u8) -> MavHeader {
        MavHeader { system_id: sys, component_id: comp, sequence: 0 }
    }

    /// The first autopilot's system is the only one listened to: another system's heartbeat
    /// (armed) and odometry change nothing and are counted; the companion identifies as the
    /// vehicle's system with the onboard computer's component.
    #[test]
    fn listens_only_to_the_vehicle_system() {
        let mut c = companion();
        c.handle(&h(1, 1), &hb(false), 0.0);
        assert_eq!(c.target_system(), Some(1));
        c.handle(&h(7, 1), &hb(true), 0.1);
        assert_eq!(c.heartbeat.map(|x| x.2), Some(false), "system 7's armed heartbeat ignored");
        let odo = MavMessage::ODOMETRY(ODOMETRY_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            time_usec: 1,
            ..Default::default()
        });
        c.handle(&h(7, 1), &odo, 0.2);
        assert!(c.vehicle.is_none());
        assert_eq!(c.counters.foreign_system, 2);
        c.handle(&h(1, 1), &odo, 0.3);
        assert!(c.vehicle.is_some());
        assert_eq!((COMPANION_SYSTEM, COMPANION), (1, 191));
        // A GCS heartbeat (autopilot INVALID) before the vehicle's does not pick the system.
        let mut c = companion();
        let mut gcs = hb(false);
        if let MavMessage::HEARTBEAT(d) = &mut gcs {
            d.autopilot = MavAutopilot::MAV_AUTOPILOT_INVALID;
        }
        c.handle(&h(255, 1), &gcs, 0.0);
        assert_eq!(c.target_system(), None);
    }
}
