//! Plotting shared by the CLI's figures: the bundled font (embedded here, once), the categorical
//! palette, axis-number formatting, and the sweep figures (`success.png/.svg`, `plot.png/.svg`).
//!
//! The run figure is drawn in `figure.rs`; it and the `uam` command line's own figures (the
//! overlay of `uam compare`, the spread of `uam reproduce --seeds`) take their font and colours from
//! here. Text is drawn with the bundled DejaVu Sans through
//! plotters' `ab_glyph` feature, so figures render on a machine without fontconfig or system fonts.

use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;
use uam_sweep::SweepMeta;
use uam_sweep::summary::GroupSummary;

/// Font family of every figure (the bundled DejaVu Sans, registered under this name).
pub const FONT_FAMILY: &str = "sans-serif";
/// DejaVu Sans (`assets/fonts/DejaVuSans.ttf`, about 760 KB): the only copy in the binary.
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font once per process (plotters looks fonts up by family name). Every
/// call returns the outcome of the one registration.
pub fn register_font() -> Result<(), String> {
    static RESULT: OnceLock<Result<(), String>> = OnceLock::new();
    RESULT
        .get_or_init(|| {
            plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the bundled DejaVu Sans font is invalid".to_string())
        })
        .clone()
}

/// The message of an error writing `path`.
fn io_error(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: cannot write: {e}", path.display())
}

/// A number for an axis label: 3 significant digits, no trailing zeros.
pub fn axis_number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Unit suffixes of the project's identifiers and how an axis title writes them.
const UNITS: [(&str, &str); 16] = [
    ("_n_m_s_per_rad", "N m s/rad"),
    ("_n_m_per_rad", "N m/rad"),
    ("_n_s_per_m", "N s/m"),
    ("_n_per_m", "N/m"),
    ("_kg_m2", "kg m^2"),
    ("_rad_s", "rad/s"),
    ("_m_s2", "m/s^2"),
    ("_m_s", "m/s"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_n_m", "N m"),
    ("_n", "N"),
    ("_m", "m"),
    ("_s", "s"),
];

/// Names of metrics and parameters that read better spelled out.
const NAMES: [(&str, &str); 12] = [
    ("theorem1_deviation_m", "Theorem 1 deviation sup |q_u - q_u_bar| [m]"),
    ("eps_u_s", "DOB filter time constant eps_u [s]"),
    ("tracking_rms_m", "end-effector tracking RMS [m]"),
    ("lateral_rms_m", "lateral tracking RMS [m]"),
    ("max_tilt_deg", "maximum tilt [deg]"),
    ("peak_pitch_deg", "peak pitch [deg]"),
    ("time_to_move_s", "time to move the structure [s]"),
    ("structure_displacement_m", "structure displacement [m]"),
    ("door_angle_deg", "door angle [deg]"),
    ("contact_fraction", "fraction of the push in contact"),
    ("max_contact_force_n", "maximum contact force [N]"),
    ("max_pad_distance_m", "largest pad distance from the target [m]"),
];

/// An axis title for a metric or a parameter path: `sensors.mocap.latency_s` becomes
/// `sensors mocap latency [s]`, `theorem1_deviation_m` its spelled-out name.
pub fn readable_name(id: &str) -> String {
    if let Some((_, n)) = NAMES.iter().find(|(k, _)| *k == id) {
        return (*n).to_string();
    }
    let (stem, unit) = match UNITS.iter().find(|(suffix, _)| id.ends_with(suffix)) {
        Some((suffix, unit)) => (&id[..id.len() - suffix.len()], Some(*unit)),
        None => (id, None),
    };
    let words = stem.replace(['.', '_'], " ");
    match unit {
        Some(u) => format!("{words} [{u}]"),
        None => words,
    }
}

/// Tick positions of a logarithmic axis over `[lo, hi]`: 1, 2, 5 times the powers of ten inside
/// it, or every integer multiple when that gives fewer than three (a range within one decade).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return Vec::new();
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let pick = |mults: &[f64]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| mults.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
            .collect()
    };
    let ticks = pick(&[1.0, 2.0, 5.0]);
    if ticks.len() >= 3 {
        ticks
    } else {
        let all = pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        if all.len() >= 2 { all } else { vec![lo, hi] }
    }
}

