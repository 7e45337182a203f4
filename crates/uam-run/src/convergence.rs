//! Step convergence: how far a run's logged trajectory lies from the same run (same scenario and
//! seed) at another physics step, row by row (docs/ACCURACY.md).
//!
//! Rows are on the position loop's grid, which does not depend on the physics step, so row `i` of
//! both logs is the same instant. The deviation is the worst over the rows both runs logged of:
//! - end-effector position: `|p_e - p_e'|` (3-D) \[m\];
//! - structure position: the push target `(ps_x, ps_y)` and the structure's origin
//!   `(structure_x, structure_y)`, the larger of the two planar distances \[m\];
//! - attitude: the largest of the roll, pitch and yaw differences (yaw wrapped to (-pi, pi]) \[rad\].
//!
//! [`shadowed_deviation`] is the comparison for a closed loop with discrete decisions: the flight
//! software's push reference switches on thresholds of sampled measurements (Algorithm 1's
//! structure-at-rest test, the safety envelope's hold and back-off, the door's yaw test, the
//! phases, a box's face switches), and so does the plant: its stick-slip friction lets a structure
//! break away where the push reaches the static limit. Where a quantity lies within the step's
//! error of such a threshold (a tie), the two runs decide a tick apart, and the reference run
//! itself would decide the other way under a change of that size: the trajectory is then not a
//! continuous function of the step, or of anything else. The shadowed comparison holds the coarse
//! run to the fine one up to the first tick where their decisions differ, then to the fine run
//! continued from the coarse run's own state one tick before that decision ([`Sim::refine_step`]),
//! and so on: every row is compared with an exact (fine) solution of the same closed loop through a
//! nearby state, the accepted standard for hybrid systems (the coarse solution shadows a fine
//! one), and a tie costs no tolerance.

use crate::log::RunLog;
use crate::runner::{Setup, planar_task};
use crate::sim::{Sim, Start, Status};
use uam_control::{Controller, FlightController};

/// Worst deviation between two logs of one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviation {
    /// End-effector position \[m\].
    pub end_effector_m: f64,
    /// Structure position \[m\].
    pub structure_m: f64,
    /// Attitude \[rad\].
    pub attitude_rad: f64,
    /// Time of the worst end-effector deviation \[s\].
    pub t_end_effector_s: f64,
    /// Rows compared (both logs); the logs' lengths may differ if one run ended early.
    pub rows: usize,
    /// Whether both logs have the same length.
    pub same_length: bool,
}

/// Wraps an angle difference into (-pi, pi].
fn wrap(a: f64) -> f64 {
    let t = core::f64::consts::TAU;
    a - t * ((a + core::f64::consts::PI) / t).floor()
}

/// The worst deviation of `a` from `b` over the rows both logged.
///
/// # Panics
/// If row times differ by more than 1 us (the logs are not on one grid).
pub fn deviation(a: &RunLog, b: &RunLog) -> Deviation {
    let mut d = Deviation {
        rows: a.rows.len().min(b.rows.len()),
        same_length: a.rows.len() == b.rows.len(),
        ..Deviation::default()
    };
    for (x, y) in a.rows.iter().zip(&b.rows) {
        assert!((x.t_s - y.t_s).abs() < 1e-6, "rows at {} s and {} s", x.t_s, y.t_s);
        let ee = ((x.pe_x_m - y.pe_x_m).powi(2)
            + (x.pe_y_m - y.pe_y_m).powi(2)
            + (x.pe_z_m - y.pe_z_m).powi(2))
        .sqrt();
        if ee > d.end_effector_m {
            d.end_effector_m = ee;
            d.t_end_effector_s = x.t_s;
        }
        let target = (x.ps_x_m - y.ps_x_m).hypot(x.ps_y_m - y.ps_y_m);
        let origin = (x.structure_x_m - y.structure_x_m).hypot(x.structure_y_m - y.structure_y_m);
        d.structure_m = d.structure_m.max(target).max(origin);
        let att = (x.roll_rad - y.roll_rad)
            .abs()
            .max((x.pitch_rad - y.pitch_rad).abs())
            .max(wrap(x.yaw_rad - y.yaw_rad).abs());
        d.attitude_rad = d.attitude_rad.max(att);
    }
    d
}

