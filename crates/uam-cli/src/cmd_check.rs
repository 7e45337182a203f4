//! `uam check FILE`: validates a scenario, a robot or a sweep file (chosen by content) and explains
//! every problem.

use crate::error::CliError;
use std::path::{Path, PathBuf};
use uam_run::Scenario;

/// Arguments of `uam check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// A scenario TOML, a robot TOML, a URDF, or a sweep TOML.
    pub file: PathBuf,
}

/// What a file is, judged by its content.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario (has `structure` or `duration_s`).
    Scenario,
    /// A robot description (TOML with `base`/`joints`/`rotors`, or a URDF).
    Robot,
    /// A sweep (has `scenario` and `param`, `grid`, `samples` or `controllers`).
    Sweep,
}

/// Decides the kind of a file from its text: URDF (XML) or robot TOML keys, else scenario keys.
pub fn classify(path: &Path, text: &str) -> Result<FileKind, CliError> {
    let t = text.trim_start();
    if t.starts_with('<') || path.extension().is_some_and(|e| e == "urdf") {
        return Ok(FileKind::Robot);
    }
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        CliError::BadInput(format!(
            "{}: (file): not valid TOML: {}",
            path.display(),
            e.message().trim()
        ))
    })?;
    if table.contains_key("scenario")
        && ["param", "grid", "samples", "controllers"].iter().any(|k| table.contains_key(*k))
    {
        Ok(FileKind::Sweep)
    } else if table.contains_key("structure")
        || table.contains_key("duration_s")
        || table.contains_key("robot")
    {
        Ok(FileKind::Scenario)
    } else if table.contains_key("base")
        || table.contains_key("joints")
        || table.contains_key("rotors")
    {
        Ok(FileKind::Robot)
    } else {
        Err(CliError::BadInput(format!(
            "{}: (file): cannot tell what kind of file this is (allowed: a scenario with `robot`, \
             `duration_s` and `[structure]`, a robot with `[base]`, `[[joints]]` and `[[rotors]]`, a URDF, \
             or a sweep with `scenario` and `[[param]]`/`[[grid]]`)",
            path.display()
        )))
    }
}

/// Runs `uam check`.
pub fn run(a: &CheckArgs, registry: &uam_run::ControllerRegistry) -> Result<(), CliError> {
    let text = std::fs::read_to_string(&a.file).map_err(|e| {
        CliError::BadInput(format!(
            "{}: (file): cannot read: {e} (allowed: a readable file)",
            a.file.display()
        ))
    })?;
    match classify(&a.file, &text)? {
        FileKind::Scenario => {
            let s = Scenario::from_str_at(&text, &a.file)?;
            uam_run::runner::check(&s)?;
            print_renamed_field_notes(&a.file, &text);
            if let Ok(robot_text) = std::fs::read_to_string(&s.robot_path) {
                print_renamed_field_notes(&s.robot_path, &robot_text);
            }
            for w in crate::plausible::scenario_warnings(&s) {
                eprintln!("warning: {}: {w}", a.file.display());
            }
            if let Ok(r) = uam_model::RobotParams::from_file(&s.robot_path) {
                for w in servo_stiffness_warnings(&r, s.timing.physics_dt_s) {
                    eprintln!("warning: {}: {w}", a.file.display());
                }
                for w in crate::plausible::robot_warnings(&r) {
                    eprintln!("warning: {}: {w}", s.robot_path.display());
                }
            }
            println!(
                "{}: ok (scenario `{}`: {}, {} s, controller {}, seed {})",
                a.file.display(),
                s.name,
                s.structure.kind(),
                s.duration_s,
                s.controller,
                s.seed
            );
        }
        FileKind::Robot => {
            let r = uam_model::RobotParams::from_file(&a.file)
                .map_err(|e| CliError::BadInput(e.to_string()))?;
            print_renamed_field_notes(&a.file, &text);
            let dt = uam_run::scenario::TimingSpec::default().physics_dt_s;
            for w in servo_stiffness_warnings(&r, dt) {
                eprintln!("warning: {}: {w}", a.file.display());
            }
            for w in crate::plausible::robot_warnings(&r) {
                eprintln!("warning: {}: {w}", a.file.display());
            }
            println!("{}: ok (robot {})", a.file.display(), r.summary());
        }
        FileKind::Sweep => {
            let sw = uam_sweep::SweepSpec::from_file_with(&a.file, registry)?;
            for n in sweep_path_notes(&text) {
                eprintln!("note: {}: {n}", a.file.display());
            }
            println!(
                "{}: ok (sweep: {} runs, controllers {})",
                a.file.display(),
                sw.total_runs(),
                sw.controllers.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")
            );
        }
    }
    Ok(())
}

