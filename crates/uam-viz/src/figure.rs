//! The run figure, laid out like the paper's Figs. 3-6: three stacked panels sharing the time axis.
//!
//! Top: horizontal end-effector position with its reference and the contact-surface position;
//! middle: roll, pitch, yaw with their references; bottom: the two arm joint angles with their
//! references. Angles in degrees (an edge of the program). Written to PNG and SVG.
//!
//! Text is drawn with the bundled DejaVu Sans of [`crate::plot`], so figures render on a machine
//! without fontconfig or system fonts.

use crate::plot::{FONT_FAMILY, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use uam_run::{LogRow, RunLog};

/// Size of the figure in pixels (PNG) or user units (SVG).
pub const FIGURE_SIZE: (u32, u32) = (1000, 1100);

/// Writes `png` and `svg` figures of a run log titled `title`.
pub fn write_figures(log: &RunLog, title: &str, png: &Path, svg: &Path) -> Result<(), String> {
    register_font()?;
    {
        let root = BitMapBackend::new(png, FIGURE_SIZE).into_drawing_area();
        draw(&root, log, title)?;
        root.present().map_err(|e| format!("{}: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(svg, FIGURE_SIZE).into_drawing_area();
        draw(&root, log, title)?;
        root.present().map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    Ok(())
}

type Getter = fn(&LogRow) -> f64;

/// One curve: label, value getter, colour, whether it is a reference (dashed).
struct Curve {
    label: &'static str,
    get: Getter,
    color: RGBColor,
    dashed: bool,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(90, 90, 90);
const PURPLE: RGBColor = RGBColor(148, 103, 189);

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    log: &RunLog,
    title: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FONT_FAMILY, 24)).map_err(err)?;
    let panels = root.split_evenly((3, 1));
    let top = [
        Curve { label: "p_e,x", get: |r| r.pe_x_m, color: BLUE, dashed: false },
        Curve { label: "p_e,r,x", get: |r| r.pe_ref_x_m, color: BLUE, dashed: true },
        Curve { label: "p_s,x", get: |r| r.ps_x_m, color: GREY, dashed: false },
        Curve { label: "p_e,y", get: |r| r.pe_y_m, color: ORANGE, dashed: false },
        Curve { label: "p_e,r,y", get: |r| r.pe_ref_y_m, color: ORANGE, dashed: true },
        Curve { label: "p_s,y", get: |r| r.ps_y_m, color: PURPLE, dashed: false },
    ];
    let middle = [
        Curve { label: "roll", get: |r| r.roll_rad.to_degrees(), color: BLUE, dashed: false },
        Curve {
            label: "roll ref",
            get: |r| r.roll_ref_rad.to_degrees(),
            color: BLUE,
            dashed: true,
        },
        Curve { label: "pitch", get: |r| r.pitch_rad.to_degrees(), color: ORANGE, dashed: false },
        Curve {
            label: "pitch ref",
            get: |r| r.pitch_ref_rad.to_degrees(),
            color: ORANGE,
            dashed: true,
        },
        Curve { label: "yaw", get: |r| r.yaw_rad.to_degrees(), color: GREEN, dashed: false },
        Curve { label: "yaw ref", get: |r| r.yaw_ref_rad.to_degrees(), color: GREEN, dashed: true },
    ];
    let bottom = [
        Curve { label: "theta_1", get: |r| r.theta1_rad.to_degrees(), color: BLUE, dashed: false },
        Curve {
            label: "theta_1 ref",
            get: |r| r.theta1_ref_rad.to_degrees(),
            color: BLUE,
            dashed: true,
        },
        Curve {
            label: "theta_2",
            get: |r| r.theta2_rad.to_degrees(),
            color: ORANGE,
            dashed: false,
        },
        Curve {
            label: "theta_2 ref",
            get: |r| r.theta2_ref_rad.to_degrees(),
            color: ORANGE,
            dashed: true,
        },
    ];
    panel(&panels[0], log, &top, "horizontal position [m]", false)?;
    panel(&panels[1], log, &middle, "attitude [deg]", false)?;
    panel(&panels[2], log, &bottom, "arm joints [deg]", true)?;
    Ok(())
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    log: &RunLog,
    curves: &[Curve],
    y_label: &str,
    x_label: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the figure: {e}");
    let rows = &log.rows;
    let t_end = rows.last().map(|r| r.t_s).unwrap_or(1.0).max(1e-3);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in rows {
        for c in curves {
            let v = (c.get)(r);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(if x_label { 40 } else { 20 })
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label).label_style((FONT_FAMILY, 14)).axis_desc_style((FONT_FAMILY, 15));
    if x_label {
        mesh.x_desc("time [s]");
    }
    mesh.draw().map_err(err)?;
    for c in curves {
        let pts: Vec<(f64, f64)> =
            rows.iter().map(|r| (r.t_s, (c.get)(r))).filter(|(_, v)| v.is_finite()).collect();
        let style = c.color.stroke_width(2);
        let color = c.color;
        let anno = if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, style)).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(err)?
        };
        let dashed = c.dashed;
        anno.label(c.label).legend(move |(x, y)| {
            let style = color.stroke_width(2);
            if dashed {
                PathElement::new(vec![(x, y), (x + 8, y)], style)
            } else {
                PathElement::new(vec![(x, y), (x + 20, y)], style)
            }
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_render_without_system_fonts_and_show_the_curves() {
        let rows = (0..200)
            .map(|i| {
                let t = i as f64 * 0.05;
                LogRow {
                    t_s: t,
                    pe_x_m: t.sin(),
                    pitch_rad: 0.3 * t.cos(),
                    theta2_rad: -0.3 * t.cos(),
                    ..LogRow::default()
                }
            })
            .collect();
        let log = RunLog { rows };
        let dir = std::env::temp_dir().join(format!("uam-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (png, svg) = (dir.join("f.png"), dir.join("f.svg"));
        write_figures(&log, "test", &png, &svg).unwrap();
        let png_bytes = std::fs::read(&png).unwrap();
        assert_eq!(&png_bytes[1..4], b"PNG");
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.contains("pitch ref"), "legend text missing");
        assert!(svg_text.contains("time [s]"));
        assert!(svg_text.matches("<polyline").count() >= 14, "curves missing");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
