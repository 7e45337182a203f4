//! `uam fly SCENARIO --mavlink ADDR [--signing-key FILE] [--out DIR]`: the companion-computer
//! program. It waits for the vehicle's heartbeat, reads MPC_THR_HOVER, streams position setpoints,
//! switches to offboard, arms, takes off to the scenario's initial pose, runs the scenario's task
//! with the position side of the paper's controller (horizontal DOB, z DOB, Algorithm 1, arm
//! references) at its loop rate, sending attitude + thrust (SET_ATTITUDE_TARGET) and the arm
//! (MAV_CMD_DO_SET_ACTUATOR), backs away, lands and waits for the disarm. Odometry from the
//! autopilot (component 1), the structure's pose from a motion-capture bridge (ODOMETRY from
//! `--structure-component`). Failsafes: odometry or structure pose older than `--stale-s`, or a
//! setpoint that would be non-finite or out of limits -> stop pushing, back off, hold, land, exit 1
//! with the reason. Writes `log.csv` (what it measured and sent). docs/FLYING.md.

#![allow(non_snake_case)]

use crate::error::{CliError, io_error};
use crate::sitl_vehicle::ACTUATOR_RANGE_RAD;
use nalgebra::{UnitQuaternion, Vector3};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use uam_control::{Controller, PositionMeasurement, SurfaceMeasurement};
use uam_mavlink::frames::{
    ThrustScale, attitude_enu_flu_to_ned_frd, attitude_ned_frd_to_enu_flu, enu_to_ned, ned_to_enu,
    quat_from_mavlink, quat_to_mavlink, time_boot_ms, yaw_enu_to_ned,
};
use uam_mavlink::link::{Link, read_key_file};
use uam_mavlink::mavlink::dialects::common::*;
use uam_mavlink::px4::{FlightMode, MAIN_OFFBOARD};
use uam_run::Scenario;
use uam_run::estimator::{com_and_pad_W, euler_zyx, surface_target};
use uam_run::runner::{Setup, prepare};
use uam_sim::sensors::PoseMeasurement;

/// Arguments of `uam fly`.
#[derive(Debug, clap::Args)]
pub struct FlyArgs {
    /// Scenario file (the task: structure, initial pose, duration, controller).
    pub scenario: PathBuf,
    /// MAVLink address of the vehicle: udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT, ...
    #[arg(long)]
    pub mavlink: String,
    /// MAVLink 2 signing key file (64 hexadecimal characters).
    #[arg(long)]
    pub signing_key: Option<PathBuf>,
    /// Output folder for log.csv (default `out/fly-<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Component id whose ODOMETRY is the structure's motion-capture pose.
    #[arg(long, default_value_t = uam_mavlink::px4::MOCAP_COMPONENT_ID)]
    pub structure_component: u8,
    /// Largest age of odometry and structure pose before the failsafe, in seconds.
    #[arg(long, default_value_t = 0.2)]
    pub stale_s: f64,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
}

const AUTOPILOT: u8 = 1;
/// Our component id (MAV_COMP_ID_ONBOARD_COMPUTER).
const COMPANION: u8 = 191;

#[derive(Debug, Clone, Copy)]
struct Pose {
    p_W: Vector3<f64>,
    q_WB: UnitQuaternion<f64>,
    t_us: u64,
    rx: Instant,
}

/// One row of the fly log.
#[derive(Debug, Default, serde::Serialize)]
struct Row {
    t_s: f64,
    phase: &'static str,
    p_x_m: f64,
    p_y_m: f64,
    p_z_m: f64,
    roll_rad: f64,
    pitch_rad: f64,
    yaw_rad: f64,
    odometry_age_s: f64,
    structure_x_m: f64,
    structure_y_m: f64,
    structure_yaw_rad: f64,
    structure_age_s: f64,
    pe_x_m: f64,
    pc_x_m: f64,
    roll_ref_rad: f64,
    pitch_ref_rad: f64,
    yaw_ref_rad: f64,
    thrust_n: f64,
    thrust_normalized: f64,
    theta1_ref_rad: f64,
    theta2_ref_rad: f64,
    delta_m: f64,
    d_u_hat_x_m_s2: f64,
    ref_phase: u8,
    /// The vehicle's time at the tick (task rows) \[s\].
    vehicle_t_s: f64,
    /// Ticks skipped so far (this process ran more than a period late).
    ticks_skipped: u64,
}