/// Every renamed field of the files `uam check` reads that is still read under its old name, as
/// `(old, new)`: the robot file's ([`uam_model::robot_file::RENAMED_FIELDS`]; a scenario's own
/// fields have not been renamed).
fn renamed_fields() -> impl Iterator<Item = (&'static str, &'static str)> {
    uam_model::robot_file::RENAMED_FIELDS.into_iter()
}

/// One note per field of a TOML file spelled with a deprecated name, with its path
/// (`servos[1].speed_limit_radps: deprecated name, read as speed_limit_rad_s ...`); empty for a
/// file that is not TOML (a URDF) or uses the current names.
pub fn renamed_field_notes(text: &str) -> Vec<String> {
    fn walk(v: &toml::Value, path: &str, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, child) in t {
                    let here = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                    if let Some((_, new)) = renamed_fields().find(|(old, _)| old == k) {
                        out.push(format!(
                            "{here}: deprecated name, read as `{new}` (rename it; the old name \
                             will stop being read; docs/CHANGELOG.md)"
                        ));
                    }
                    walk(child, &here, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, child) in a.iter().enumerate() {
                    walk(child, &format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(table) = toml::from_str::<toml::Table>(text) {
        walk(&toml::Value::Table(table), "", &mut out);
    }
    out
}

/// Prints [`renamed_field_notes`] of `file` as `note: FILE: ...` on stderr.
fn print_renamed_field_notes(file: &Path, text: &str) {
    for n in renamed_field_notes(text) {
        eprintln!("note: {}: {n}", file.display());
    }
}

/// RK4's stability bound on the negative real axis: `|lambda dt| <= 2.785` (the real root of
/// `1 + z + z^2/2 + z^3/6 + z^4/24 = 1` other than 0, to three decimals).
pub const RK4_REAL_STABILITY_BOUND: f64 = 2.785;

/// The servos whose velocity loop is too stiff for an RK4 step of `dt_s`: a servo's torque
/// `k_v (w_cmd - q_dot)` on a joint of effective inertia `I` (armature plus the link inertia the
/// joint sees with the base and the other joints free, `1 / (M^-1)_jj` at the upright base and
/// zero joint angles) is a real pole `lambda = k_v / I`; RK4 is unstable past
/// `lambda dt > 2.785`. One message per such joint (empty when all are fine).
pub fn servo_stiffness_warnings(robot: &uam_model::RobotParams, dt_s: f64) -> Vec<String> {
    let nv = robot.nv();
    let mut q = uam_model::ConfigVector::zeros();
    q[6] = 1.0;
    let mut data = uam_model::Data::new();
    let m = uam_model::mass_matrix(robot, &mut data, &q);
    let dense = nalgebra::DMatrix::from_fn(nv, nv, |r, c| m[(r, c)]);
    let Some(inv) = dense.try_inverse() else {
        return vec!["the mass matrix at zero joint angles is singular".into()];
    };
    let mut out = Vec::new();
    for (k, servo) in robot.servos().iter().enumerate() {
        let inertia = 1.0 / inv[(6 + k, 6 + k)];
        let lambda = servo.velocity_gain_n_m_s_per_rad / inertia;
        let z = lambda * dt_s;
        if z.is_nan() || z > RK4_REAL_STABILITY_BOUND {
            out.push(format!(
                "servos[{k}]: velocity loop too stiff for the physics step: k_v / I = {:.4} / {:.3e} \
                 kg m^2 (armature {:.3e} + link) = {lambda:.1} 1/s, times dt {dt_s} s = {z:.2} > {} \
                 (RK4's stability bound); the joint will oscillate or diverge (allowed: a larger \
                 armature_kg_m2 or a smaller timing.physics_dt_s)",
                servo.velocity_gain_n_m_s_per_rad,
                inertia,
                servo.armature_kg_m2,
                RK4_REAL_STABILITY_BOUND
            ));
        }
    }
    out
}

/// One note per sweep path spelled with the `controller.` shorthand (`controller.dob.eps_u_s`):
/// the scenario file's section is `[controller_config]`, and that is the name the docs use.
pub fn sweep_path_notes(text: &str) -> Vec<String> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else { return Vec::new() };
    let mut out = Vec::new();
    for section in ["param", "grid", "set"] {
        let Some(entries) = table.get(section).and_then(|v| v.as_array()) else { continue };
        for (i, e) in entries.iter().enumerate() {
            let paths = e
                .get("path")
                .into_iter()
                .chain(e.get("paths").and_then(|p| p.as_array()).into_iter().flatten());
            for p in paths.filter_map(|p| p.as_str()) {
                if let Some(rest) = p.strip_prefix("controller.") {
                    out.push(format!(
                        "{section}[{i}]: path \"{p}\" is read as \"controller_config.{rest}\" \
                         (write it so: the scenario's section is [controller_config])"
                    ));
                }
            }
        }
    }
    out
}
