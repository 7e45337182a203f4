//! `uam fly SCENARIO --mavlink ADDR [--signing-key FILE] [--out DIR]`: the companion-computer
//! program: the link, the clock and the log file around `uam_flight::companion` (the state
//! machine, testable in-process against the emulator). It waits for the vehicle's heartbeat, reads MPC_THR_HOVER, streams position setpoints,
//! switches to offboard, arms, takes off to the scenario's initial pose, runs the scenario's task
//! with the position side of the paper's controller (horizontal DOB, z DOB, Algorithm 1, arm
//! references) at its loop rate, sending attitude + thrust (SET_ATTITUDE_TARGET) and the arm
//! (MAV_CMD_DO_SET_ACTUATOR), backs away, lands and waits for the disarm. Odometry from the
//! autopilot (component 1), the structure's pose from a motion-capture bridge (ODOMETRY from
//! `--structure-component`). Failsafes: odometry or structure pose older than `--stale-s`, or a
//! setpoint that would be non-finite or out of limits -> stop pushing, back off, hold, land, exit 1
//! with the reason. Writes `log.csv` (what it measured and sent). docs/FLYING.md.

use crate::error::{CliError, io_error};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use uam_flight::companion::{COMPANION, COMPANION_SYSTEM, Companion};
use uam_mavlink::link::{Link, read_key_file};
use uam_run::ControllerRegistry;
use uam_run::runner::prepare;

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
    /// Controller whose position loop flies the task, instead of the scenario's (a built-in
    /// variant or a registered controller).
    #[arg(long, value_name = "NAME", help = format!(
        "Controller flown instead of the scenario's: {}",
        uam_control::Variant::NAMES
    ))]
    pub controller: Option<String>,
    /// `--controller-file FILE`.
    #[command(flatten)]
    pub controller_file: crate::controller_args::ControllerFileArgs,
}

/// Runs `uam fly`.
pub fn run(a: &FlyArgs, registry: &ControllerRegistry) -> Result<(), CliError> {
    let scenario = crate::controller_args::scenario_with_controller(
        registry,
        &a.scenario,
        a.controller.as_deref(),
        &a.controller_file,
    )?;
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
    let mut link = Link::open(&a.mavlink, COMPANION_SYSTEM, COMPANION, key.as_ref())
        .map_err(|e| CliError::BadInput(format!("--mavlink: {e}")))?;
    let mut c = Companion::new(&setup, a.structure_component, a.stale_s);
    eprintln!("uam fly: waiting for the vehicle's heartbeat");
    // The companion's clock: this process's monotonic clock.
    let clock = Instant::now();
    let mut rx = Vec::new();
    let mut noted = 0;
    let result = loop {
        let now = clock.elapsed().as_secs_f64();
        link.poll(&mut rx);
        for (h, m) in rx.drain(..) {
            c.handle(&h, &m, now);
        }
        for m in c.poll(now) {
            link.send(&m);
        }
        for (_, n) in &c.notes[noted..] {
            eprintln!("uam fly: {n}");
        }
        noted = c.notes.len();
        if let Some(r) = c.result() {
            break r.clone();
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let path = out.join("log.csv");
    let mut w = csv::Writer::from_path(&path).map_err(|e| io_error(&path, e))?;
    for r in &c.rows {
        w.serialize(r).map_err(|e| io_error(&path, e))?;
    }
    w.flush().map_err(|e| io_error(&path, e))?;
    if c.counters.foreign_system > 0 {
        eprintln!(
            "uam fly: ignored {} messages from systems other than the vehicle's ({})",
            c.counters.foreign_system,
            c.target_system().map_or("none heard".to_string(), |s| format!("system {s}"))
        );
    }
    match result {
        Ok(()) => {
            println!("{}: flown, landed and disarmed; wrote {}", scenario.name, path.display());
            Ok(())
        }
        Err(reason) => Err(CliError::RunFailed(format!("{}: {reason}", a.scenario.display()))),
    }
}
