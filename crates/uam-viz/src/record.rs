//! A Rerun recording of one run (`uam run --rrd FILE`, cargo feature `rerun`), on the `sim_time`
//! timeline, with this entity tree (an interface: blueprints and queries are written against it,
//! docs/VISUALIZATION.md):
//!
//! - `world`: ENU, z up (view coordinates);
//! - `world/vehicle`: the base pose (`Transform3D`, translation `p_WB` and rotation `R_WB`) with the
//!   body arms (centre to each rotor hub) drawn in B; `world/vehicle/rotors`: the rotor disks in B;
//! - `world/arm`: the links (base origin, each joint, the pad) in W; `world/arm/joints`: the joints
//!   and the pad (its radius) as points;
//! - `world/structure`: the cart box, door slab or wall, with its pose (centre and rotation of the
//!   box); `world/structure/face`: the contact face's outline;
//! - `world/contact/force_true`, `world/contact/force_estimate`: arrows at the pad, the true contact
//!   force on the pad and the horizontal DOB's estimate `m_c d_u_hat`, at 0.03 m per newton;
//! - `world/reference`: the end-effector reference `p_e,r`, labelled with the penetration delta;
//! - `plots/<column>`: every `log.csv` column as a scalar series, at every logged sample.
//!
//! The 3-D entities are logged at the animation's 10 samples per simulated second; the plots at
//! every sample (100 per second by default). A blueprint puts the 3-D view beside the paper's three
//! plots (horizontal position, attitude, arm joints).

use crate::animate::{FORCE_SCALE_M_PER_N, frame_rows};
use crate::scene::{SceneParams, SceneScratch, face_corners_W, rotor_disk_W, scene_frame};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
};
use rerun::{
    Arrows3D, Boxes3D, Color, LineStrips3D, Points3D, RecordingStream, Scalars, SeriesLines,
    TimeColumn, Transform3D, ViewCoordinates,
};
use std::path::Path;
use uam_run::RunLog;
use uam_run::log::column_names;

/// Name of the timeline: simulated time.
pub const TIMELINE: &str = "sim_time";

/// The paper's three plots: panel name and its `plots/` columns.
pub const PAPER_PLOTS: [(&str, &[&str]); 3] = [
    (
        "horizontal position [m]",
        &["pe_x_m", "pe_ref_x_m", "ps_x_m", "pe_y_m", "pe_ref_y_m", "ps_y_m"],
    ),
    (
        "attitude [rad]",
        &["roll_rad", "roll_ref_rad", "pitch_rad", "pitch_ref_rad", "yaw_rad", "yaw_ref_rad"],
    ),
    ("arm joints [rad]", &["theta1_rad", "theta1_ref_rad", "theta2_rad", "theta2_ref_rad"]),
];

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

type Res<T> = Result<T, String>;

fn e<E: std::fmt::Display>(err: E) -> String {
    format!("writing the recording: {err}")
}

/// Every `log.csv` column as `(name, values)`, from the log's own CSV (so the names and values are
/// exactly the file's).
fn columns(log: &RunLog) -> Res<Vec<(String, Vec<f64>)>> {
    let mut buf = Vec::new();
    log.write_csv(&mut buf).map_err(e)?;
    let names = column_names();
    let mut cols: Vec<(String, Vec<f64>)> =
        names.iter().map(|n| (n.clone(), Vec::with_capacity(log.rows.len()))).collect();
    let mut rd = csv::Reader::from_reader(buf.as_slice());
    for rec in rd.records() {
        let rec = rec.map_err(e)?;
        for (k, field) in rec.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| e(format!("column {k}: {field}")))?;
            cols[k].1.push(v);
        }
    }
    Ok(cols)
}

fn blueprint() -> Blueprint {
    let plots: Vec<_> = PAPER_PLOTS
        .iter()
        .map(|(name, cols)| {
            TimeSeriesView::new(*name)
                .with_origin("/plots")
                .with_contents(cols.iter().map(|c| format!("/plots/{c}")))
                .into()
        })
        .collect();
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("3-D").with_origin("/world").into(),
            Vertical::new(plots).into(),
        ])
        .with_column_shares([0.55, 0.45]),
    )
}

/// Writes the recording of a run log to `path`.
pub fn write_recording(path: &Path, p: &SceneParams, log: &RunLog, title: &str) -> Res<()> {
    let rec =
        rerun::RecordingStreamBuilder::new("uam").recording_name(title).save(path).map_err(e)?;
    write_to(&rec, p, log)?;
    blueprint().send(&rec, BlueprintActivation::default()).map_err(e)?;
    rec.flush_blocking().map_err(e)?;
    Ok(())
}