/// The discrete decisions on one position tick: the flight software's (the push reference's
/// phase, Algorithm 1's structure-at-rest test, the door's yaw test, the safety envelope's state,
/// and a box task's phase, side, transit waypoint and count of approaches) and the plant's (how
/// often the structure broke away: ticks where it slides, [`Sim::structure_sliding`], after a tick
/// where it did not). Equal on two runs while they decide alike. The plant's is a count, not the
/// mode itself: a structure coming to rest enters the stick band at a well-defined instant, but
/// the band's edge can fall on either side of a tick, while a break-away under a slowly rising
/// push is the ill-conditioned threshold (the door's 50 ms apart on door-95cm seed 71,
/// docs/ACCURACY.md).
#[derive(Debug, Clone, Copy)]
pub struct Decisions {
    phase: u8,
    at_rest: bool,
    deferred: bool,
    envelope: u8,
    planar: Option<(u8, usize, usize)>,
    face_switches: u32,
    breakaways: u32,
    /// Whether the structure slid on this tick (what the next tick's count starts from; not
    /// compared).
    sliding: bool,
}

impl PartialEq for Decisions {
    fn eq(&self, o: &Self) -> bool {
        self.same_flight(o) && self.breakaways == o.breakaways
    }
}

impl Eq for Decisions {}

impl Decisions {
    /// Whether the flight software decided alike.
    fn same_flight(&self, o: &Self) -> bool {
        (self.phase, self.at_rest, self.deferred, self.envelope, self.planar, self.face_switches)
            == (o.phase, o.at_rest, o.deferred, o.envelope, o.planar, o.face_switches)
    }

    /// The decisions of the tick `sim` just logged, after those of the tick before (`previous`).
    fn of(c: &Controller, sim: &mut Sim, previous: Option<&Decisions>) -> Self {
        let it = &c.last_position_output().internals;
        let sliding = sim.structure_sliding();
        Self {
            phase: it.phase.as_index(),
            at_rest: it.structure_at_rest,
            deferred: it.forward_deferred,
            envelope: it.envelope.as_index(),
            planar: c.planar_state().map(|r| (r.phase() as u8, r.side(), r.next_waypoint())),
            face_switches: c.contact_switches(),
            breakaways: breakaways_after(previous, sliding),
            sliding,
        }
    }
}

/// The break-away count of a tick on which the structure slides (`sliding`) or not, after the
/// tick `previous` (the first tick: none, and a structure sliding from the start has not broken
/// away).
fn breakaways_after(previous: Option<&Decisions>, sliding: bool) -> u32 {
    let (before, was_sliding) = previous.map_or((0, true), |p| (p.breakaways, p.sliding));
    before + u32::from(sliding && !was_sliding)
}

/// A run with its decisions per log row.
struct Traced {
    log: RunLog,
    decisions: Vec<Decisions>,
}

/// Steps `sim` with `controller` to the end, noting the decisions of every logged row.
fn trace(mut sim: Sim, mut controller: Controller, mut decisions: Vec<Decisions>) -> Traced {
    loop {
        let rows = sim.log().rows.len();
        let status = sim.step(&mut controller);
        if sim.log().rows.len() > rows {
            let d = Decisions::of(&controller, &mut sim, decisions.last());
            decisions.push(d);
        }
        if status == Status::Ended {
            break;
        }
    }
    Traced { log: sim.log().clone(), decisions }
}

/// The built-in flight software of a setup, as [`crate::runner::run_setup`] flies it.
fn controller_of(setup: &Setup) -> Controller {
    let mut c = Controller::new(setup.controller);
    c.set_planar_task(planar_task(setup));
    c
}

/// The coarse run stepped to the start of the step that logs row `row`, its state and the
/// decisions of the rows before.
fn coarse_at_row(setup: &Setup, row: usize) -> (Sim, Controller, Vec<Decisions>) {
    let mut sim = Sim::new(setup, Start::Hovering);
    let mut controller = controller_of(setup);
    let mut decisions = Vec::new();
    loop {
        let rows = sim.log().rows.len();
        if rows == row && sim.position_due() {
            return (sim, controller, decisions);
        }
        let status = sim.step(&mut controller);
        if sim.log().rows.len() > rows {
            let d = Decisions::of(&controller, &mut sim, decisions.last());
            decisions.push(d);
        }
        assert!(status == Status::Running, "the coarse run ended before row {row}");
    }
}

