//! `uam reproduce --seeds N`: the spread of each experiment's traces over the seeds
//! (`spread.png`, `spread.svg` in every experiment's folder).
//!
//! Every run's log is sampled on a common time grid (zero-order hold: the last logged row at or
//! before each grid time; after a run that ended early, nothing). At each grid time the figure
//! shades the 5-95 % band of the values over the seeds (nearest rank, as `report.md`'s spreads),
//! draws their median dashed, and the line of the first seed set (the shipped seed without
//! `--skip-shipped`) solid, in four stacked panels: the end-effector along the push, pitch and its
//! reference, yaw and its reference, the true contact force.

use crate::plot::{FONT_FAMILY, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use uam_run::{LogRow, RunLog};

/// Period of the common time grid \[s\].
pub const GRID_DT_S: f64 = 0.02;

/// One sampled trace.
struct Trace {
    label: &'static str,
    get: fn(&LogRow) -> f64,
    panel: usize,
    color: RGBColor,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(90, 90, 90);

const TRACES: [Trace; 6] = [
    Trace { label: "p_e along x [m]", get: |r| r.pe_x_m, panel: 0, color: BLUE },
    Trace { label: "pitch [deg]", get: |r| r.pitch_rad.to_degrees(), panel: 1, color: ORANGE },
    Trace {
        label: "pitch ref [deg]",
        get: |r| r.pitch_ref_rad.to_degrees(),
        panel: 1,
        color: GREY,
    },
    Trace { label: "yaw [deg]", get: |r| r.yaw_rad.to_degrees(), panel: 2, color: GREEN },
    Trace { label: "yaw ref [deg]", get: |r| r.yaw_ref_rad.to_degrees(), panel: 2, color: GREY },
    Trace { label: "contact force [N]", get: |r| r.contact_force_n, panel: 3, color: RED },
];

const PANELS: [&str; 4] = ["end-effector x [m]", "pitch [deg]", "yaw [deg]", "contact force [N]"];

/// The traces of one run on the grid: `values[trace][k]` at `k * GRID_DT_S` (NaN after the run's end).
#[derive(Debug, Clone)]
pub struct SampledRun {
    /// The run's seed.
    pub seed: u64,
    values: Vec<Vec<f64>>,
}

/// Samples a run's log on the grid `0, GRID_DT_S, ...` up to `t_end_s`.
pub fn sample(log: &RunLog, seed: u64, t_end_s: f64) -> SampledRun {
    let n = (t_end_s / GRID_DT_S).floor() as usize + 1;
    let rows = &log.rows;
    let last_t = rows.last().map(|r| r.t_s).unwrap_or(f64::NEG_INFINITY);
    let mut values = vec![vec![f64::NAN; n]; TRACES.len()];
    let mut j = 0;
    for k in 0..n {
        let t = k as f64 * GRID_DT_S;
        if rows.is_empty() || t > last_t + 1e-9 {
            break;
        }
        while j + 1 < rows.len() && rows[j + 1].t_s <= t + 1e-9 {
            j += 1;
        }
        for (i, tr) in TRACES.iter().enumerate() {
            values[i][k] = (tr.get)(&rows[j]);
        }
    }
    SampledRun { seed, values }
}

/// `(5 %, median, 95 %)` of the finite values (nearest rank), if any.
pub fn band(values: &mut Vec<f64>) -> Option<(f64, f64, f64)> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let q =
        |p: f64| values[((p * (values.len() - 1) as f64).round() as usize).min(values.len() - 1)];
    Some((q(0.05), q(0.5), q(0.95)))
}

/// Band of one trace over the runs: per grid index, `(t, lo, median, hi)` where any run has a value.
fn trace_band(runs: &[SampledRun], i: usize) -> Vec<(f64, f64, f64, f64)> {
    let n = runs.iter().map(|r| r.values[i].len()).max().unwrap_or(0);
    (0..n)
        .filter_map(|k| {
            let mut v: Vec<f64> = runs.iter().filter_map(|r| r.values[i].get(k).copied()).collect();
            band(&mut v).map(|(lo, m, hi)| (k as f64 * GRID_DT_S, lo, m, hi))
        })
        .collect()
}

/// Writes `spread.png` and `spread.svg` into `dir`: the band over `runs`, and the line of
/// `runs[0]` (the first seed set's run).
pub fn write_spread(dir: &Path, title: &str, runs: &[SampledRun]) -> Result<(), String> {
    register_font()?;
    let size = (1000, 1200);
    let png = dir.join("spread.png");
    let svg = dir.join("spread.svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, title, runs)?;
        root.present().map_err(|e| format!("{}: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, title, runs)?;
        root.present().map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    runs: &[SampledRun],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the spread figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FONT_FAMILY, 22)).map_err(err)?;
    let areas = root.split_evenly((PANELS.len(), 1));
    let bands: Vec<Vec<(f64, f64, f64, f64)>> =
        (0..TRACES.len()).map(|i| trace_band(runs, i)).collect();
    let t_end = bands.iter().flatten().map(|b| b.0).fold(1e-3_f64, f64::max);
    for (pi, (area, y_label)) in areas.iter().zip(PANELS).enumerate() {
        let members: Vec<usize> = (0..TRACES.len()).filter(|&i| TRACES[i].panel == pi).collect();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &i in &members {
            for b in &bands[i] {
                lo = lo.min(b.1);
                hi = hi.max(b.3);
            }
            if let Some(r) = runs.first() {
                for v in r.values[i].iter().filter(|v| v.is_finite()) {
                    lo = lo.min(*v);
                    hi = hi.max(*v);
                }
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let last = pi + 1 == PANELS.len();
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(if last { 40 } else { 20 })
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(y_label).label_style((FONT_FAMILY, 14)).axis_desc_style((FONT_FAMILY, 15));
        if last {
            mesh.x_desc("time [s]");
        }
        mesh.draw().map_err(err)?;
        for &i in &members {
            let tr = &TRACES[i];
            let b = &bands[i];
            let color = tr.color;
            // The 5-95 % band as one closed polygon: the 95 % edge forward, the 5 % edge back.
            let mut poly: Vec<(f64, f64)> = b.iter().map(|x| (x.0, x.3)).collect();
            poly.extend(b.iter().rev().map(|x| (x.0, x.1)));
            if poly.len() >= 3 {
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.25).filled())))
                    .map_err(err)?
                    .label(format!("{} 5-95 %", tr.label))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.25).filled())
                    });
            }
            let med: Vec<(f64, f64)> = b.iter().map(|x| (x.0, x.2)).collect();
            chart
                .draw_series(DashedLineSeries::new(med, 5, 4, color.stroke_width(1)))
                .map_err(err)?
                .label(format!("{} median", tr.label))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], color));
            if let Some(r) = runs.first() {
                let pts: Vec<(f64, f64)> = r.values[i]
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(k, v)| (k as f64 * GRID_DT_S, *v))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(err)?
                    .label(format!("{} seed {}", tr.label, r.seed))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT_FAMILY, 12))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(n: usize, f: impl Fn(f64) -> f64) -> RunLog {
        RunLog {
            rows: (0..n)
                .map(|k| {
                    let t = k as f64 * 0.01;
                    LogRow { t_s: t, pe_x_m: f(t), ..LogRow::default() }
                })
                .collect(),
        }
    }

    #[test]
    fn sampling_holds_the_last_row_and_stops_at_the_runs_end() {
        let s = sample(&log(101, |t| t), 1, 2.0);
        assert_eq!(s.values[0].len(), 101);
        assert!((s.values[0][50] - 1.0).abs() < 1e-12, "{}", s.values[0][50]);
        // The log ends at 1 s: nothing after it.
        assert!(s.values[0][51].is_nan());
    }

    #[test]
    fn band_is_the_nearest_rank_5_50_95_of_the_finite_values() {
        let mut v: Vec<f64> = (0..=100).map(f64::from).collect();
        v.push(f64::NAN);
        assert_eq!(band(&mut v), Some((5.0, 50.0, 95.0)));
        assert_eq!(band(&mut vec![f64::NAN]), None);
    }

    #[test]
    fn spread_figure_shows_band_median_and_the_first_seed() {
        let runs: Vec<SampledRun> =
            (0..10).map(|i| sample(&log(500, |t| t + 0.01 * i as f64), i, 5.0)).collect();
        let b = trace_band(&runs, 0);
        // At t = 1 s the values are 1.00..1.09: 5 % 1.00, median 1.05 (rank 4.5 -> 5), 95 % 1.09.
        let at1 = b[50];
        assert!((at1.1 - 1.0).abs() < 1e-9 && (at1.3 - 1.09).abs() < 1e-9, "{at1:?}");
        let dir = std::env::temp_dir().join(format!("uam-spread-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_spread(&dir, "test", &runs).unwrap();
        let svg = std::fs::read_to_string(dir.join("spread.svg")).unwrap();
        assert!(svg.contains("5-95 %") && svg.contains("median") && svg.contains("seed 0"));
        assert!(svg.contains("<polygon"), "band missing");
        assert_eq!(&std::fs::read(dir.join("spread.png")).unwrap()[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
