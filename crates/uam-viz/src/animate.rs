//! `animation.gif`: the run seen from above (x-y) and from the side (x-z), 10 frames per simulated
//! second, played back in real time (`uam run --animate`, `uam reproduce --animate`).
//!
//! Each frame draws the vehicle (body arms and rotor disks), the arm (links, joints, pad), the
//! structure (cart box, door slab or wall, its contact face filled), the true contact force on the
//! pad and the horizontal DOB's estimate of it (`m_c d_u_hat`) as arrows at the pad, the end-effector
//! reference `p_e,r`, and the time, door angle and penetration. The geometry is rebuilt from the log
//! by [`crate::scene`]. Both views share one scale (metres per pixel) so angles and lengths are true.
//!
//! Encoding: a fixed 256-colour palette (the drawing colours exactly, a grey ramp, a 6x6x6 cube) and,
//! after the first frame, only the rectangle that changed with its unchanged pixels transparent, so
//! a 30 s door run is a few hundred kB, not tens of MB.

use crate::plot::{FONT_FAMILY, register_font};
use crate::scene::{
    OrientedBox, SceneFrame, SceneParams, SceneScratch, door_angle_rad, face_corners_W,
    rotor_disk_W, scene_frame,
};
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use uam_run::RunLog;

/// Simulated time between frames \[s\] (10 frames per simulated second).
pub const FRAME_PERIOD_S: f64 = 0.1;
/// Size of the animation in pixels.
pub const GIF_SIZE: (u32, u32) = (960, 440);
/// Arrow length per newton of force \[m/N\].
pub const FORCE_SCALE_M_PER_N: f64 = 0.03;
/// Height of the header (title, time, legend) \[px\].
const HEADER_PX: i32 = 56;
/// Margin around each view \[px\].
const MARGIN_PX: i32 = 34;
/// Empty space around the scene's extent \[m\].
const PAD_M: f64 = 0.35;

const WHITE_C: RGBColor = RGBColor(255, 255, 255);
const BLACK_C: RGBColor = RGBColor(0, 0, 0);
const GRID: RGBColor = RGBColor(225, 225, 225);
const STRUCT: RGBColor = RGBColor(110, 110, 110);
const FACE: RGBColor = RGBColor(190, 205, 225);
const BODY: RGBColor = RGBColor(30, 30, 30);
const ROTOR: RGBColor = RGBColor(120, 120, 200);
const ARM: RGBColor = RGBColor(230, 120, 20);
const PAD: RGBColor = RGBColor(150, 60, 10);
const TRUE_F: RGBColor = RGBColor(210, 30, 30);
const EST_F: RGBColor = RGBColor(20, 140, 60);
const REF: RGBColor = RGBColor(160, 40, 200);
/// Colours drawn exactly (palette entries of their own).
const EXACT: [RGBColor; 12] =
    [WHITE_C, BLACK_C, GRID, STRUCT, FACE, BODY, ROTOR, ARM, PAD, TRUE_F, EST_F, REF];
/// Palette index of the transparent colour.
const TRANSPARENT: u8 = 255;

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimationInfo {
    /// Frames written.
    pub frames: usize,
    /// Width and height \[px\].
    pub size: (u32, u32),
    /// File size \[bytes\].
    pub bytes: u64,
}

/// Indices of the log rows drawn: the first row, then the first row at or after each further
/// multiple of [`FRAME_PERIOD_S`] from the first row's time.
pub fn frame_rows(log: &RunLog) -> Vec<usize> {
    let mut out = Vec::new();
    let Some(t0) = log.rows.first().map(|r| r.t_s) else { return out };
    let mut k = 0u64;
    for (i, r) in log.rows.iter().enumerate() {
        // Tolerance: logged times are multiples of the loop period up to rounding.
        if r.t_s >= t0 + k as f64 * FRAME_PERIOD_S - 1e-9 {
            out.push(i);
            k = ((r.t_s - t0) / FRAME_PERIOD_S + 1e-9).floor() as u64 + 1;
        }
    }
    out
}