/// The first row at or after `from` where two runs decided differently: the flight software on
/// that row, or the plant on that row and the next. (A break-away falls between two ticks, so one
/// at nearly the same instant in both runs may still be logged a tick apart: a parting of one row
/// is no tie, the rows on either side are compared as they are.)
fn first_parting(a: &[Decisions], b: &[Decisions], from: usize) -> Option<usize> {
    let n = a.len().min(b.len());
    let plant_parts = |i: usize| i < n && a[i].breakaways != b[i].breakaways;
    (from..n).find(|&i| !a[i].same_flight(&b[i]) || (plant_parts(i) && plant_parts(i + 1)))
}

/// The worst deviation over rows `[from, to)` of two logs.
fn deviation_between(a: &RunLog, b: &RunLog, from: usize, to: usize) -> Deviation {
    let cut =
        |l: &RunLog| RunLog { rows: l.rows[from.min(l.rows.len())..to.min(l.rows.len())].to_vec() };
    deviation(&cut(a), &cut(b))
}

/// The worse of two deviations, entry by entry.
fn worse(a: Deviation, b: Deviation) -> Deviation {
    Deviation {
        end_effector_m: a.end_effector_m.max(b.end_effector_m),
        structure_m: a.structure_m.max(b.structure_m),
        attitude_rad: a.attitude_rad.max(b.attitude_rad),
        t_end_effector_s: if b.end_effector_m > a.end_effector_m {
            b.t_end_effector_s
        } else {
            a.t_end_effector_s
        },
        rows: a.rows + b.rows,
        same_length: a.same_length && b.same_length,
    }
}

/// The coarse run against the fine one, with decisions ([`shadowed_deviation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Shadowed {
    /// The coarse run against the fine run from the start, every row (the plain comparison).
    pub direct: Deviation,
    /// The coarse run against the fine runs it shadows: from the start to the first parting of
    /// the decisions, then against the fine run continued from the coarse state a row before it,
    /// and so on. Its `rows` are the coarse run's rows; `same_length` is the last fine run's.
    pub shadowed: Deviation,
    /// The times \[s\] of the rows where the decisions parted (each a tie), in order.
    pub ties_s: Vec<f64>,
    /// Whether the last fine run decided like the coarse run on every row (false: a tie the
    /// continuation from one row before did not resolve the coarse run's way, or more ties than
    /// allowed; `shadowed` then includes the rows after it).
    pub resolved: bool,
    /// The coarse run's log.
    pub coarse: RunLog,
    /// The last fine run's log (the continuation from the last tie, or the fine run from the
    /// start).
    pub fine: RunLog,
}