struct Fly {
    link: Link,
    rx: Vec<(uam_mavlink::mavlink::MavHeader, MavMessage)>,
    target_system: u8,
    structure_component: u8,
    vehicle: Option<Pose>,
    structure: Option<Pose>,
    heartbeat: Option<(Instant, u32, bool)>,
    landed: Option<MavLandedState>,
    acks: Vec<(MavCmd, MavResult)>,
    params: Vec<(String, f32)>,
    keepalive: Option<MavMessage>,
    last_keepalive: Instant,
    last_heartbeat_sent: Instant,
    clock: Instant,
    rows: Vec<Row>,
}

impl Fly {
    fn pump(&mut self) {
        self.link.poll(&mut self.rx);
        let now = Instant::now();
        for (h, m) in std::mem::take(&mut self.rx) {
            match &m {
                MavMessage::HEARTBEAT(hb) if h.component_id == AUTOPILOT => {
                    self.target_system = h.system_id.min(255) as u8;
                    let armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                    self.heartbeat = Some((now, hb.custom_mode, armed));
                }
                MavMessage::EXTENDED_SYS_STATE(s) => self.landed = Some(s.landed_state),
                MavMessage::COMMAND_ACK(a) => self.acks.push((a.command, a.result)),
                MavMessage::PARAM_VALUE(p) => {
                    let id = p.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_string();
                    self.params.push((id, p.param_value));
                }
                MavMessage::ODOMETRY(o) => {
                    let p = Vector3::new(o.x, o.y, o.z).map(f64::from);
                    let Some(q) = quat_from_mavlink(&o.q) else { continue };
                    if !p.iter().all(|c| c.is_finite() && c.abs() < 1e4) {
                        continue;
                    }
                    let pose = Pose {
                        p_W: ned_to_enu(&p),
                        q_WB: attitude_ned_frd_to_enu_flu(&q),
                        t_us: o.time_usec,
                        rx: now,
                    };
                    let slot = if h.component_id == AUTOPILOT {
                        &mut self.vehicle
                    } else if h.component_id == self.structure_component {
                        &mut self.structure
                    } else {
                        continue;
                    };
                    if slot.is_none_or(|s| s.t_us < pose.t_us) {
                        *slot = Some(pose);
                    }
                }
                _ => {}
            }
        }
        if now.duration_since(self.last_heartbeat_sent) >= Duration::from_secs(1) {
            self.last_heartbeat_sent = now;
            self.link.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        if let Some(k) = &self.keepalive
            && now.duration_since(self.last_keepalive) >= Duration::from_millis(20)
        {
            let k = k.clone();
            self.last_keepalive = now;
            self.link.send(&k);
        }
    }

    /// Pumps for `d` (sending keep-alives).
    fn wait(&mut self, d: Duration) {
        let end = Instant::now() + d;
        while Instant::now() < end {
            self.pump();
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    fn wait_for(&mut self, timeout: Duration, mut cond: impl FnMut(&Self) -> bool) -> bool {
        let end = Instant::now() + timeout;
        loop {
            self.pump();
            if cond(self) {
                return true;
            }
            if Instant::now() >= end {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> Option<MavResult> {
        for _ in 0..3 {
            self.acks.clear();
            self.link.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: p[0],
                param2: p[1],
                param3: p[2],
                param4: p[3],
                param5: p[4],
                param6: p[5],
                param7: p[6],
                command: cmd,
                target_system: self.target_system,
                target_component: AUTOPILOT,
                confirmation: 0,
            }));
            if self.wait_for(Duration::from_secs(1), |f| f.acks.iter().any(|a| a.0 == cmd)) {
                return self.acks.iter().find(|a| a.0 == cmd).map(|a| a.1);
            }
        }
        None
    }

    fn position_setpoint(&self, p_W: &Vector3<f64>, yaw: f64) -> MavMessage {
        let n = enu_to_ned(p_W);
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: time_boot_ms(self.clock.elapsed().as_secs_f64()),
            x: n.x as f32,
            y: n.y as f32,
            z: n.z as f32,
            yaw: yaw_enu_to_ned(yaw) as f32,
            type_mask: PositionTargetTypemask::from_bits_truncate(2552),
            target_system: self.target_system,
            target_component: AUTOPILOT,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        })
    }

    fn actuators(&mut self, j: [f64; 2]) {
        let v = |a: f64| (a / ACTUATOR_RANGE_RAD).clamp(-1.0, 1.0) as f32;
        self.link.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: v(j[0]),
            param2: v(j[1]),
            param3: f32::NAN,
            param4: f32::NAN,
            param5: f32::NAN,
            param6: f32::NAN,
            param7: 0.0,
            command: MavCmd::MAV_CMD_DO_SET_ACTUATOR,
            target_system: self.target_system,
            target_component: AUTOPILOT,
            confirmation: 0,
        }));
    }

    fn ages(&self) -> (f64, f64) {
        let age = |p: &Option<Pose>| p.map_or(f64::INFINITY, |p| p.rx.elapsed().as_secs_f64());
        (age(&self.vehicle), age(&self.structure))
    }

    fn row(&mut self, phase: &'static str) -> Row {
        let (av, as_) = self.ages();
        let mut r = Row {
            t_s: self.clock.elapsed().as_secs_f64(),
            phase,
            odometry_age_s: av,
            structure_age_s: as_,
            ..Row::default()
        };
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
}