/// World-to-pixel mapping of one view: pixel = origin + scale * (h - h0, v1 - v).
#[derive(Debug, Clone, Copy)]
struct View {
    /// Pixel of the view's top-left corner.
    origin: (i32, i32),
    /// Size in pixels.
    size: (i32, i32),
    /// Pixels per metre.
    scale: f64,
    /// Horizontal world coordinate at the left edge \[m\].
    h0: f64,
    /// Vertical world coordinate at the top edge \[m\].
    v1: f64,
    /// World axis shown vertically: 1 (y, top view) or 2 (z, side view).
    vertical_axis: usize,
}

impl View {
    fn px(&self, p: &Vector3<f64>) -> (i32, i32) {
        let h = self.origin.0 as f64 + self.scale * (p.x - self.h0);
        let v = self.origin.1 as f64 + self.scale * (self.v1 - p[self.vertical_axis]);
        (h.round().clamp(-1e4, 1e4) as i32, v.round().clamp(-1e4, 1e4) as i32)
    }
}

/// The two views, sized so the scene's extent over the whole run fits both at one scale.
fn layout(frames: &[SceneFrame], p: &SceneParams) -> [View; 2] {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    let mut add = |v: &Vector3<f64>| {
        if v.iter().all(|c| c.is_finite()) {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
    };
    for f in frames {
        for c in f.structure_box.corners_W() {
            add(&c);
        }
        for h in &f.rotors_W {
            add(&(h + Vector3::repeat(p.rotor_radius_m)));
            add(&(h - Vector3::repeat(p.rotor_radius_m)));
        }
        f.arm_W.iter().for_each(&mut add);
        add(&f.ee_ref_W);
    }
    if !lo.x.is_finite() {
        lo = Vector3::new(-1.0, -1.0, 0.0);
        hi = Vector3::new(1.0, 1.0, 2.0);
    }
    lo -= Vector3::repeat(PAD_M);
    hi += Vector3::repeat(PAD_M);
    lo.z = lo.z.max(-0.1);
    let (w, h) = (GIF_SIZE.0 as i32, GIF_SIZE.1 as i32);
    let panel_w = w / 2 - 2 * MARGIN_PX;
    let panel_h = h - HEADER_PX - 2 * MARGIN_PX + 10;
    let dx = hi.x - lo.x;
    let scale = (panel_w as f64 / dx)
        .min(panel_h as f64 / (hi.y - lo.y))
        .min(panel_h as f64 / (hi.z - lo.z));
    let make = |col: i32, axis: usize| {
        let extent_v = if axis == 1 { hi.y - lo.y } else { hi.z - lo.z };
        let used = ((dx * scale) as i32, (extent_v * scale) as i32);
        let origin = (
            col * w / 2 + MARGIN_PX + (panel_w - used.0) / 2,
            HEADER_PX + MARGIN_PX - 10 + (panel_h - used.1) / 2,
        );
        View { origin, size: used, scale, h0: lo.x, v1: hi[axis], vertical_axis: axis }
    };
    [make(0, 1), make(1, 2)]
}

type DrawResult = Result<(), String>;

fn derr<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing the animation: {e:?}")
}

