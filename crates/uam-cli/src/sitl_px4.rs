//! `uam sitl SCENARIO --px4 tcpin:HOST:PORT`: the project's world as PX4 SITL's external
//! simulator (docs/PX4_SITL.md), in the role Gazebo or jMAVSim play for PX4's `simulator_mavlink`.
//! The interface itself (the world on the stepping core, PX4's sensors, the HIL messages, the
//! output mapping, the lockstep) is `uam_flight::hil`; this file has the socket (a
//! `uam_mavlink::link::Link` on `tcpin:`, with its counters), the signals and the wall clock.
//!
//! Until PX4's first HIL_ACTUATOR_CONTROLS the simulator steps in real time, sending sensors; from
//! then on (if PX4 set the lockstep flag) every step waits for PX4's answer to its sensors (matched
//! by time stamp; surplus and late frames are dropped, a lost one times out after 0.5 s and the step
//! goes ahead on the held controls; 20 unanswered steps in a row end the run). Without the lockstep
//! flag the simulator keeps real time and holds the latest controls.
//!
//! On SIGINT, SIGTERM, PX4's disconnection or `--duration-s`, `log.csv`, `summary.json` (the fields
//! of `uam run`, judged by the same rules; and the figures) plus `sitl.json` (step counts, timing,
//! the link's and the lockstep's counters) go into `--out`.

use crate::error::{CliError, io_error};
use crate::output::write_run;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use uam_flight::hil::{HilBridge, Px4Params};
use uam_flight::lockstep::{LockstepCounters, Next};
use uam_mavlink::MavMessage;
use uam_mavlink::link::{Link, RxStats};
use uam_mavlink::mavlink::MavHeader;
use uam_run::runner::prepare;
use uam_run::sim::Status;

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

fn mav_err(e: impl std::fmt::Display) -> CliError {
    CliError::RunFailed(format!("PX4 link: {e}"))
}

/// The decoder's counters as `sitl.json` has them (the keys of `uam sitl --mavlink`'s `rx`).
#[derive(Debug, Clone, Default, serde::Serialize)]
struct RxCounts {
    accepted: u64,
    garbage_bytes: u64,
    truncated: u64,
    bad_crc: u64,
    bad_flags: u64,
    mavlink1: u64,
    unparseable: u64,
    unsigned: u64,
    bad_signature: u64,
    unknown_commands: u64,
    dropped_frames: u64,
}

impl From<RxStats> for RxCounts {
    fn from(s: RxStats) -> Self {
        Self {
            accepted: s.accepted,
            garbage_bytes: s.garbage_bytes,
            truncated: s.truncated,
            bad_crc: s.bad_crc,
            bad_flags: s.bad_flags,
            mavlink1: s.mavlink1,
            unparseable: s.unparseable,
            unsigned: s.unsigned,
            bad_signature: s.bad_signature,
            unknown_commands: s.unknown_commands,
            dropped_frames: s.dropped_frames(),
        }
    }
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
    /// The link's received-frame counters.
    rx: RxCounts,
    /// Frames the link could not send.
    send_failures: u64,
}

