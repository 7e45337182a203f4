//! The run figure, laid out like the paper's Figs. 3-6: stacked panels sharing the time axis.
//!
//! 1. horizontal end-effector position with its reference and the contact-surface position;
//! 2. roll, pitch, yaw with their references;
//! 3. the two arm joint angles with their references;
//! 4. contact: the true horizontal contact force on the vehicle, the horizontal disturbance
//!    observer's (DOB's) estimate of it (`m_c |d_u_hat|`), and, on the right axis, the penetration
//!    delta of Algorithm 1 (how far the reference is pushed into the surface);
//! 5. the structure's motion: the door angle (a structure that turns) or the displacement (one
//!    that translates); absent for a wall.
//!
//! Angles in degrees (an edge of the program). Written to PNG and SVG. Text is drawn with the
//! bundled DejaVu Sans of [`crate::plot`], so figures render on a machine without fontconfig or
//! system fonts.

use crate::plot::{FONT_FAMILY, axis_number, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use uam_run::{LogRow, RunLog};
use uam_sim::structures::Motion;

/// Width of the figure and height of one panel in pixels (PNG) or user units (SVG).
pub const FIGURE_WIDTH: u32 = 1000;
/// Height of one panel.
pub const PANEL_HEIGHT: u32 = 290;

/// The figure's size for a structure of `motion` (four panels, five with the structure's motion).
pub fn figure_size(motion: Motion) -> (u32, u32) {
    let panels = if motion == Motion::None { 4 } else { 5 };
    (FIGURE_WIDTH, 50 + panels * PANEL_HEIGHT)
}

/// Writes `png` and `svg` figures of a run log titled `title`; `motion` says how the structure
/// moves (`StructureParams::motion`: door angle, cart displacement, or nothing for a wall).
pub fn write_figures(
    log: &RunLog,
    title: &str,
    motion: Motion,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font()?;
    let size = figure_size(motion);
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw(&root, log, title, motion)?;
        root.present().map_err(|e| format!("{}: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(svg, size).into_drawing_area();
        draw(&root, log, title, motion)?;
        root.present().map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    Ok(())
}

type Getter = Box<dyn Fn(&LogRow) -> f64>;

/// One curve: label, value getter, colour, whether it is a reference (dashed).
struct Curve {
    label: &'static str,
    get: Getter,
    color: RGBColor,
    dashed: bool,
}

impl Curve {
    fn new(label: &'static str, get: fn(&LogRow) -> f64, color: RGBColor, dashed: bool) -> Self {
        Curve { label, get: Box::new(get), color, dashed }
    }
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(90, 90, 90);
const PURPLE: RGBColor = RGBColor(148, 103, 189);
const RED: RGBColor = RGBColor(214, 39, 40);

/// Legend entry of the true contact force.
pub const LEGEND_CONTACT_TRUE: &str = "true contact force |f_c,xy| [N]";
/// Legend entry of the horizontal DOB's estimate.
pub const LEGEND_CONTACT_DOB: &str = "DOB estimate m_c |d_u_hat| [N]";
/// Legend entry of the penetration.
pub const LEGEND_PENETRATION: &str = "penetration delta [cm] (right axis)";
/// Axis title of the door-angle panel.
pub const DOOR_ANGLE_AXIS: &str = "door angle [deg]";

/// The vehicle mass m_c the log's disturbance columns were divided by: `d_u_true = f_c / m_c`,
/// so `m_c = |f_c,xy| / |d_u_true|` on any row with contact (the median over them); `None` for a run
/// that never touched.
pub fn vehicle_mass_from_log(log: &RunLog) -> Option<f64> {
    let mut m: Vec<f64> = log
        .rows
        .iter()
        .filter_map(|r| {
            let d = r.d_u_true_x_m_s2.hypot(r.d_u_true_y_m_s2);
            let f = r.f_contact_x_n.hypot(r.f_contact_y_n);
            (d > 1e-9 && f > 1e-9).then_some(f / d)
        })
        .filter(|v| v.is_finite())
        .collect();
    if m.is_empty() {
        return None;
    }
    m.sort_by(f64::total_cmp);
    Some(m[m.len() / 2])
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    log: &RunLog,
    title: &str,
    motion: Motion,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the figure: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FONT_FAMILY, 24)).map_err(err)?;
    let n_panels = if motion == Motion::None { 4 } else { 5 };
    let panels = root.split_evenly((n_panels, 1));
    let top = [
        Curve::new("p_e,x", |r| r.pe_x_m, BLUE, false),
        Curve::new("p_e,r,x", |r| r.pe_ref_x_m, BLUE, true),
        Curve::new("p_s,x", |r| r.ps_x_m, GREY, false),
        Curve::new("p_e,y", |r| r.pe_y_m, ORANGE, false),
        Curve::new("p_e,r,y", |r| r.pe_ref_y_m, ORANGE, true),
        Curve::new("p_s,y", |r| r.ps_y_m, PURPLE, false),
    ];
    let middle = [
        Curve::new("roll", |r| r.roll_rad.to_degrees(), BLUE, false),
        Curve::new("roll ref", |r| r.roll_ref_rad.to_degrees(), BLUE, true),
        Curve::new("pitch", |r| r.pitch_rad.to_degrees(), ORANGE, false),
        Curve::new("pitch ref", |r| r.pitch_ref_rad.to_degrees(), ORANGE, true),
        Curve::new("yaw", |r| r.yaw_rad.to_degrees(), GREEN, false),
        Curve::new("yaw ref", |r| r.yaw_ref_rad.to_degrees(), GREEN, true),
    ];
    let bottom = [
        Curve::new("theta_1", |r| r.theta1_rad.to_degrees(), BLUE, false),
        Curve::new("theta_1 ref", |r| r.theta1_ref_rad.to_degrees(), BLUE, true),
        Curve::new("theta_2", |r| r.theta2_rad.to_degrees(), ORANGE, false),
        Curve::new("theta_2 ref", |r| r.theta2_ref_rad.to_degrees(), ORANGE, true),
    ];
    let last = n_panels - 1;
    panel(&panels[0], log, &top, &[], "horizontal position [m]", "", false)?;
    panel(&panels[1], log, &middle, &[], "attitude [deg]", "", false)?;
    panel(&panels[2], log, &bottom, &[], "arm joints [deg]", "", false)?;
    // The DOB's estimate in force units, with the mass the log's true disturbance was divided by
    // (no contact: no mass to scale by, and nothing to compare with).
    let m_c = vehicle_mass_from_log(log).unwrap_or(f64::NAN);
    let contact = [
        Curve::new(LEGEND_CONTACT_TRUE, |r| r.f_contact_x_n.hypot(r.f_contact_y_n), GREY, false),
        Curve {
            label: LEGEND_CONTACT_DOB,
            get: Box::new(move |r| m_c * r.d_u_hat_x_m_s2.hypot(r.d_u_hat_y_m_s2)),
            color: RED,
            dashed: true,
        },
    ];
    let penetration = [Curve::new(LEGEND_PENETRATION, |r| 100.0 * r.delta_m, BLUE, false)];
    panel(
        &panels[3],
        log,
        &contact,
        &penetration,
        "contact force [N]",
        "penetration delta [cm]",
        last == 3,
    )?;
    if motion != Motion::None {
        let first = log.rows.first().copied().unwrap_or_default();
        let curve = match motion {
            Motion::Rotation => Curve {
                label: "door angle",
                get: Box::new(move |r| {
                    uam_run::estimator::wrap(r.structure_yaw_rad - first.structure_yaw_rad)
                        .abs()
                        .to_degrees()
                }),
                color: GREEN,
                dashed: false,
            },
            _ => Curve {
                label: "displacement",
                get: Box::new(move |r| {
                    (r.structure_x_m - first.structure_x_m)
                        .hypot(r.structure_y_m - first.structure_y_m)
                }),
                color: GREEN,
                dashed: false,
            },
        };
        let axis =
            if motion == Motion::Rotation { DOOR_ANGLE_AXIS } else { "structure displacement [m]" };
        panel(&panels[4], log, &[curve], &[], axis, "", true)?;
    }
    Ok(())
}

/// The finite range of `curves` over the rows, padded; `(-1, 1)` when there is none.
fn value_range(rows: &[LogRow], curves: &[Curve]) -> (f64, f64) {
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
    (lo - pad, hi + pad)
}

fn legend_element(color: RGBColor, dashed: bool) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| {
        let style = color.stroke_width(2);
        if dashed {
            PathElement::new(vec![(x, y), (x + 8, y)], style)
        } else {
            PathElement::new(vec![(x, y), (x + 20, y)], style)
        }
    }
}

/// One panel: `curves` on the left axis and `right` (if any) on a right axis titled `right_label`.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    log: &RunLog,
    curves: &[Curve],
    right: &[Curve],
    y_label: &str,
    right_label: &str,
    x_label: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the figure: {e}");
    let rows = &log.rows;
    let t_end = rows.last().map(|r| r.t_s).unwrap_or(1.0).max(1e-3);
    let (lo, hi) = value_range(rows, curves);
    // Room on the right for the last time tick's label (and for the right axis).
    let chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(10)
        .x_label_area_size(if x_label { 45 } else { 25 })
        .y_label_area_size(75)
        // Every panel keeps the right axis's room, so the time axes line up (and the last time
        // tick's label is not clipped).
        .right_y_label_area_size(75)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(err)?;
    let (r_lo, r_hi) = value_range(rows, right);
    let mut chart = chart.set_secondary_coord(0.0..t_end, r_lo..r_hi);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label)
        .x_label_formatter(&|v| axis_number(*v))
        .y_label_formatter(&|v| axis_number(*v))
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 15));
    if x_label {
        mesh.x_desc("time [s]");
    }
    mesh.draw().map_err(err)?;
    if !right.is_empty() {
        chart
            .configure_secondary_axes()
            .y_desc(right_label)
            .y_label_formatter(&|v| axis_number(*v))
            .label_style((FONT_FAMILY, 14))
            .axis_desc_style((FONT_FAMILY, 15))
            .draw()
            .map_err(err)?;
    }
    for c in curves {
        let pts: Vec<(f64, f64)> =
            rows.iter().map(|r| (r.t_s, (c.get)(r))).filter(|(_, v)| v.is_finite()).collect();
        let style = c.color.stroke_width(2);
        let anno = if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, style)).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(err)?
        };
        anno.label(c.label).legend(legend_element(c.color, c.dashed));
    }
    for c in right {
        let pts: Vec<(f64, f64)> =
            rows.iter().map(|r| (r.t_s, (c.get)(r))).filter(|(_, v)| v.is_finite()).collect();
        let style = c.color.stroke_width(2);
        chart
            .draw_secondary_series(LineSeries::new(pts, style))
            .map_err(err)?
            .label(c.label)
            .legend(legend_element(c.color, c.dashed));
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
                    f_contact_x_n: -20.0 * t,
                    d_u_true_x_m_s2: -20.0 * t / 4.0,
                    d_u_hat_x_m_s2: -19.0 * t / 4.0,
                    delta_m: 0.01 * t,
                    structure_yaw_rad: 0.05 * t,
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
        write_figures(&log, "test", Motion::Rotation, &png, &svg).unwrap();
        let png_bytes = std::fs::read(&png).unwrap();
        assert_eq!(&png_bytes[1..4], b"PNG");
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.contains("pitch ref"), "legend text missing");
        assert!(svg_text.contains("time [s]"));
        assert!(svg_text.matches("<polyline").count() >= 18, "curves missing");
        for legend in [LEGEND_CONTACT_TRUE, LEGEND_CONTACT_DOB, LEGEND_PENETRATION, DOOR_ANGLE_AXIS]
        {
            assert!(svg_text.contains(legend), "{legend} missing");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_mass_is_recovered_from_the_disturbance_columns() {
        let rows = (0..10)
            .map(|i| LogRow {
                f_contact_x_n: -3.0 * i as f64,
                f_contact_y_n: 4.0 * i as f64,
                d_u_true_x_m_s2: -3.0 * i as f64 / 4.2,
                d_u_true_y_m_s2: 4.0 * i as f64 / 4.2,
                ..LogRow::default()
            })
            .collect();
        let m = vehicle_mass_from_log(&RunLog { rows }).unwrap();
        assert!((m - 4.2).abs() < 1e-12, "{m}");
        assert_eq!(vehicle_mass_from_log(&RunLog::default()), None);
    }
}
