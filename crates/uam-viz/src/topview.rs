//! The top view of a push in the plane (`topview.png/.svg` of a box run): the box's footprint every
//! few seconds along its path, the path of its centre, the pad's path and the points where it
//! touched, and the goal pose.
//!
//! The footprint is drawn from the logged pose of the box (`structure_x_m`, `structure_y_m`,
//! `structure_yaw_rad`: the simulator's truth) and its length and width; the pad from `pe_x_m`,
//! `pe_y_m` (the end-effector measured by the flight software), its contact points where
//! `in_contact`. x and y share one scale (metres in the world's ENU frame, x east, y north).

use crate::plot::{FONT_FAMILY, axis_number, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use uam_run::{LogRow, RunLog};

/// The footprint and goal a top view draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopViewParams {
    /// Length of the footprint along the box's x axis \[m\].
    pub length_m: f64,
    /// Width of the footprint along the box's y axis \[m\].
    pub width_m: f64,
    /// Goal position of the box's centre \[m\], if the run had a goal.
    pub goal_m: Option<[f64; 2]>,
    /// Goal yaw \[rad\], if any (the goal footprint is drawn at it, else at the final yaw).
    pub goal_yaw_rad: Option<f64>,
}

impl TopViewParams {
    /// The top view of a run on `structure` with `summary.json`'s `goal`: a box's footprint and
    /// goal; `None` for another structure (a top view draws boxes only).
    pub fn for_run(
        structure: &uam_sim::structures::StructureParams,
        goal: Option<&uam_run::metrics::GoalSummary>,
    ) -> Option<Self> {
        let uam_sim::structures::StructureParams::Box(b) = structure else { return None };
        Some(Self {
            length_m: b.length_m,
            width_m: b.width_m,
            goal_m: goal.map(|g| g.goal_m),
            goal_yaw_rad: goal.and_then(|g| g.goal_yaw_deg).map(f64::to_radians),
        })
    }
}

/// Size of the top view in pixels (PNG) or user units (SVG).
pub const TOP_VIEW_SIZE: (u32, u32) = (900, 800);
/// Seconds between two footprints drawn along the path.
pub const FOOTPRINT_EVERY_S: f64 = 2.0;

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// The four corners of a footprint centred at `c` with yaw `yaw`, closed (five points).
pub fn footprint(c: [f64; 2], yaw: f64, length_m: f64, width_m: f64) -> [(f64, f64); 5] {
    let (s, co) = yaw.sin_cos();
    let (a, b) = (0.5 * length_m, 0.5 * width_m);
    let corner = |x: f64, y: f64| (c[0] + co * x - s * y, c[1] + s * x + co * y);
    let p = [corner(a, b), corner(-a, b), corner(-a, -b), corner(a, -b)];
    [p[0], p[1], p[2], p[3], p[0]]
}

/// The square region (equal scale on both axes) holding every footprint, pad point and the goal,
/// with a margin \[m\].
fn region(log: &RunLog, p: &TopViewParams) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    for r in &log.rows {
        for (x, y) in footprint(pose(r).0, pose(r).1, p.length_m, p.width_m) {
            add(x, y);
        }
        add(r.pe_x_m, r.pe_y_m);
    }
    if let Some(g) = p.goal_m {
        let yaw = p.goal_yaw_rad.or(log.rows.last().map(|r| r.structure_yaw_rad)).unwrap_or(0.0);
        for (x, y) in footprint(g, yaw, p.length_m, p.width_m) {
            add(x, y);
        }
    }
    if !x0.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let half = 0.5 * (x1 - x0).max(y1 - y0) + 0.3;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - half, cx + half), (cy - half, cy + half))
}

fn pose(r: &LogRow) -> ([f64; 2], f64) {
    ([r.structure_x_m, r.structure_y_m], r.structure_yaw_rad)
}