/// Runs `uam fly`.
pub fn run(a: &FlyArgs) -> Result<(), CliError> {
    let mut scenario = Scenario::from_file(&a.scenario)?;
    a.controller_file.apply(&mut scenario, None, true)?;
    let setup = prepare(&scenario)?;
    if !(a.stale_s.is_finite() && a.stale_s > 0.0) {
        return Err(CliError::BadInput("--stale-s: allowed: a positive number of seconds".into()));
    }
    let key = match &a.signing_key {
        Some(p) => Some(read_key_file(p).map_err(CliError::BadInput)?),
        None => None,
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("fly-{}", scenario.name)));
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
    let link = Link::open(&a.mavlink, 255, COMPANION, key.as_ref())
        .map_err(|e| CliError::BadInput(format!("--mavlink: {e}")))?;
    let now = Instant::now();
    let mut f = Fly {
        link,
        rx: Vec::new(),
        target_system: 1,
        structure_component: a.structure_component,
        vehicle: None,
        structure: None,
        heartbeat: None,
        landed: None,
        acks: Vec::new(),
        params: Vec::new(),
        keepalive: None,
        last_keepalive: now,
        last_heartbeat_sent: now - Duration::from_secs(2),
        clock: now,
        rows: Vec::new(),
    };
    let result = fly(&mut f, &setup, a.stale_s);
    let path = out.join("log.csv");
    let mut w = csv::Writer::from_path(&path).map_err(|e| io_error(&path, e))?;
    for r in &f.rows {
        w.serialize(r).map_err(|e| io_error(&path, e))?;
    }
    w.flush().map_err(|e| io_error(&path, e))?;
    match result {
        Ok(()) => {
            println!("{}: flown, landed and disarmed; wrote {}", scenario.name, path.display());
            Ok(())
        }
        Err(reason) => Err(CliError::RunFailed(format!("{}: {reason}", a.scenario.display()))),
    }
}