/// Grid every 0.5 m with labels, axis names, titles and the legend (drawn once).
fn draw_background<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    views: &[View; 2],
    title: &str,
) -> DrawResult {
    root.fill(&WHITE_C).map_err(derr)?;
    let small = (FONT_FAMILY, 12).into_font().color(&BLACK_C);
    let label = (FONT_FAMILY, 14).into_font().color(&BLACK_C);
    root.draw(&Text::new(
        title.to_string(),
        (10, 6),
        (FONT_FAMILY, 17).into_font().color(&BLACK_C),
    ))
    .map_err(derr)?;
    // Legend.
    let legend: [(RGBColor, u32, &str); 6] = [
        (BODY, 3, "vehicle"),
        (ARM, 3, "arm, pad"),
        (STRUCT, 3, "structure"),
        (TRUE_F, TRUE_F_WIDTH, "contact force (true, wide)"),
        (EST_F, EST_F_WIDTH, "DOB estimate (thin)"),
        (REF, 3, "EE reference"),
    ];
    let mut x = 10;
    for (c, w, text) in legend {
        root.draw(&PathElement::new(vec![(x, 40), (x + 18, 40)], c.stroke_width(w)))
            .map_err(derr)?;
        root.draw(&Text::new(text.to_string(), (x + 22, 33), small.clone())).map_err(derr)?;
        x += 30 + 7 * text.len() as i32;
    }
    root.draw(&Text::new(
        format!("arrows 1 N = {:.0} cm", FORCE_SCALE_M_PER_N * 100.0),
        (x, 33),
        small.clone(),
    ))
    .map_err(derr)?;
    for (v, name, vname) in [(&views[0], "top view", "y [m]"), (&views[1], "side view", "z [m]")] {
        let (ox, oy) = v.origin;
        let (w, h) = v.size;
        let h1 = v.h0 + w as f64 / v.scale;
        let v0 = v.v1 - h as f64 / v.scale;
        let mut g = (v.h0 / 0.5).ceil() * 0.5;
        while g <= h1 {
            let px = ox + ((g - v.h0) * v.scale).round() as i32;
            root.draw(&PathElement::new(vec![(px, oy), (px, oy + h)], GRID.stroke_width(1)))
                .map_err(derr)?;
            root.draw(&Text::new(format!("{g:.1}"), (px - 9, oy + h + 3), small.clone()))
                .map_err(derr)?;
            g += 0.5;
        }
        let mut g = (v0 / 0.5).ceil() * 0.5;
        while g <= v.v1 {
            let py = oy + ((v.v1 - g) * v.scale).round() as i32;
            root.draw(&PathElement::new(vec![(ox, py), (ox + w, py)], GRID.stroke_width(1)))
                .map_err(derr)?;
            root.draw(&Text::new(format!("{:.1}", g + 0.0), (ox - 28, py - 6), small.clone()))
                .map_err(derr)?;
            g += 0.5;
        }
        root.draw(&Rectangle::new([(ox, oy), (ox + w, oy + h)], BLACK_C.stroke_width(1)))
            .map_err(derr)?;
        root.draw(&Text::new(name.to_string(), (ox + 4, oy + 3), label.clone())).map_err(derr)?;
        root.draw(&Text::new("x [m]".to_string(), (ox + w - 34, oy + h + 16), small.clone()))
            .map_err(derr)?;
        root.draw(&Text::new(vname.to_string(), (ox - 30, oy - 16), small.clone()))
            .map_err(derr)?;
        if v.vertical_axis == 2 {
            let floor = v.px(&Vector3::zeros()).1;
            if floor > oy && floor < oy + h {
                root.draw(&PathElement::new(
                    vec![(ox, floor), (ox + w, floor)],
                    STRUCT.stroke_width(2),
                ))
                .map_err(derr)?;
            }
        }
    }
    Ok(())
}

fn line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: Vec<(i32, i32)>,
    c: RGBColor,
    w: u32,
) -> DrawResult {
    root.draw(&PathElement::new(pts, c.stroke_width(w))).map_err(derr)
}

/// Line width of the true contact force's arrow: drawn first and wider than the estimate's
/// ([`EST_F_WIDTH`]), so where the two agree the estimate shows as a thin core inside the true one.
const TRUE_F_WIDTH: u32 = 7;
/// Line width of the DOB estimate's arrow.
const EST_F_WIDTH: u32 = 2;

/// An arrow of width `w` from `from` along `vec` \[m, W\] in a view; nothing when it is shorter
/// than 2 px.
fn arrow<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    v: &View,
    from: &Vector3<f64>,
    vec: &Vector3<f64>,
    c: RGBColor,
    w: u32,
) -> DrawResult {
    let a = v.px(from);
    let b = v.px(&(from + vec));
    let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
    let len = dx.hypot(dy);
    if !len.is_finite() || len < 2.0 {
        return Ok(());
    }
    line(root, vec![a, b], c, w)?;
    let (ux, uy) = (dx / len, dy / len);
    let head = len.min(10.0 + 2.0 * w as f64);
    for s in [-1.0, 1.0] {
        let (cs, sn) = (0.93_f64, 0.37_f64 * s);
        let hx = -(ux * cs - uy * sn) * head;
        let hy = -(ux * sn + uy * cs) * head;
        line(root, vec![b, (b.0 + hx.round() as i32, b.1 + hy.round() as i32)], c, w)?;
    }
    Ok(())
}