/// A categorical colour.
pub fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 12] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 0),
        RGBColor(255, 187, 120),
    ];
    C[i % C.len()]
}

fn group_label(g: &GroupSummary) -> String {
    if g.grid.is_empty() {
        g.controller.clone()
    } else {
        format!("{} {}", g.grid.join(" "), g.controller)
    }
}

/// Groups shown as vertical bars with their labels under them; more are drawn as horizontal bars,
/// one row each, so any number stays readable.
const MAX_VERTICAL_BARS: usize = 12;
/// Height of one row of the horizontal bar chart.
const ROW_HEIGHT: u32 = 22;

fn controllers(groups: &[GroupSummary]) -> Vec<&str> {
    let mut v: Vec<&str> = Vec::new();
    for g in groups {
        if !v.contains(&g.controller.as_str()) {
            v.push(&g.controller);
        }
    }
    v
}

fn draw_success<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    title: &str,
) -> Result<(), String> {
    if groups.len() > MAX_VERTICAL_BARS {
        return draw_success_rows(root, groups, title);
    }
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = groups.len().max(1) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{title}: success rate"), (FONT_FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((0..(n - 1).max(1)).into_segmented(), 0.0..105.0)
        .map_err(|x| e(&x))?;
    let labels: Vec<String> = groups.iter().map(group_label).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1))
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc("success [%]")
        .x_desc("grid point and controller")
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 15))
        .draw()
        .map_err(|x| e(&x))?;
    let ctrls = controllers(groups);
    chart
        .draw_series(groups.iter().enumerate().map(|(i, g)| {
            let c = palette(ctrls.iter().position(|x| *x == g.controller).unwrap_or(0));
            let mut bar = Rectangle::new(
                [
                    (SegmentValue::Exact(i as u32), 0.0),
                    (SegmentValue::Exact(i as u32 + 1), 100.0 * g.success_rate()),
                ],
                c.filled(),
            );
            bar.set_margin(0, 0, 6, 6);
            bar
        }))
        .map_err(|x| e(&x))?;
    let font = (FONT_FAMILY, 14).into_font().into_text_style(root).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Bottom,
        ),
    );
    chart
        .draw_series(groups.iter().enumerate().map(|(i, g)| {
            Text::new(
                format!("{:.1} %", 100.0 * g.success_rate()),
                (SegmentValue::CenterOf(i as u32), 100.0 * g.success_rate() + 1.0),
                font.clone(),
            )
        }))
        .map_err(|x| e(&x))?;
    Ok(())
}

/// The success rates as horizontal bars, one labelled row per group (top to bottom in the
/// groups' order), the rate written at the end of each bar, a legend of the controllers' colours.
fn draw_success_rows<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    title: &str,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = groups.len() as u32;
    let labels: Vec<String> = groups.iter().map(group_label).collect();
    let widest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{title}: success rate"), (FONT_FAMILY, 22))
        .margin(12)
        .margin_right(40)
        .x_label_area_size(45)
        .y_label_area_size((8 * widest + 20).clamp(80, 600))
        // Room right of 100 % for the rates' text and the legend.
        .build_cartesian_2d(0.0..135.0, (0..n - 1).into_segmented())
        .map_err(|x| e(&x))?;
    // Row i from the top: segment n - 1 - i.
    let row = |i: usize| n - 1 - i as u32;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(groups.len())
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(k) => {
                labels.get((n - 1 - *k) as usize).cloned().unwrap_or_default()
            }
            _ => String::new(),
        })
        .x_label_formatter(&|v| if *v <= 100.0 { axis_number(*v) } else { String::new() })
        .light_line_style(TRANSPARENT)
        .x_desc("success [%]")
        .label_style((FONT_FAMILY, 12))
        .axis_desc_style((FONT_FAMILY, 15))
        .draw()
        .map_err(|x| e(&x))?;
    let ctrls = controllers(groups);
    let color =
        |g: &GroupSummary| palette(ctrls.iter().position(|x| *x == g.controller).unwrap_or(0));
    chart
        .draw_series(groups.iter().enumerate().map(|(i, g)| {
            let mut bar = Rectangle::new(
                [
                    (0.0, SegmentValue::Exact(row(i))),
                    (100.0 * g.success_rate(), SegmentValue::Exact(row(i) + 1)),
                ],
                color(g).filled(),
            );
            bar.set_margin(3, 3, 0, 0);
            bar
        }))
        .map_err(|x| e(&x))?;
    let font = (FONT_FAMILY, 12).into_font().into_text_style(root).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    chart
        .draw_series(groups.iter().enumerate().map(|(i, g)| {
            Text::new(
                format!(" {:.1} %", 100.0 * g.success_rate()),
                (100.0 * g.success_rate(), SegmentValue::CenterOf(row(i))),
                font.clone(),
            )
        }))
        .map_err(|x| e(&x))?;
    // The legend: one entry per controller (an empty series each, for its colour).
    for (k, c) in ctrls.iter().enumerate() {
        let col = palette(k);
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, SegmentValue<u32>)>>())
            .map_err(|x| e(&x))?
            .label(*c)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(&x))?;
    Ok(())
}