/// The flight; `Err` carries the reason (after the failsafe's back-off, hold and landing).
fn fly(f: &mut Fly, setup: &Setup, stale_s: f64) -> Result<(), String> {
    let sc = &setup.scenario;
    eprintln!("uam fly: waiting for the vehicle's heartbeat");
    if !f.wait_for(Duration::from_secs(15), |f| f.heartbeat.is_some()) {
        return Err("no heartbeat from an autopilot (component 1) within 15 s".into());
    }
    // Ask for odometry at the motion-capture rate.
    let interval_us = (1e6 / setup.sensors.mocap_vehicle.rate_hz) as f32;
    f.command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [331.0, interval_us, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // Hover thrust for the normalization.
    f.params.clear();
    f.link.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: f.target_system,
        target_component: AUTOPILOT,
        param_id: "MPC_THR_HOVER".into(),
    }));
    let got =
        f.wait_for(Duration::from_secs(3), |f| f.params.iter().any(|p| p.0 == "MPC_THR_HOVER"));
    let nominal = &setup.controller.nominal;
    let t_max: f64 = nominal.rotors.iter().map(|r| r.thrust_max_n).sum();
    let hover = if got {
        f64::from(f.params.iter().find(|p| p.0 == "MPC_THR_HOVER").expect("found").1)
    } else {
        eprintln!("uam fly: MPC_THR_HOVER not read; using the nominal m g / T_max");
        nominal.mass_kg * uam_model::GRAVITY_M_S2 / t_max
    };
    let scale = ThrustScale::new(nominal.mass_kg, uam_model::GRAVITY_M_S2, hover)
        .ok_or_else(|| format!("MPC_THR_HOVER = {hover}: allowed (0, 1)"))?;
    if !f.wait_for(Duration::from_secs(5), |f| f.vehicle.is_some() && f.structure.is_some()) {
        return Err(format!(
            "no odometry (autopilot) or structure pose (component {}) within 5 s",
            f.structure_component
        ));
    }
    let v0 = f.vehicle.expect("waited");
    let yaw0 = sc.yaw0_rad;
    // Setpoints stream before offboard (PX4 refuses the switch otherwise).
    f.keepalive = Some(f.position_setpoint(&v0.p_W, yaw0));
    f.wait(Duration::from_secs(1));
    match f.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, f32::from(MAIN_OFFBOARD), 0.0, 0.0, 0.0, 0.0, 0.0],
    ) {
        Some(MavResult::MAV_RESULT_ACCEPTED) => {}
        r => return Err(format!("offboard refused: {r:?}")),
    }
    match f.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) {
        Some(MavResult::MAV_RESULT_ACCEPTED) => {}
        r => return Err(format!("arming refused: {r:?}")),
    }
    // Take off to the initial pose: a ramp of position setpoints at 0.5 m/s, then 3 s of hover.
    let p_init = Vector3::from(sc.p_WB0_m);
    let climb_s = ((p_init - v0.p_W).norm() / 0.5).max(1.0);
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < climb_s + 3.0 {
        let s = (t0.elapsed().as_secs_f64() / climb_s).min(1.0);
        let p = v0.p_W + (p_init - v0.p_W) * s;
        f.keepalive = Some(f.position_setpoint(&p, yaw0));
        f.wait(Duration::from_millis(20));
        let r = f.row("takeoff");
        f.rows.push(r);
        let (av, _) = f.ages();
        if av > stale_s {
            return failsafe(f, format!("odometry {av:.3} s old during take-off"), yaw0, 0.0);
        }
    }
    // The task, at the position loop's period.
    let mut ctrl = Controller::new(setup.controller);
    let mut data = uam_model::Data::new();
    let h = sc.timing.position_period_s;
    let n_ticks = (sc.duration_s / h).round() as u64;
    let pad_r = setup.robot.end_effector().pad_radius_m;
    let tilt_limit = setup.controller.tilt_limit_rad + 1e-9;
    let mut joints = [0.0f64; 2];
    let mut push_yaw = yaw0;
    // The loop is clocked by the vehicle (docs/FLYING.md): tick k is due when the vehicle's time
    // reaches t0 + k h, its time being the newest odometry's time stamp carried on by the
    // monotonic clock since it arrived, for at most two odometry periods. So ticks are evenly
    // spaced while odometry flows, and wait while the vehicle's clock does not advance (a vehicle
    // that fell behind); a tick that comes more than a period late (this process was kept from
    // running) skips the ticks it missed instead of running them in a burst on one measurement.
    let odometry_period_s = 1.0 / setup.sensors.mocap_vehicle.rate_hz;
    let carry_max = Duration::from_secs_f64(2.0 * odometry_period_s);
    let vehicle_time = |f: &Fly| {
        f.vehicle.map(|v| v.t_us as f64 * 1e-6 + v.rx.elapsed().min(carry_max).as_secs_f64())
    };
    f.keepalive = None;
    let t0 = vehicle_time(f).ok_or("no odometry")?;
    let mut skipped: u64 = 0;
    eprintln!("uam fly: task started ({} ticks of {h} s)", n_ticks);
    let mut k: u64 = 0;
    while k < n_ticks {
        let due = t0 + k as f64 * h;
        let stale = loop {
            f.pump();
            let (av, as_) = f.ages();
            if av > stale_s || as_ > stale_s {
                break Some((av, as_));
            }
            if vehicle_time(f).is_some_and(|t| t >= due) {
                break None;
            }
            std::thread::sleep(Duration::from_micros(200));
        };
        if let Some((av, as_)) = stale {
            return failsafe(
                f,
                format!(
                    "stale input while pushing: odometry {av:.3} s, structure pose {as_:.3} s old (limit {stale_s} s)"
                ),
                push_yaw,
                0.5,
            );
        }
        let t_v = vehicle_time(f).expect("fresh");
        let late = ((t_v - due) / h).floor();
        if late >= 1.0 {
            let n = (late as u64).min(n_ticks - 1 - k);
            skipped += n;
            k += n;
        }
        let v = f.vehicle.expect("fresh");
        let s = f.structure.expect("fresh");
        let (p_c, p_e) = com_and_pad_W(&setup.nominal_robot, &mut data, &v.p_W, &v.q_WB, &joints);
        let pm = PoseMeasurement { t_capture_s: s.t_us as f64 * 1e-6, p_W: s.p_W, q_WB: s.q_WB };
        let s_state = setup.structure.state_from_pose(&pm.p_W, &pm.q_WB);
        let (p_s, yaw_s) = surface_target(&setup.structure, &s_state, pad_r);
        push_yaw = yaw_s;
        let out = ctrl.position_tick(&PositionMeasurement {
            t_s: t_v - t0,
            p_WC: p_c.into(),
            p_WE: p_e.into(),
            euler_rad: euler_zyx(&v.q_WB),
            surface: Some(SurfaceMeasurement { p_WS: p_s.into(), yaw_s_rad: yaw_s }),
        });
        let [r, p, y] = out.attitude_ref_rad;
        let q = UnitQuaternion::from_euler_angles(r, p, y);
        let u = scale.normalize(out.thrust_n);
        let tilt = (r.cos() * p.cos()).clamp(-1.0, 1.0).acos();
        let ok = [r, p, y, out.thrust_n, out.joint_ref_rad[0], out.joint_ref_rad[1]]
            .iter()
            .all(|x| x.is_finite())
            && tilt <= tilt_limit
            && out.thrust_n > 0.0
            && out.thrust_n <= scale.max_thrust_n()
            && out.joint_ref_rad.iter().all(|j| j.abs() <= ACTUATOR_RANGE_RAD);
        if !ok {
            return failsafe(f, format!("setpoint out of limits: {out:?}"), push_yaw, 0.5);
        }
        let qn = quat_to_mavlink(&attitude_enu_flu_to_ned_frd(&q));
        f.link.send(&MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            time_boot_ms: time_boot_ms(f.clock.elapsed().as_secs_f64()),
            q: qn,
            thrust: u as f32,
            target_system: f.target_system,
            target_component: AUTOPILOT,
            type_mask: AttitudeTargetTypemask::from_bits_truncate(7),
            ..Default::default()
        }));
        joints = out.joint_ref_rad;
        if k.is_multiple_of(2) {
            f.actuators(joints);
        }
        let mut row = f.row("task");
        row.pe_x_m = p_e.x;
        row.pc_x_m = p_c.x;
        (row.roll_ref_rad, row.pitch_ref_rad, row.yaw_ref_rad) = (r, p, y);
        row.thrust_n = out.thrust_n;
        row.thrust_normalized = u;
        (row.theta1_ref_rad, row.theta2_ref_rad) = (joints[0], joints[1]);
        row.delta_m = out.internals.delta_m;
        row.d_u_hat_x_m_s2 = out.internals.d_u_hat_m_s2[0];
        row.ref_phase = out.internals.phase.as_index();
        row.vehicle_t_s = t_v;
        row.ticks_skipped = skipped;
        f.rows.push(row);
        k += 1;
    }
    eprintln!("uam fly: task done ({skipped} of {n_ticks} ticks skipped)");
    finish(f, push_yaw, 0.5).map_err(|e| format!("after the task: {e}"))
}