fn draw_box<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    v: &View,
    b: &OrientedBox,
) -> DrawResult {
    let c = b.corners_W();
    for (i, j) in OrientedBox::EDGES {
        line(root, vec![v.px(&c[i]), v.px(&c[j])], STRUCT, 2)?;
    }
    Ok(())
}

/// The moving parts of one frame in both views, and the time line.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    views: &[View; 2],
    p: &SceneParams,
    f: &SceneFrame,
) -> DrawResult {
    for v in views {
        // Structure: face filled, then the body's edges.
        let face: Vec<(i32, i32)> = face_corners_W(&f.face).iter().map(|c| v.px(c)).collect();
        root.draw(&Polygon::new(face, FACE.filled())).map_err(derr)?;
        draw_box(root, v, &f.structure_box)?;
        // Rotor disks, then the body's arms from the centre to each hub.
        for hub in &f.rotors_W {
            let mut disk: Vec<(i32, i32)> =
                rotor_disk_W(hub, &f.q_WB, p.rotor_radius_m, 24).iter().map(|c| v.px(c)).collect();
            disk.push(disk[0]);
            line(root, disk, ROTOR, 2)?;
        }
        let c = v.px(&f.p_WB);
        for hub in &f.rotors_W {
            line(root, vec![c, v.px(hub)], BODY, 4)?;
        }
        root.draw(&Circle::new(c, 5, BODY.filled())).map_err(derr)?;
        // Arm links and joints, then the pad.
        let arm: Vec<(i32, i32)> = f.arm_W.iter().map(|a| v.px(a)).collect();
        line(root, arm.clone(), ARM, 4)?;
        for j in &arm[1..arm.len() - 1] {
            root.draw(&Circle::new(*j, 4, PAD.filled())).map_err(derr)?;
        }
        let pad_r = (p.robot.end_effector().pad_radius_m * v.scale).round().max(3.0) as i32;
        root.draw(&Circle::new(v.px(&f.pad_W), pad_r, PAD.filled())).map_err(derr)?;
        // End-effector reference: a cross.
        let (rx, ry) = v.px(&f.ee_ref_W);
        line(root, vec![(rx - 6, ry - 6), (rx + 6, ry + 6)], REF, 2)?;
        line(root, vec![(rx - 6, ry + 6), (rx + 6, ry - 6)], REF, 2)?;
        // Forces at the pad.
        let (f_true, f_est) =
            (f.force_true_W * FORCE_SCALE_M_PER_N, f.force_estimate_W * FORCE_SCALE_M_PER_N);
        arrow(root, v, &f.pad_W, &f_true, TRUE_F, TRUE_F_WIDTH)?;
        arrow(root, v, &f.pad_W, &f_est, EST_F, EST_F_WIDTH)?;
    }
    let mut status = format!(
        "t = {:4.1} s  |F| {:4.1} N (DOB {:4.1} N)  delta {:4.1} mm",
        f.t_s,
        f.force_true_W.norm(),
        f.force_estimate_W.norm(),
        f.delta_m * 1e3
    );
    if let Some(a) = door_angle_rad(&p.structure, f) {
        status += &format!("  door {:4.1} deg", a.to_degrees());
    }
    if f.in_contact {
        status += "  contact";
    }
    root.draw(&Text::new(
        status,
        (GIF_SIZE.0 as i32 / 2 - 100, 8),
        (FONT_FAMILY, 14).into_font().color(&BLACK_C),
    ))
    .map_err(derr)?;
    Ok(())
}