/// The size of the success figure for `n` groups: vertical bars up to `MAX_VERTICAL_BARS` (12), else
/// one row of `ROW_HEIGHT` per group.
pub fn success_figure_size(n: usize) -> (u32, u32) {
    if n > MAX_VERTICAL_BARS {
        (1000, 140 + ROW_HEIGHT * n as u32)
    } else {
        ((200 + 90 * n as u32).clamp(500, 1400), 600)
    }
}

/// Writes the success-rate figure of a sweep's groups to `png` and `svg`.
pub fn success_figure(
    groups: &[GroupSummary],
    title: &str,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font().map_err(|e| io_error(png, e))?;
    let size = success_figure_size(groups.len());
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw_success(&root, groups, title).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, size).into_drawing_area();
    draw_success(&root, groups, title).map_err(|e| io_error(svg, e))?;
    root.present().map_err(|e| io_error(svg, e))
}

/// One line per (other grid labels, controller): the median of `y` against the x axis's values,
/// with the 25-75 % band as error bars.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    meta: &SweepMeta,
    p: &uam_sweep::spec::PlotSpec,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let xi = meta.grid_axes.iter().position(|a| *a == p.x).ok_or("plot.x is not a grid axis")?;
    type Line = (String, Vec<(f64, f64, f64, f64)>);
    let mut lines: Vec<Line> = Vec::new();
    for g in groups {
        let Ok(x) = g.grid[xi].parse::<f64>() else { continue };
        let Some(st) = g.metric(&p.y) else { continue };
        let (Some(lo), Some(mid), Some(hi)) = (st.quantiles[1], st.quantiles[2], st.quantiles[3])
        else {
            continue;
        };
        let mut others: Vec<String> =
            g.grid.iter().enumerate().filter(|(i, _)| *i != xi).map(|(_, s)| s.clone()).collect();
        others.push(g.controller.clone());
        let name = others.join(" ");
        match lines.iter_mut().find(|(n, _)| *n == name) {
            Some((_, pts)) => pts.push((x, mid, lo, hi)),
            None => lines.push((name, vec![(x, mid, lo, hi)])),
        }
    }
    lines.sort_by(|a, b| a.0.cmp(&b.0));
    let pts = lines.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, _, lo, hi) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(lo);
        y1 = y1.max(hi);
    }
    if !x0.is_finite() {
        return Err(format!("no numeric grid values of {} with {}", p.x, p.y));
    }
    if p.log_y {
        y0 = y0.max(1e-6);
        // A margin of 5 % of the axis on either side (in log space), so no line sits on a border.
        let pad = (y1 / y0).max(1.0 + 1e-9).powf(0.05);
        (y0, y1) = (y0 / pad, y1 * pad);
    } else {
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 * 0.5, x0 * 1.5 + 1e-9) };
    let (y0, y1) = if y1 > y0 { (y0, y1) } else { (y0 - 1.0, y0 + 1.0) };
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let caption = format!("{}: median over the draws (bars: 25-75 %)", meta.name);
    let (x_title, y_title) = (readable_name(&p.x), readable_name(&p.y));
    // Log axes get explicit ticks: the grid's own x values, 1-2-5 (or 1-9) multiples on y, so a
    // range inside one decade still has labelled ticks.
    let mut x_ticks: Vec<f64> = lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).collect();
    x_ticks.sort_by(f64::total_cmp);
    x_ticks.dedup();
    let y_ticks = log_ticks(y0, y1);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&x_title)
                .y_desc(&y_title)
                .x_label_formatter(&|v| axis_number(*v))
                .y_label_formatter(&|v| axis_number(*v))
                .label_style((FONT_FAMILY, 14))
                .axis_desc_style((FONT_FAMILY, 15))
                .draw()
                .map_err(|x| e(&x))?;
            for (k, (name, pts)) in lines.iter().enumerate() {
                let c = palette(k);
                chart
                    .draw_series(LineSeries::new(pts.iter().map(|q| (q.0, q.1)), c.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                chart
                    .draw_series(
                        pts.iter().map(|q| {
                            PathElement::new(vec![(q.0, q.2), (q.0, q.3)], c.stroke_width(1))
                        }),
                    )
                    .map_err(|x| e(&x))?;
                chart
                    .draw_series(pts.iter().map(|q| Circle::new((q.0, q.1), 3, c.filled())))
                    .map_err(|x| e(&x))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FONT_FAMILY, 13))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }};
    }
    let mut b = ChartBuilder::on(root);
    b.caption(caption, (FONT_FAMILY, 20))
        .margin(12)
        .margin_right(35)
        .x_label_area_size(50)
        .y_label_area_size(80);
    let (xl, yl) = ((x0..x1).log_scale(), (y0..y1).log_scale());
    match (p.log_x, p.log_y) {
        (true, true) => body!(
            b.build_cartesian_2d(xl.with_key_points(x_ticks), yl.with_key_points(y_ticks))
                .map_err(|x| e(&x))?
        ),
        (true, false) => {
            body!(b.build_cartesian_2d(xl.with_key_points(x_ticks), y0..y1).map_err(|x| e(&x))?)
        }
        (false, true) => {
            body!(b.build_cartesian_2d(x0..x1, yl.with_key_points(y_ticks)).map_err(|x| e(&x))?)
        }
        (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|x| e(&x))?),
    }
    Ok(())
}

