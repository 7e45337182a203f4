//! An in-process rehearsal: the emulator ([`crate::emulator::SitlVehicle`]) and `uam fly`'s
//! companion ([`crate::companion::Companion`]) exchanging MAVLink messages in memory, in
//! simulated time (both clocks are the vehicle's), deterministic for a scenario and seed. What
//! `uam sitl --mavlink` + `uam fly` do over a socket, without the socket and the wall clock.

use crate::companion::{COMPANION, COMPANION_SYSTEM, Companion};
use crate::emulator::{InnerLoop, SYSTEM_ID, SitlVehicle};
use uam_mavlink::mavlink::MavHeader;
use uam_run::runner::{RunResult, Setup};

/// What a rehearsal gave.
pub struct Rehearsal {
    /// The vehicle's log, outcome and summary over the task (from the start to the end of the
    /// companion's task, judged by the stepping core as `uam run`'s).
    pub run: RunResult,
    /// The same over the whole flight (take-off to disarm).
    pub flight: RunResult,
    /// The companion's result (`Ok` after landing and disarming).
    pub companion: Result<(), String>,
    /// The vehicle (counters, events, the core).
    pub vehicle: SitlVehicle,
    /// The companion (its log and counters).
    pub fly: Companion,
}

fn header(system_id: u8, component_id: u8) -> MavHeader {
    MavHeader { system_id: system_id.into(), component_id, sequence: 0 }
}

/// Flies a prepared scenario through the emulator with `inner` as its inner loop, the companion
/// running the task; stops when the companion is done or after `max_s` of simulated time.
pub fn rehearse(setup: &Setup, inner: InnerLoop, max_s: f64) -> Rehearsal {
    rehearse_with_link(setup, inner, max_s, |_, _, _, _| true)
}

/// [`rehearse`] with a link that delivers to the companion only the vehicle's messages for which
/// `deliver(t_s, component_id, message, companion_in_task)` holds (a lossy or cut link: a
/// motion-capture stream that stops, say).
pub fn rehearse_with_link(
    setup: &Setup,
    inner: InnerLoop,
    max_s: f64,
    mut deliver: impl FnMut(f64, u8, &uam_mavlink::MavMessage, bool) -> bool,
) -> Rehearsal {
    let comp = uam_mavlink::px4::MOCAP_COMPONENT_ID;
    let mut v = SitlVehicle::new(setup, inner, comp);
    let mut c = Companion::new(setup, comp, 0.2);
    let mut last_mocap = [f64::NEG_INFINITY; 2];
    let from_companion = (COMPANION_SYSTEM, COMPANION);
    let n_max = (max_s / v.dt_s()).round() as u64;
    let mut task_end_s = f64::INFINITY;
    let mut was_in_task = false;
    for _ in 0..n_max {
        v.step();
        let t = v.t_s();
        let mut to_companion = v.telemetry();
        to_companion.extend(v.mocap(&mut last_mocap));
        for (cid, m) in &to_companion {
            if deliver(t, *cid, m, c.in_task()) {
                c.handle(&header(SYSTEM_ID, *cid), m, t);
            }
        }
        for m in c.poll(t) {
            for (cid, reply) in v.handle(from_companion, &m) {
                c.handle(&header(SYSTEM_ID, cid), &reply, t);
            }
        }
        if was_in_task && !c.in_task() && task_end_s.is_infinite() {
            task_end_s = t;
        }
        was_in_task = c.in_task();
        if c.result().is_some() {
            break;
        }
    }
    let (log, outcome, summary) = v.result(0.0);
    let run = v.result_until(task_end_s);
    let companion = c.result().cloned().unwrap_or_else(|| Err(format!("not done in {max_s} s")));
    Rehearsal { run, flight: RunResult { log, outcome, summary }, companion, vehicle: v, fly: c }
}