/// The fixed palette: the exact drawing colours, a 24-step grey ramp, a 6x6x6 cube, transparent.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for c in EXACT {
        p.extend([c.0, c.1, c.2]);
    }
    for k in 0..24u32 {
        let g = (k * 255 / 23) as u8;
        p.extend([g, g, g]);
    }
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend([r * 51, g * 51, b * 51]);
            }
        }
    }
    while p.len() < 768 {
        p.push(255);
    }
    p
}

/// Palette index of an RGB pixel (exact colours first, then grey ramp, then the cube).
fn index_of(rgb: &[u8]) -> u8 {
    let (r, g, b) = (rgb[0], rgb[1], rgb[2]);
    for (i, c) in EXACT.iter().enumerate() {
        if c.0 == r && c.1 == g && c.2 == b {
            return i as u8;
        }
    }
    let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
    if mx - mn <= 10 {
        let mean = (r as u32 + g as u32 + b as u32) / 3;
        return (EXACT.len() as u32 + (mean * 23 + 127) / 255) as u8;
    }
    let q = |c: u8| (c as u32 + 25) / 51;
    (EXACT.len() as u32 + 24 + q(r) * 36 + q(g) * 6 + q(b)) as u8
}

/// Writes the animation of a run log to `path`.
pub fn write_animation(
    path: &Path,
    p: &SceneParams,
    log: &RunLog,
    title: &str,
) -> Result<AnimationInfo, String> {
    register_font()?;
    let rows = frame_rows(log);
    if rows.is_empty() {
        return Err(format!("{}: the run logged no samples to animate", path.display()));
    }
    let mut scratch = SceneScratch::default();
    let frames: Vec<SceneFrame> =
        rows.iter().map(|&i| scene_frame(p, &mut scratch, &log.rows[i])).collect();
    let views = layout(&frames, p);
    let (w, h) = GIF_SIZE;
    let n_px = (w * h) as usize;
    let mut background = vec![0u8; 3 * n_px];
    {
        let root = BitMapBackend::with_buffer(&mut background, GIF_SIZE).into_drawing_area();
        draw_background(&root, &views, title)?;
        root.present().map_err(derr)?;
    }
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let ioerr = |e: gif::EncodingError| format!("{}: {e}", path.display());
    let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &palette())
        .map_err(ioerr)?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(ioerr)?;
    let delay_cs = (FRAME_PERIOD_S * 100.0).round() as u16;
    let mut rgb = vec![0u8; 3 * n_px];
    let mut prev: Option<Vec<u8>> = None;
    let mut idx = vec![0u8; n_px];
    for f in &frames {
        rgb.copy_from_slice(&background);
        {
            let root = BitMapBackend::with_buffer(&mut rgb, GIF_SIZE).into_drawing_area();
            draw_frame(&root, &views, p, f)?;
            root.present().map_err(derr)?;
        }
        for (k, px) in rgb.chunks_exact(3).enumerate() {
            idx[k] = index_of(px);
        }
        let frame = match &prev {
            None => gif::Frame {
                width: w as u16,
                height: h as u16,
                buffer: std::borrow::Cow::Borrowed(&idx),
                delay: delay_cs,
                dispose: gif::DisposalMethod::Keep,
                ..gif::Frame::default()
            },
            Some(old) => changed_rect(old, &idx, w as usize, h as usize, delay_cs),
        };
        enc.write_frame(&frame).map_err(ioerr)?;
        prev = Some(idx.clone());
    }
    drop(enc);
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    Ok(AnimationInfo { frames: frames.len(), size: GIF_SIZE, bytes })
}

