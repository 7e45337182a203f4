//! Plotting shared by the CLI's figures: the bundled font (embedded here, once), the categorical
//! palette, axis-number formatting, and the sweep figures (`success.png/.svg`, `plot.png/.svg`).
//!
//! The run figure is drawn in `figure.rs`, the overlay of `uam compare` in `compare.rs`, the
//! spread of `uam reproduce --seeds` in `spread.rs`; they take their font and colours from here. Text is drawn with the bundled DejaVu Sans through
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
fn compact(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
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

fn draw_success<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &[GroupSummary],
    title: &str,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = groups.len().max(1) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{title}: success rate"), (FONT_FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((0..(n - 1).max(1)).into_segmented(), 0.0..105.0)
        .map_err(|x| e(&x))?;
    let labels: Vec<String> = groups.iter().map(group_label).collect();
    let small = groups.len() > 12;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1))
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc("success [%]")
        .label_style((FONT_FAMILY, if small { 9 } else { 14 }))
        .draw()
        .map_err(|x| e(&x))?;
    let ctrls: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for g in groups {
            if !v.contains(&g.controller.as_str()) {
                v.push(&g.controller);
            }
        }
        v
    };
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
    if !small {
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
    }
    Ok(())
}

/// Writes the success-rate figure of a sweep's groups to `png` and `svg`.
pub fn success_figure(
    groups: &[GroupSummary],
    title: &str,
    png: &Path,
    svg: &Path,
) -> Result<(), String> {
    register_font().map_err(|e| io_error(png, e))?;
    let w = (160 + 40 * groups.len() as u32).clamp(500, 2400);
    {
        let root = BitMapBackend::new(png, (w, 600)).into_drawing_area();
        draw_success(&root, groups, title).map_err(|e| io_error(png, e))?;
        root.present().map_err(|e| io_error(png, e))?;
    }
    let root = SVGBackend::new(svg, (w, 600)).into_drawing_area();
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
    }
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 * 0.5, x0 * 1.5 + 1e-9) };
    let (y0, y1) = if y1 > y0 { (y0, y1) } else { (y0 - 1.0, y0 + 1.0) };
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let caption = format!("{}: median {} (bars 25-75 %)", meta.name, p.y);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&p.x)
                .y_desc(&p.y)
                .x_label_formatter(&|v| compact(*v))
                .y_label_formatter(&|v| compact(*v))
                .label_style((FONT_FAMILY, 14))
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
    b.caption(caption, (FONT_FAMILY, 20)).margin(12).x_label_area_size(45).y_label_area_size(70);
    match (p.log_x, p.log_y) {
        (true, true) => body!(
            b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()).map_err(|x| e(&x))?
        ),
        (true, false) => {
            body!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(|x| e(&x))?)
        }
        (false, true) => {
            body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|x| e(&x))?)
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
