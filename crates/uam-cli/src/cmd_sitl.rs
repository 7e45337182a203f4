//! `uam sitl SCENARIO --mavlink ADDR [--out DIR] [--signing-key FILE] [--inner-loop px4|dob]`:
//! the simulator as a PX4 vehicle on MAVLink 2, in real time (`uam_flight::emulator` has the vehicle; this
//! file the link and the clock). On SIGINT or SIGTERM (or after `--duration-s`) it writes
//! `log.csv` and `summary.json` (the fields of `uam run`) and `sitl.json` (link counters, events)
//! into DIR and exits 0.

use crate::error::{CliError, io_error};
use crate::output::write_run;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use uam_flight::emulator::{AUTOPILOT_COMPONENT, InnerLoop, SYSTEM_ID, SitlVehicle};
use uam_mavlink::link::{Link, read_key_file};
use uam_mavlink::mavlink::dialects::common::MavResult;
use uam_run::Scenario;
use uam_run::runner::{RunResult, prepare};

/// Arguments of `uam sitl`. The vehicle's link is `--mavlink` (a ground station or companion
/// computer connects there); other back ends (e.g. a PX4 SITL on TCP) can be added beside it.
#[derive(Debug, clap::Args)]
pub struct SitlArgs {
    /// Scenario file (robot, structure, initial position, sensors).
    pub scenario: PathBuf,
    /// MAVLink address the vehicle serves: udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT or
    /// tcpout:HOST:PORT.
    #[arg(long)]
    pub mavlink: Option<String>,
    /// Output folder (default `out/sitl-<scenario name>`, with `--mavlink` and `--px4` alike).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// MAVLink 2 signing key file (64 hexadecimal characters); unsigned or wrongly signed packets
    /// are then ignored.
    #[arg(long)]
    pub signing_key: Option<PathBuf>,
    /// Inner loop: px4 (PX4-style attitude P-PID) or dob (the paper's, with the attitude DOB);
    /// also the parameter UAM_ATT_CTRL (0 or 1).
    #[arg(long, default_value = "dob")]
    pub inner_loop: String,
    /// Component id of the motion-capture stream of the structure's pose.
    #[arg(long, default_value_t = uam_mavlink::px4::MOCAP_COMPONENT_ID)]
    pub structure_component: u8,
    /// Stop by itself after this many seconds (as on SIGINT); default: run until signalled.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// PX4 SITL's external simulator instead of `--mavlink` (docs/PX4_SITL.md).
    #[command(flatten)]
    pub px4: crate::sitl_px4::Px4Options,
}

/// The output folder without `--out`, for `--mavlink` and `--px4` alike: `out/sitl-<scenario name>`.
pub fn default_out(scenario_name: &str) -> PathBuf {
    PathBuf::from("out").join(format!("sitl-{scenario_name}"))
}

/// The vehicle's clock may lag the wall clock by this much \[s\] before it slips (see the loop).
const MAX_LAG_S: f64 = 0.02;

/// Parses `--inner-loop`.
fn inner_loop(s: &str) -> Result<InnerLoop, CliError> {
    match s {
        "px4" => Ok(InnerLoop::Px4),
        "dob" => Ok(InnerLoop::Dob),
        _ => Err(CliError::BadInput(format!("--inner-loop: got `{s}` (allowed: px4, dob)"))),
    }
}

