//! The overlay figure of `uam compare` (`overlay.png/.svg`): end-effector x, pitch and the
//! structure's motion (door angle or displacement) against time, one colour per controller.

use crate::plot::{FONT_FAMILY, palette, register_font};
use plotters::prelude::*;
use std::path::Path;
use uam_run::LogRow;
use uam_sweep::compare::CompareRun;

fn io_error(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: cannot write: {e}", path.display())
}

type Get = fn(&LogRow, &LogRow) -> f64;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[CompareRun],
    title: &str,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (top, rest) = root.split_vertically(40);
    top.titled(title, (FONT_FAMILY, 22)).map_err(|x| e(&x))?;
    // A structure that turns (the door) is plotted by its angle, one that translates by its
    // displacement (`StructureParams::motion`).
    let door = runs.first().is_some_and(|r| r.result.summary.door_angle_deg.is_some());
    let panels: [(&str, Get); 3] = [
        ("end-effector x [m]", |r, _| r.pe_x_m),
        ("pitch [deg]", |r, _| r.pitch_rad.to_degrees()),
        (
            if door { "door angle [deg]" } else { "structure displacement [m]" },
            if door {
                |r, f| (r.structure_yaw_rad - f.structure_yaw_rad).abs().to_degrees()
            } else {
                |r, f| (r.structure_x_m - f.structure_x_m).hypot(r.structure_y_m - f.structure_y_m)
            },
        ),
    ];
    let areas = rest.split_evenly((3, 1));
    let t_end = runs
        .iter()
        .filter_map(|r| r.result.log.rows.last().map(|x| x.t_s))
        .fold(0.0, f64::max)
        .max(1e-3);
    for (k, (area, (label, get))) in areas.iter().zip(panels).enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in runs {
            let Some(f) = r.result.log.rows.first() else { continue };
            for row in &r.result.log.rows {
                let v = get(row, f);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if !lo.is_finite() {
            lo = 0.0;
            hi = 1.0;
        }
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(if k == 2 { 40 } else { 20 })
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|x| e(&x))?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(label).label_style((FONT_FAMILY, 13));
        if k == 2 {
            mesh.x_desc("t [s]");
        }
        mesh.draw().map_err(|x| e(&x))?;
        for (i, r) in runs.iter().enumerate() {
            let Some(f) = r.result.log.rows.first().copied() else { continue };
            let c = palette(i);
            chart
                .draw_series(LineSeries::new(
                    r.result.log.rows.iter().map(|row| (row.t_s, get(row, &f))),
                    c.stroke_width(2),
                ))
                .map_err(|x| e(&x))?
                .label(r.controller.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        if k == 0 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FONT_FAMILY, 13))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }
    }
    Ok(())
}

/// Writes the overlay of `uam compare`'s runs (one colour per controller) to `png` and `svg`.
pub fn overlay_figure(
    runs: &[CompareRun],
    name: &str,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font().map_err(|e| io_error(png, e))?;
    let title = format!("{name}: controllers on the same scenario and seed");
    {
        let root = BitMapBackend::new(png, (1000, 900)).into_drawing_area();
        draw(&root, runs, &title).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, (1000, 900)).into_drawing_area();
    draw(&root, runs, &title).map_err(|e| io_error(svg, e))?;
    root.present().map_err(|e| io_error(svg, e))
}