/// Backs `back_m` away from the surface (against `push_yaw`), holds 3 s, lands, waits for the
/// disarm (disarming itself once landed if the vehicle does not).
fn finish(f: &mut Fly, push_yaw: f64, back_m: f64) -> Result<(), String> {
    f.actuators([0.0, 0.0]);
    let v = f.vehicle.ok_or("no odometry")?;
    let yaw = euler_zyx(&v.q_WB)[2];
    let back = v.p_W - Vector3::new(push_yaw.cos(), push_yaw.sin(), 0.0) * back_m;
    f.keepalive = Some(f.position_setpoint(&back, yaw));
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(3) {
        f.wait(Duration::from_millis(20));
        let r = f.row("back-off");
        f.rows.push(r);
    }
    let land = f
        .command(MavCmd::MAV_CMD_NAV_LAND, [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN]);
    f.keepalive = None;
    if land != Some(MavResult::MAV_RESULT_ACCEPTED) {
        return Err(format!("land refused: {land:?}"));
    }
    let t0 = Instant::now();
    let disarmed = |f: &Fly| f.heartbeat.is_some_and(|h| !h.2);
    while t0.elapsed() < Duration::from_secs(30) && !disarmed(f) {
        f.wait(Duration::from_millis(20));
        let r = f.row("land");
        f.rows.push(r);
    }
    if !disarmed(f) {
        if f.landed == Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND) {
            f.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7]);
        }
        if !f.wait_for(Duration::from_secs(3), disarmed) {
            return Err("not disarmed 30 s after the land command".into());
        }
    }
    let mode = f.heartbeat.and_then(|h| FlightMode::from_custom_mode(h.1));
    eprintln!("uam fly: landed and disarmed (mode {})", mode.map_or("unknown", |m| m.name()));
    Ok(())
}

/// The failsafe: stop pushing, back off, hold, land; then the reason as the error.
fn failsafe(f: &mut Fly, reason: String, push_yaw: f64, back_m: f64) -> Result<(), String> {
    eprintln!("uam fly: failsafe: {reason}");
    match finish(f, push_yaw, back_m) {
        Ok(()) => Err(format!("failsafe (landed): {reason}")),
        Err(e) => Err(format!("failsafe: {reason}; then: {e}")),
    }
}