/// Runs `uam sitl`.
pub fn run(a: &SitlArgs) -> Result<(), CliError> {
    let scenario = Scenario::from_file(&a.scenario)?;
    let setup = prepare(&scenario)?;
    // One rule for both back ends: `--out`, else out/sitl-<scenario name>.
    let out = a.out.clone().unwrap_or_else(|| default_out(&scenario.name));
    if let Some(ep) = &a.px4.px4 {
        if a.mavlink.is_some() {
            return Err(CliError::BadInput(
                "--px4 and --mavlink: give one (allowed: --mavlink ADDR or --px4 tcpin:HOST:PORT)"
                    .into(),
            ));
        }
        // The HIL interface has no MAVLink signing, no emulated inner loop (PX4 flies) and no
        // motion-capture stream: these options would be ignored, so they are errors.
        let default_component = uam_mavlink::px4::MOCAP_COMPONENT_ID;
        if a.signing_key.is_some()
            || a.inner_loop != "dob"
            || a.structure_component != default_component
        {
            return Err(CliError::BadInput(
                "--px4: --signing-key, --inner-loop and --structure-component apply to --mavlink \
                 only (allowed with --px4: --out, --duration-s, --step-s, --px4-params)"
                    .into(),
            ));
        }
        return crate::sitl_px4::run(&a.scenario, Some(&out), a.duration_s, &a.px4, ep);
    }
    let inner = inner_loop(&a.inner_loop)?;
    let Some(addr) = &a.mavlink else {
        return Err(CliError::BadInput(
            "--mavlink: missing (allowed: udpin:HOST:PORT, udpout:HOST:PORT, tcpin:..., tcpout:...)"
                .into(),
        ));
    };
    if a.duration_s.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
        return Err(CliError::BadInput(
            "--duration-s: allowed: a positive number of seconds".into(),
        ));
    }
    let key = match &a.signing_key {
        Some(p) => Some(read_key_file(p).map_err(CliError::BadInput)?),
        None => None,
    };
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
    let mut link = Link::open(addr, SYSTEM_ID, AUTOPILOT_COMPONENT, key.as_ref())
        .map_err(|e| CliError::BadInput(format!("--mavlink: {e}")))?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // Only fails if a handler is already set (one per process).
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let mut v = SitlVehicle::new(&setup, inner, a.structure_component);
    eprintln!(
        "uam sitl: {} on {addr} ({}, inner loop {}); Ctrl-C to stop",
        scenario.name,
        if key.is_some() { "signed" } else { "unsigned" },
        a.inner_loop
    );
    // The vehicle's clock is the wall clock minus what it gave up (`slipped_s`). Each pass steps the
    // physics in fixed steps up to it, serving the link after every position-loop period of
    // physics (so telemetry leaves, and setpoints are taken, at their simulated times even while
    // catching up). When the process was kept from running (a loaded machine) and the lag exceeds
    // MAX_LAG_S, the excess is given up instead of being simulated in one burst on stale
    // setpoints: the vehicle's time (in every time stamp it sends) then runs behind the wall
    // clock, and `uam fly`, clocked by those time stamps, stays in step with it. sitl.json
    // reports the time given up and the largest lag.
    let clock = Instant::now();
    let mut rx = Vec::new();
    let mut last_mocap = [f64::NEG_INFINITY; 2];
    let mut max_lag_s: f64 = 0.0;
    let mut slipped_s: f64 = 0.0;
    let mut slips: u64 = 0;
    let dt = v.dt_s();
    let serve_every = setup.position_steps.max(1);
    let mut serve = |link: &mut Link, v: &mut SitlVehicle, last_mocap: &mut [f64; 2]| {
        link.poll(&mut rx);
        for (h, m) in rx.drain(..) {
            for (comp, reply) in v.handle((h.system_id.min(255) as u8, h.component_id), &m) {
                link.send_from(comp, &reply);
            }
        }
        for c in link.decoder.take_unknown_commands() {
            if v.unknown_command(c.target_system) {
                link.send_command_ack_raw(
                    AUTOPILOT_COMPONENT,
                    &c,
                    MavResult::MAV_RESULT_UNSUPPORTED,
                );
            }
        }
        if link.has_peer() {
            for (comp, m) in v.telemetry() {
                link.send_from(comp, &m);
            }
            for (comp, m) in v.mocap(last_mocap) {
                link.send_from(comp, &m);
            }
        }
    };
    while !stop.load(Ordering::SeqCst) {
        let wall = clock.elapsed().as_secs_f64();
        if a.duration_s.is_some_and(|d| wall >= d) {
            break;
        }
        let mut target = wall - slipped_s;
        let lag = target - v.t_s();
        max_lag_s = max_lag_s.max(lag);
        if lag > MAX_LAG_S {
            slipped_s += lag - MAX_LAG_S;
            slips += 1;
            target = v.t_s() + MAX_LAG_S;
        }
        let mut n = 0u64;
        while v.t_s() + dt <= target {
            v.step();
            n += 1;
            if n.is_multiple_of(serve_every) {
                serve(&mut link, &mut v, &mut last_mocap);
            }
        }
        serve(&mut link, &mut v, &mut last_mocap);
        // Sleep to the next step's wall time (at least a little, so a fast machine idles).
        let next_wall = v.t_s() + dt + slipped_s;
        let ahead = next_wall - clock.elapsed().as_secs_f64();
        std::thread::sleep(Duration::from_secs_f64(ahead.clamp(0.0002, 0.002)));
    }
    let wall = clock.elapsed().as_secs_f64();
    let (log, outcome, summary) = v.result(wall);
    write_run(&out, &RunResult { log, outcome, summary: summary.clone() })?;
    let st = link.decoder.stats;
    let report = serde_json::json!({
        "sim_time_s": v.t_s(),
        "wall_time_s": wall,
        "max_lag_s": max_lag_s,
        "slipped_s": slipped_s,
        "slips": slips,
        "inner_loop": inner.name(),
        "signed": key.is_some(),
        "rx": {
            "accepted": st.accepted, "garbage_bytes": st.garbage_bytes, "truncated": st.truncated,
            "bad_crc": st.bad_crc, "bad_flags": st.bad_flags, "mavlink1": st.mavlink1,
            "unparseable": st.unparseable, "unsigned": st.unsigned, "bad_signature": st.bad_signature,
            "unknown_commands": st.unknown_commands,
            "dropped_frames": st.dropped_frames(),
        },
        "counters": v.counters,
        "send_failures": link.send_failures,
        "events": v.events.iter().map(|(t, e)| serde_json::json!({"t_s": t, "event": e})).collect::<Vec<_>>(),
    });
    let path = out.join("sitl.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report).expect("json"))
        .map_err(|e| io_error(&path, e))?;
    println!(
        "{}: sitl stopped after {:.1} s ({}); wrote {}",
        summary.scenario,
        v.t_s(),
        summary.outcome,
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One output rule for both back ends (`--mavlink` and `--px4`), beside `uam fly`'s.
    #[test]
    fn default_output_folder() {
        assert_eq!(default_out("cart-42kg"), PathBuf::from("out/sitl-cart-42kg"));
        assert!(inner_loop("px4").is_ok() && inner_loop("dob").is_ok());
        assert!(inner_loop("pid").is_err());
    }
}