/// The coarse run of `setup` against the same run at its step divided by `factor`, shadowed
/// across ties of the flight software's decisions (module documentation), with at most
/// `max_ties` continuations. The setup's built-in controller flies (a custom controller's
/// decisions are not known here).
///
/// # Panics
/// If the setup has a custom controller, or `factor` is 0.
pub fn shadowed_deviation(setup: &Setup, factor: u64, max_ties: usize) -> Shadowed {
    assert!(setup.scenario.custom_controller.is_none(), "the built-in controller only");
    let coarse = trace(Sim::new(setup, Start::Hovering), controller_of(setup), Vec::new());
    let fine_start = {
        let mut sim = Sim::new(setup, Start::Hovering);
        sim.refine_step(factor);
        trace(sim, controller_of(setup), Vec::new())
    };
    let direct = deviation(&coarse.log, &fine_start.log);
    let mut fine = fine_start;
    let mut from = 0;
    let mut shadowed = Deviation { same_length: true, ..Deviation::default() };
    let mut ties_s = Vec::new();
    let resolved = loop {
        let parting = first_parting(&coarse.decisions, &fine.decisions, from);
        let Some(p) = parting.filter(|_| ties_s.len() < max_ties) else {
            let end = coarse.log.rows.len().max(fine.log.rows.len());
            let mut last = deviation_between(&coarse.log, &fine.log, from, end);
            last.same_length = coarse.log.rows.len() == fine.log.rows.len();
            shadowed = worse(shadowed, last);
            shadowed.same_length = last.same_length;
            break parting.is_none();
        };
        shadowed = worse(shadowed, deviation_between(&coarse.log, &fine.log, from, p));
        // Continue at the fine step from the coarse state a row before the parting (that row is
        // then decided from the same state; the parting row from one tick of fine integration).
        let restart = p.saturating_sub(1);
        if !ties_s.is_empty() && restart <= from {
            // The continuation parted on its first row again: the tie is finer than one tick of
            // the coarse step's local error.
            let mut rest = deviation_between(&coarse.log, &fine.log, p, coarse.log.rows.len());
            rest.same_length = coarse.log.rows.len() == fine.log.rows.len();
            shadowed = worse(shadowed, rest);
            break false;
        }
        ties_s.push(coarse.log.rows[p].t_s);
        let (mut sim, controller, decisions) = coarse_at_row(setup, restart);
        sim.refine_step(factor);
        fine = trace(sim, controller, decisions);
        from = restart;
    };
    shadowed.rows = coarse.log.rows.len();
    Shadowed { direct, shadowed, ties_s, resolved, coarse: coarse.log, fine: fine.log }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::LogRow;

    /// The plant's decision is the count of break-aways: a tick that slides after one that did not
    /// adds one, coming to rest adds none; two runs differ in it only from one's break-away to the
    /// other's, and the sliding flag itself is not compared.
    #[test]
    fn break_aways_are_counted_and_compared_by_count() {
        let base = Decisions {
            phase: 0,
            at_rest: false,
            deferred: false,
            envelope: 0,
            planar: None,
            face_switches: 0,
            breakaways: 0,
            sliding: true,
        };
        let mut ticks: Vec<Decisions> = Vec::new();
        // Starts sliding (a wall, or a structure already moving), stops, breaks away, stops,
        // breaks away again.
        for sliding in [true, true, false, false, true, true, false, true] {
            let n = breakaways_after(ticks.last(), sliding);
            ticks.push(Decisions { breakaways: n, sliding, ..base });
        }
        let counts: Vec<u32> = ticks.iter().map(|d| d.breakaways).collect();
        assert_eq!(counts, [0, 0, 0, 0, 1, 1, 1, 2]);
        // The sliding flag alone does not part two runs; the count does.
        assert_eq!(ticks[5], Decisions { sliding: false, ..ticks[5] });
        assert_ne!(ticks[4], ticks[3]);
        assert_eq!(first_parting(&ticks, &ticks, 0), None);
        // A break-away one tick later in the other run is no tie; two ticks later is one.
        let mut later = ticks.clone();
        later[4] = Decisions { breakaways: 0, sliding: false, ..later[4] };
        assert_eq!(first_parting(&ticks, &later, 0), None);
        later[5] = Decisions { breakaways: 0, sliding: false, ..later[5] };
        assert_eq!(first_parting(&ticks, &later, 0), Some(4));
        // The flight software's decisions part on their first row.
        let mut other = ticks.clone();
        other[6].envelope = 1;
        assert_eq!(first_parting(&ticks, &other, 0), Some(6));
    }

    #[test]
    fn deviation_takes_the_worst_row_and_wraps_yaw() {
        let row = |t: f64, x: f64, yaw: f64| LogRow {
            t_s: t,
            pe_x_m: x,
            yaw_rad: yaw,
            ..LogRow::default()
        };
        let a = RunLog { rows: vec![row(0.0, 0.0, 3.1), row(0.01, 1.0, 0.0)] };
        let b = RunLog { rows: vec![row(0.0, 0.003, -3.1), row(0.01, 1.004, 0.01)] };
        let d = deviation(&a, &b);
        assert!((d.end_effector_m - 0.004).abs() < 1e-12);
        assert_eq!(d.t_end_effector_s, 0.01);
        assert!((d.attitude_rad - (core::f64::consts::TAU - 6.2)).abs() < 1e-12);
        assert!(d.same_length && d.rows == 2);
    }
}