/// Writes the sweep file's `[plot]` figure (median and quartiles of a metric) to `png` and `svg`.
pub fn line_figure(
    groups: &[GroupSummary],
    meta: &SweepMeta,
    p: &uam_sweep::spec::PlotSpec,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font().map_err(|e| io_error(png, e))?;
    {
        let root = BitMapBackend::new(png, (1000, 650)).into_drawing_area();
        draw_lines(&root, groups, meta, p).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, (1000, 650)).into_drawing_area();
    draw_lines(&root, groups, meta, p).map_err(|e| io_error(svg, e))?;
    root.present().map_err(|e| io_error(svg, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readable_names_spell_out_units() {
        assert_eq!(readable_name("sensors.mocap.latency_s"), "sensors mocap latency [s]");
        assert_eq!(
            readable_name("robot.rotors.0.time_constant_s"),
            "robot rotors 0 time constant [s]"
        );
        assert_eq!(readable_name("structure.mass_kg"), "structure mass [kg]");
        assert_eq!(readable_name("sensors.gyro.noise_rad_s"), "sensors gyro noise [rad/s]");
        assert!(readable_name("theorem1_deviation_m").starts_with("Theorem 1 deviation"));
    }

    #[test]
    fn log_ticks_label_every_range() {
        assert_eq!(log_ticks(0.01, 1.0), vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]);
        // Inside one decade: every integer multiple.
        let t = log_ticks(0.021, 0.048);
        assert_eq!(t.len(), 2, "{t:?}");
        let t = log_ticks(0.0021, 0.0098);
        assert!(t.len() >= 3 && t.iter().all(|v| (0.0021..=0.0098).contains(v)), "{t:?}");
        assert!(log_ticks(0.0, 1.0).is_empty());
    }

    #[test]
    fn axis_numbers_are_short() {
        assert_eq!(axis_number(10.0), "10");
        assert_eq!(axis_number(0.5), "0.5");
        assert_eq!(axis_number(0.0), "0");
        assert_eq!(axis_number(12.5), "12.5");
    }
}