/// One frame of the animation's scene as RGB pixels (row-major, 3 bytes per pixel, `GIF_SIZE`):
/// the log rows `rows` set the views' extent (pass the whole run so far for a steady camera) and
/// the last of them is drawn. For a live view such as a Gymnasium environment's `rgb_array`.
pub fn render_rgb(
    p: &SceneParams,
    rows: &[uam_run::LogRow],
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font()?;
    let Some(last) = rows.last() else {
        return Err("no log row to draw yet".into());
    };
    let mut scratch = SceneScratch::default();
    let frames: Vec<SceneFrame> = rows.iter().map(|r| scene_frame(p, &mut scratch, r)).collect();
    let views = layout(&frames, p);
    let (w, h) = GIF_SIZE;
    let mut rgb = vec![0u8; 3 * (w * h) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, GIF_SIZE).into_drawing_area();
        draw_background(&root, &views, title)?;
        let f = scene_frame(p, &mut scratch, last);
        draw_frame(&root, &views, p, &f)?;
        root.present().map_err(derr)?;
    }
    Ok(rgb)
}

/// The sub-frame covering the pixels that changed from `old` to `new`, the unchanged ones in it
/// transparent (a 1x1 transparent frame when nothing changed).
fn changed_rect(old: &[u8], new: &[u8], w: usize, h: usize, delay: u16) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let (a, b) = (&old[y * w..(y + 1) * w], &new[y * w..(y + 1) * w]);
        if a == b {
            continue;
        }
        y0 = y0.min(y);
        y1 = y1.max(y);
        let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
        let last = a.iter().zip(b).rposition(|(p, q)| p != q).unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let (cw, ch) = (x1 - x0 + 1, y1 - y0 + 1);
    let mut buf = Vec::with_capacity(cw * ch);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let k = y * w + x;
            buf.push(if old[k] == new[k] { TRANSPARENT } else { new[k] });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: cw as u16,
        height: ch as u16,
        buffer: std::borrow::Cow::Owned(buf),
        transparent: Some(TRANSPARENT),
        delay,
        dispose: gif::DisposalMethod::Keep,
        ..gif::Frame::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_model::RobotParams;
    use uam_run::LogRow;
    use uam_sim::structures::{CartParams, StructureParams};

    fn params() -> SceneParams {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
        let robot = RobotParams::from_file(path).unwrap();
        SceneParams::new(robot, StructureParams::Cart(CartParams::default()))
    }

    /// Decodes a GIF into full RGBA frames (composited as a viewer does).
    fn decode(path: &Path) -> (u16, u16, Vec<Vec<u8>>, Vec<u16>) {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
        let (w, h) = (d.width(), d.height());
        let mut canvas = vec![0u8; w as usize * h as usize * 4];
        let (mut frames, mut delays) = (Vec::new(), Vec::new());
        while let Some(f) = d.read_next_frame().unwrap() {
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let s = 4 * (y * f.width as usize + x);
                    if f.buffer[s + 3] == 0 {
                        continue;
                    }
                    let t = 4 * ((y + f.top as usize) * w as usize + x + f.left as usize);
                    canvas[t..t + 4].copy_from_slice(&f.buffer[s..s + 4]);
                }
            }
            frames.push(canvas.clone());
            delays.push(f.delay);
        }
        (w, h, frames, delays)
    }

    /// Mean pixel column of a colour in a view of a frame.
    /// Inside the view's frame only, below its title: anti-aliased text elsewhere (legend, tick
    /// labels) can hit a drawing colour exactly.
    fn mean_column(rgba: &[u8], w: usize, c: RGBColor, v: &View) -> f64 {
        let (mut sum, mut n) = (0.0, 0.0);
        let (x0, y0) = (v.origin.0 as usize + 1, v.origin.1 as usize + 22);
        let (x1, y1) = (x0 + v.size.0 as usize - 2, v.origin.1 as usize + v.size.1 as usize - 1);
        for (k, px) in rgba.chunks_exact(4).enumerate() {
            let (x, y) = (k % w, k / w);
            let inside = x >= x0 && x < x1 && y >= y0 && y < y1;
            if inside && px[0] == c.0 && px[1] == c.1 && px[2] == c.2 {
                sum += x as f64;
                n += 1.0;
            }
        }
        assert!(n > 0.0, "colour {c:?} not drawn");
        sum / n
    }

    /// A synthetic 2.5 s log sampled at 10 ms with the pad moving 1 m along +x: 25 + 1 frames
    /// (t = 0.01 ... 2.51 every 0.1 s), each of the stated size and delay, and the vehicle's body
    /// moves right by 1 m at the layout's scale between the first and last frame.
    #[test]
    fn gif_has_the_expected_frames_size_and_motion() {
        let rows: Vec<LogRow> = (0..251)
            .map(|i| {
                let t = 0.01 + i as f64 * 0.01;
                LogRow {
                    t_s: t,
                    pe_x_m: -0.5 + (i as f64 / 250.0),
                    pe_z_m: 1.0,
                    structure_x_m: 2.0,
                    // The reference cross away from the body so it never covers it.
                    pe_ref_x_m: 0.0,
                    pe_ref_y_m: -0.9,
                    pe_ref_z_m: 1.0,
                    f_contact_x_n: -5.0,
                    d_u_hat_x_m_s2: -1.0,
                    ..LogRow::default()
                }
            })
            .collect();
        let log = RunLog { rows };
        let expect = 1 + ((log.rows[250].t_s - log.rows[0].t_s) / FRAME_PERIOD_S + 1e-9) as usize;
        assert_eq!(expect, 26);
        let p = params();
        let dir = std::env::temp_dir().join(format!("uam-anim-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("animation.gif");
        let info = write_animation(&path, &p, &log, "test").unwrap();
        assert_eq!(info.frames, expect);
        let (w, h, frames, delays) = decode(&path);
        assert_eq!((w as u32, h as u32), GIF_SIZE);
        assert_eq!(frames.len(), expect);
        assert!(delays.iter().all(|&d| d == 10), "{delays:?}");
        assert!(info.bytes < 2_000_000, "{} bytes", info.bytes);
        // The scale of the layout: recompute it from the same frames.
        let mut scratch = SceneScratch::default();
        let scene: Vec<SceneFrame> =
            frame_rows(&log).iter().map(|&i| scene_frame(&p, &mut scratch, &log.rows[i])).collect();
        let views = layout(&scene, &p);
        let moved_m = scene.last().unwrap().p_WB.x - scene[0].p_WB.x;
        let moved_px = mean_column(frames.last().unwrap(), w as usize, BODY, &views[0])
            - mean_column(&frames[0], w as usize, BODY, &views[0]);
        assert!(
            (moved_px - moved_m * views[0].scale).abs() < 1.0,
            "body moved {moved_px} px, expected {}",
            moved_m * views[0].scale
        );
        // Forces are drawn: both arrow colours appear.
        for c in [TRUE_F, EST_F, ARM, REF] {
            mean_column(&frames[5], w as usize, c, &views[0]);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn frame_rows_take_one_sample_per_period() {
        let rows = |dt: f64, n: usize| RunLog {
            rows: (0..n).map(|i| LogRow { t_s: i as f64 * dt, ..LogRow::default() }).collect(),
        };
        assert_eq!(frame_rows(&rows(0.01, 1000)).len(), 100);
        assert_eq!(frame_rows(&rows(0.01, 1001)).len(), 101);
        assert_eq!(frame_rows(&rows(0.004, 250)).len(), 10);
        assert_eq!(frame_rows(&rows(0.25, 8)).len(), 8);
        assert!(frame_rows(&RunLog::default()).is_empty());
        let r = rows(0.01, 1000);
        assert_eq!(frame_rows(&r)[3], 30);
    }

    #[test]
    fn palette_maps_drawing_colours_exactly() {
        let p = palette();
        assert_eq!(p.len(), 768);
        for (i, c) in EXACT.iter().enumerate() {
            assert_eq!(index_of(&[c.0, c.1, c.2]) as usize, i);
        }
        // Any colour maps to an entry within half a cube step per channel.
        for rgb in [[12u8, 200, 99], [250, 3, 128], [128, 128, 131], [77, 77, 77]] {
            let k = index_of(&rgb) as usize;
            assert!(k < 255);
            for ch in 0..3 {
                assert!((p[3 * k + ch] as i32 - rgb[ch] as i32).abs() <= 26, "{rgb:?} -> {k}");
            }
        }
    }
}