/// Writes `sitl.json`.
fn write_stats(out: &Path, stats: &StepStats) -> Result<(), CliError> {
    std::fs::create_dir_all(out).map_err(|e| io_error(out, e))?;
    let path = out.join("sitl.json");
    let json = serde_json::to_string_pretty(stats).map_err(|e| io_error(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| io_error(&path, e))
}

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
    let bridge = HilBridge::new(&setup, &params, o.step_s).map_err(|e| {
        CliError::BadInput(if e.starts_with("--step-s") {
            e
        } else {
            format!("{}: {e}", pfile.display())
        })
    })?;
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
    // System 1, component 51 (a simulator's); PX4's simulator interface is unsigned.
    let mut link = Link::open(&format!("tcpin:{addr}"), 1, 51, None)
        .map_err(|e| mav_err(format!("bind {addr}: {e}")))?;
    eprintln!("uam sitl: waiting for PX4 on tcpin:{addr}");
    let wait0 = Instant::now();
    let mut rx = Vec::new();
    while !link.has_peer() {
        let timed_out = duration_s.is_some_and(|d| wait0.elapsed().as_secs_f64() >= d);
        if stop.load(Ordering::Relaxed) || timed_out {
            let why = if timed_out { "no PX4 within --duration-s" } else { "signal" };
            eprintln!("uam sitl: stopped before PX4 connected ({why})");
            let stats = StepStats {
                end: format!("stopped before PX4 connected: {why}"),
                ..StepStats::default()
            };
            return write_stats(&out, &stats);
        }
        link.poll(&mut rx);
        if !link.has_peer() {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    eprintln!("uam sitl: PX4 connected");
    let (run, stats) = serve(bridge, duration_s, &mut link, &mut rx, &stop);
    write_run(&out, &run)?;
    write_stats(&out, &stats)?;
    println!(
        "{}: PX4 SITL ended ({}, outcome {}) after {} steps ({:.3} s simulated, {} in lockstep), \
         physics + sensors {:.1} us per step; wrote {}",
        scenario.name,
        stats.end,
        run.summary.outcome,
        stats.steps,
        stats.sim_time_s,
        stats.lockstep_steps,
        stats.compute_mean_us,
        out.display()
    );
    Ok(())
}

/// Reads what PX4 sent into the bridge; whether PX4 is still connected.
fn receive(b: &mut HilBridge, link: &mut Link, rx: &mut Vec<(MavHeader, MavMessage)>) -> bool {
    link.poll(rx);
    for (_, m) in rx.drain(..) {
        b.receive(&m);
    }
    link.has_peer()
}

/// The serving loop on the wall clock: steps until a stop condition; returns the run's log and
/// the stats.
fn serve(
    mut b: HilBridge,
    duration_s: Option<f64>,
    link: &mut Link,
    rx: &mut Vec<(MavHeader, MavMessage)>,
    stop: &AtomicBool,
) -> (uam_run::runner::RunResult, StepStats) {
    let clock = Instant::now();
    let step_s = b.step_s();
    let (mut compute_s, mut compute_max_s, mut wait_s) = (0.0f64, 0.0f64, 0.0f64);
    let max_steps = duration_s.map(|d| (d / step_s).round() as u64);
    let mut k: u64 = 0;
    // Real-time steps (before the lockstep) are due at wall times from here.
    let wall0 = Instant::now();
    let end = loop {
        let c0 = Instant::now();
        let msgs = b.sensors(clock.elapsed().as_secs_f64());
        let mut c = c0.elapsed().as_secs_f64();
        for m in &msgs {
            link.send(m);
        }
        if stop.load(Ordering::Relaxed) {
            break "signal";
        }
        if max_steps.is_some_and(|n| k >= n) {
            break "duration";
        }
        // Wait for PX4 (lockstep) or keep real time.
        let w0 = Instant::now();
        let awaiting = b.awaiting_answer();
        let mut why = None;
        loop {
            if !receive(&mut b, link, rx) {
                why = Some("PX4 disconnected");
                break;
            }
            if stop.load(Ordering::Relaxed) {
                why = Some("signal");
                break;
            }
            if awaiting {
                match b.next(clock.elapsed().as_secs_f64()) {
                    Next::Wait => std::thread::sleep(Duration::from_micros(100)),
                    Next::Step(_) => break,
                    Next::GiveUp => {
                        why = Some("PX4 stopped answering (lockstep)");
                        break;
                    }
                }
            } else {
                let due = wall0 + Duration::from_secs_f64((k + 1) as f64 * step_s);
                if Instant::now() >= due || b.in_lockstep() {
                    break;
                }
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        wait_s += w0.elapsed().as_secs_f64();
        if let Some(why) = why {
            break why;
        }
        let c1 = Instant::now();
        let status = b.advance();
        c += c1.elapsed().as_secs_f64();
        compute_s += c;
        compute_max_s = compute_max_s.max(c);
        if status == Status::Ended {
            break "non-finite state";
        }
        k += 1;
    };
    let wall_time_s = clock.elapsed().as_secs_f64();
    let n = b.counters.steps.max(1) as f64;
    let cnt = b.counters;
    let stats = StepStats {
        steps: cnt.steps,
        lockstep_steps: cnt.lockstep_steps,
        first_actuator_step: cnt.first_actuator_step,
        lockstep_flag: cnt.lockstep_flag,
        actuator_messages: cnt.actuator_messages,
        step_s,
        physics_substeps: b.physics_substeps(),
        compute_mean_us: compute_s / n * 1e6,
        compute_max_us: compute_max_s * 1e6,
        wait_mean_us: wait_s / n * 1e6,
        sim_time_s: b.t_s(),
        wall_time_s,
        end: end.to_string(),
        lockstep: b.lockstep_counters(),
        rx: link.decoder.stats.into(),
        send_failures: link.send_failures,
    };
    (b.finish(wall_time_s), stats)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
