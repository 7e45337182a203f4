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
pub fn run(a: &CheckArgs) -> Result<(), CliError> {
    let text = std::fs::read_to_string(&a.file).map_err(|e| {
        CliError::BadInput(format!(
            "{}: (file): cannot read: {e} (allowed: a readable file)",
            a.file.display()
        ))
    })?;
    match classify(&a.file, &text)? {
        FileKind::Scenario => {
            let s = Scenario::from_str_at(&text, &a.file)?;
            // The robot file's warnings come before the full check's errors: a unit slip there
            // (a 30 s rotor) is also what the controller's model of the robot refuses.
            if let Ok(r) = uam_model::RobotParams::from_file(&s.robot_path) {
                for w in crate::plausible::robot_warnings(&r) {
                    eprintln!("warning: {}: {w}", s.robot_path.display());
                }
            }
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
            let sw = uam_sweep::SweepSpec::from_file(&a.file)?;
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

/// The servos whose velocity loop is too stiff for a step of `dt_s` of the runs' integrator
/// ([`uam_sim::integrator::Method::default`], Kutta's RK3): a servo's torque `k_v (w_cmd - q_dot)`
/// on a joint of effective inertia `I` (armature plus the link inertia the joint sees with the
/// base and the other joints free, `1 / (M^-1)_jj` at the upright base and zero joint angles) is a
/// real pole `lambda = k_v / I`; the step is unstable past `lambda dt` greater than the method's
/// real stability limit (2.512 for Kutta's RK3, 2.785 for RK4). One message per such joint (empty
/// when all are fine).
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
    let method = uam_sim::integrator::Method::default();
    let bound = method.real_stability_limit();
    let mut out = Vec::new();
    for (k, servo) in robot.servos().iter().enumerate() {
        let inertia = 1.0 / inv[(6 + k, 6 + k)];
        let lambda = servo.velocity_gain_n_m_s_per_rad / inertia;
        let z = lambda * dt_s;
        if z.is_nan() || z > bound {
            out.push(format!(
                "servos[{k}]: velocity loop too stiff for the physics step: k_v / I = {:.4} / {:.3e} \
                 kg m^2 (armature {:.3e} + link) = {lambda:.1} 1/s, times dt {dt_s} s = {z:.2} > {} \
                 (the stability bound of the integrator, {}); the joint will oscillate or diverge \
                 (allowed: a larger armature_kg_m2 or a smaller timing.physics_dt_s)",
                servo.velocity_gain_n_m_s_per_rad,
                inertia,
                servo.armature_kg_m2,
                bound,
                method.name()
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

#[cfg(test)]
mod tests {
    use super::servo_stiffness_warnings;

    /// `lambda = k_v / I` [1/s] as a warning prints it (`... = 1234.5 1/s, times dt ...`).
    fn lambda_of(message: &str) -> f64 {
        message.split(" 1/s").next().unwrap().rsplit("= ").next().unwrap().parse().unwrap()
    }

    /// The servo check uses the runs' integrator's bound: a step just past Kutta's RK3 limit
    /// (2.512) warns although it is inside RK4's (2.785), and a step just under it does not.
    #[test]
    fn servo_check_uses_the_default_integrators_stability_limit() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
        let robot = uam_model::RobotParams::from_file(std::path::Path::new(path)).unwrap();
        let limit = uam_sim::integrator::Method::default().real_stability_limit();
        assert_eq!(limit, 2.512);
        // A 1 s step makes every servo warn; each message gives its `lambda`.
        let w = servo_stiffness_warnings(&robot, 1.0);
        assert_eq!(w.len(), robot.servos().len(), "{w:?}");
        let lambdas: Vec<f64> = w.iter().map(|m| lambda_of(m)).collect();
        let stiffest = lambdas.iter().cloned().fold(0.0, f64::max);
        assert!(lambdas.iter().all(|l| *l > 0.0), "{lambdas:?}");
        // Every servo 1 % inside the limit: no warning.
        assert!(servo_stiffness_warnings(&robot, 0.99 * limit / stiffest).is_empty());
        // Servo 0 2 % past Kutta's limit, still inside RK4's: it warns, naming the bound and
        // the method.
        assert!(1.02 * limit < 2.785);
        let w = servo_stiffness_warnings(&robot, 1.02 * limit / lambdas[0]);
        assert!(
            w.iter()
                .any(|m| m.starts_with("servos[0]") && m.contains("2.512") && m.contains("kutta3")),
            "{w:?}"
        );
    }
}