/// Writes the top view of a planar push to `png` and `svg`, titled `title`.
pub fn write_top_view(
    log: &RunLog,
    p: &TopViewParams,
    title: &str,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font()?;
    {
        let root = BitMapBackend::new(png, TOP_VIEW_SIZE).into_drawing_area();
        draw(&root, log, p, title)?;
        root.present().map_err(|e| format!("{}: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(svg, TOP_VIEW_SIZE).into_drawing_area();
        draw(&root, log, p, title)?;
        root.present().map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    Ok(())
}

/// Legend entry of the box's footprints.
pub const LEGEND_FOOTPRINT: &str = "box footprint (every 2 s; start black, end blue)";
/// Legend entry of the pad's contact points.
pub const LEGEND_CONTACT: &str = "pad in contact";
/// Legend entry of the goal.
pub const LEGEND_GOAL: &str = "goal pose";

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    log: &RunLog,
    p: &TopViewParams,
    title: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the top view: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FONT_FAMILY, 22)).map_err(err)?;
    let ((x0, x1), (y0, y1)) = region(log, p);
    // Equal scale: side margins make the plotting area square (the chart's margin of 15 on every
    // side, 60 for the y labels, 45 for the x labels).
    let (w, h) = root.dim_in_pixel();
    let (plot_w, plot_h) = (w as i32 - 30 - 60, h as i32 - 30 - 45);
    let mx = ((plot_w - plot_h) / 2).max(0);
    let area = root.margin(0, 0, mx, mx);
    let mut chart = ChartBuilder::on(&area)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_label_formatter(&|v| axis_number(*v))
        .y_label_formatter(&|v| axis_number(*v))
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 15))
        .draw()
        .map_err(err)?;
    let rows = &log.rows;
    // Footprints every FOOTPRINT_EVERY_S, then the first and the last on top.
    let mut next_t = f64::NEG_INFINITY;
    let mut prints = Vec::new();
    for r in rows {
        if r.t_s >= next_t {
            prints.push(footprint(pose(r).0, pose(r).1, p.length_m, p.width_m));
            next_t = r.t_s + FOOTPRINT_EVERY_S;
        }
    }
    let mut first_print = true;
    for f in &prints {
        let s =
            chart.draw_series(LineSeries::new(f.to_vec(), GREY.stroke_width(1))).map_err(err)?;
        if first_print {
            s.label(LEGEND_FOOTPRINT)
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREY.stroke_width(2)));
            first_print = false;
        }
    }
    if let (Some(a), Some(b)) = (rows.first(), rows.last()) {
        let fa = footprint(pose(a).0, pose(a).1, p.length_m, p.width_m);
        let fb = footprint(pose(b).0, pose(b).1, p.length_m, p.width_m);
        chart.draw_series(LineSeries::new(fa.to_vec(), BLACK.stroke_width(2))).map_err(err)?;
        chart.draw_series(LineSeries::new(fb.to_vec(), BLUE.stroke_width(2))).map_err(err)?;
    }
    // The box centre's path.
    let centre: Vec<(f64, f64)> = rows.iter().map(|r| (r.structure_x_m, r.structure_y_m)).collect();
    chart
        .draw_series(LineSeries::new(centre, BLUE.stroke_width(2)))
        .map_err(err)?
        .label("box centre")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    // The pad's path, and where it touched (every 0.1 s of contact).
    let pad: Vec<(f64, f64)> = rows.iter().map(|r| (r.pe_x_m, r.pe_y_m)).collect();
    chart
        .draw_series(LineSeries::new(pad, ORANGE.mix(0.5).stroke_width(1)))
        .map_err(err)?
        .label("pad (end-effector)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ORANGE.stroke_width(1)));
    let mut last_t = f64::NEG_INFINITY;
    let contacts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.in_contact != 0)
        .filter(|r| {
            let keep = r.t_s >= last_t + 0.1;
            if keep {
                last_t = r.t_s;
            }
            keep
        })
        .map(|r| (r.pe_x_m, r.pe_y_m))
        .collect();
    chart
        .draw_series(contacts.into_iter().map(|c| Circle::new(c, 3, ORANGE.filled())))
        .map_err(err)?
        .label(LEGEND_CONTACT)
        .legend(|(x, y)| Circle::new((x + 10, y), 3, ORANGE.filled()));
    if let Some(g) = p.goal_m {
        let yaw = p.goal_yaw_rad.or(rows.last().map(|r| r.structure_yaw_rad)).unwrap_or(0.0);
        let f = footprint(g, yaw, p.length_m, p.width_m);
        chart
            .draw_series(DashedLineSeries::new(f.to_vec(), 8, 5, GREEN.stroke_width(2)))
            .map_err(err)?
            .label(LEGEND_GOAL)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
        chart
            .draw_series(std::iter::once(Cross::new((g[0], g[1]), 6, GREEN.stroke_width(2))))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box scenario's top view has the box's footprint and no goal before a run says one; a
    /// cart has none.
    #[test]
    fn top_view_params_are_for_boxes() {
        let setup = |name: &str| {
            let p = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
            let sc = uam_run::Scenario::from_file(std::path::Path::new(&p)).unwrap();
            uam_run::runner::prepare(&sc).unwrap()
        };
        let b = setup("box-straight");
        let uam_sim::structures::StructureParams::Box(bp) = &b.structure else { panic!("a box") };
        let p = TopViewParams::for_run(&b.structure, None).expect("a box has a top view");
        assert_eq!((p.length_m, p.width_m, p.goal_m), (bp.length_m, bp.width_m, None));
        assert!(TopViewParams::for_run(&setup("cart-42kg").structure, None).is_none());
    }

    /// The footprint's corners are the box's half sizes turned by its yaw, and it closes.
    #[test]
    fn footprint_corners_turn_with_the_yaw() {
        let f = footprint([1.0, 2.0], std::f64::consts::FRAC_PI_2, 0.8, 0.6);
        // Turned 90 deg: the length (x) lies along y.
        assert!((f[0].0 - (1.0 - 0.3)).abs() < 1e-12 && (f[0].1 - (2.0 + 0.4)).abs() < 1e-12);
        assert_eq!(f[0], f[4]);
        let d01 = ((f[0].0 - f[1].0).powi(2) + (f[0].1 - f[1].1).powi(2)).sqrt();
        assert!((d01 - 0.8).abs() < 1e-12, "{d01}");
    }

    /// The top view renders (PNG and SVG, no system fonts) with its legend, the region is square
    /// and holds the goal.
    #[test]
    fn top_view_renders_with_its_legend_and_holds_the_goal() {
        let mut log = RunLog::default();
        for k in 0..300 {
            let t = k as f64 * 0.1;
            log.rows.push(LogRow {
                t_s: t,
                structure_x_m: 1.0 + 0.03 * t,
                structure_y_m: 0.01 * t,
                structure_yaw_rad: 0.01 * t,
                pe_x_m: 0.57 + 0.03 * t,
                pe_y_m: 0.0,
                in_contact: u8::from(k > 50),
                ..LogRow::default()
            });
        }
        let p = TopViewParams {
            length_m: 0.8,
            width_m: 0.6,
            goal_m: Some([2.5, 0.0]),
            goal_yaw_rad: None,
        };
        let ((x0, x1), (y0, y1)) = region(&log, &p);
        assert!(((x1 - x0) - (y1 - y0)).abs() < 1e-12, "equal scale");
        assert!(x0 < 0.57 && x1 > 2.9, "holds the pad and the goal footprint: {x0} {x1}");
        let dir = std::env::temp_dir().join(format!("uam-topview-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (png, svg) = (dir.join("t.png"), dir.join("t.svg"));
        write_top_view(&log, &p, "test", &png, &svg).unwrap();
        let s = std::fs::read_to_string(&svg).unwrap();
        for l in [LEGEND_FOOTPRINT, LEGEND_CONTACT, LEGEND_GOAL] {
            assert!(s.contains(l), "legend entry {l:?} missing");
        }
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        std::fs::remove_dir_all(&dir).ok();
    }
}