fn write_to(rec: &RecordingStream, p: &SceneParams, log: &RunLog) -> Res<()> {
    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(e)?;
    // Body and rotors in B (static; the pose moves them).
    let hubs: Vec<Vector3<f64>> = p.robot.rotors().iter().map(|r| r.position_B_m).collect();
    let body: Vec<Vec<[f32; 3]>> = hubs.iter().map(|h| vec![[0.0; 3], v3(h)]).collect();
    rec.log_static(
        "world/vehicle",
        &LineStrips3D::new(body).with_colors([Color::from_rgb(30, 30, 30)]).with_radii([0.012]),
    )
    .map_err(e)?;
    let disks: Vec<Vec<[f32; 3]>> = hubs
        .iter()
        .map(|h| {
            let mut d: Vec<[f32; 3]> =
                rotor_disk_W(h, &UnitQuaternion::identity(), p.rotor_radius_m, 32)
                    .iter()
                    .map(v3)
                    .collect();
            d.push(d[0]);
            d
        })
        .collect();
    rec.log_static(
        "world/vehicle/rotors",
        &LineStrips3D::new(disks).with_colors([Color::from_rgb(120, 120, 200)]).with_radii([0.005]),
    )
    .map_err(e)?;
    let pad_r = p.robot.end_effector().pad_radius_m as f32;
    let mut scratch = SceneScratch::default();
    for &i in &frame_rows(log) {
        let f = scene_frame(p, &mut scratch, &log.rows[i]);
        rec.set_duration_secs(TIMELINE, f.t_s);
        rec.log(
            "world/vehicle",
            &Transform3D::from_translation_rotation(v3(&f.p_WB), quat(&f.q_WB)),
        )
        .map_err(e)?;
        let arm: Vec<[f32; 3]> = f.arm_W.iter().map(v3).collect();
        rec.log(
            "world/arm",
            &LineStrips3D::new([arm.clone()])
                .with_colors([Color::from_rgb(230, 120, 20)])
                .with_radii([0.01]),
        )
        .map_err(e)?;
        let mut radii = vec![0.015_f32; arm.len()];
        radii[arm.len() - 1] = pad_r;
        rec.log(
            "world/arm/joints",
            &Points3D::new(arm).with_radii(radii).with_colors([Color::from_rgb(150, 60, 10)]),
        )
        .map_err(e)?;
        let b = &f.structure_box;
        let q_box = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(b.R_W));
        rec.log(
            "world/structure",
            &Boxes3D::from_centers_and_half_sizes([v3(&b.center_W)], [v3(&b.half_m)])
                .with_quaternions([quat(&q_box)])
                .with_colors([Color::from_rgb(110, 110, 110)]),
        )
        .map_err(e)?;
        let mut face: Vec<[f32; 3]> = face_corners_W(&f.face).iter().map(v3).collect();
        face.push(face[0]);
        rec.log(
            "world/structure/face",
            &LineStrips3D::new([face])
                .with_colors([Color::from_rgb(90, 120, 200)])
                .with_radii([0.008]),
        )
        .map_err(e)?;
        for (path, force, color) in [
            ("world/contact/force_true", f.force_true_W, Color::from_rgb(210, 30, 30)),
            ("world/contact/force_estimate", f.force_estimate_W, Color::from_rgb(20, 140, 60)),
        ] {
            rec.log(
                path,
                &Arrows3D::from_vectors([v3(&(force * FORCE_SCALE_M_PER_N))])
                    .with_origins([v3(&f.pad_W)])
                    .with_colors([color])
                    .with_labels([format!("{:.1} N", force.norm())]),
            )
            .map_err(e)?;
        }
        rec.log(
            "world/reference",
            &Points3D::new([v3(&f.ee_ref_W)])
                .with_radii([0.02])
                .with_colors([Color::from_rgb(160, 40, 200)])
                .with_labels([format!("p_e,r  delta {:.1} mm", f.delta_m * 1e3)]),
        )
        .map_err(e)?;
    }
    // Every log column as a scalar series, sent as columns (one chunk per column).
    let cols = columns(log)?;
    let t: Vec<f64> = log.rows.iter().map(|r| r.t_s).collect();
    for (name, values) in cols {
        let path = format!("plots/{name}");
        rec.log_static(path.as_str(), &SeriesLines::new().with_names([name.as_str()]))
            .map_err(e)?;
        rec.send_columns(
            path.as_str(),
            [TimeColumn::new_duration_secs(TIMELINE, t.iter().copied())],
            Scalars::new(values).columns_of_unit_batches().map_err(e)?,
        )
        .map_err(e)?;
    }
    Ok(())
}
