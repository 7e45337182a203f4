//! Step convergence: how far a run's logged trajectory lies from the same run (same scenario and
//! seed) at another physics step, row by row (docs/ACCURACY.md).
//!
//! Rows are on the position loop's grid, which does not depend on the physics step, so row `i` of
//! both logs is the same instant. The deviation is the worst over the rows both runs logged of:
//! - end-effector position: `|p_e - p_e'|` (3-D) \[m\];
//! - structure position: the push target `(ps_x, ps_y)` and the structure's origin
//!   `(structure_x, structure_y)`, the larger of the two planar distances \[m\];
//! - attitude: the largest of the roll, pitch and yaw differences (yaw wrapped to (-pi, pi]) \[rad\].

use crate::log::RunLog;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::LogRow;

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
