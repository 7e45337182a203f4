//! `uam check FILE`: validates a scenario, a robot or a sweep file (chosen by content) and explains
//! every problem; the warnings and notes are the libraries' (`uam_run::plausible`,
//! `uam_sweep::spec::sweep_path_notes`), printed here.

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
                for w in uam_run::plausible::servo_stiffness_warnings(&r, s.timing.physics_dt_s) {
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
            for w in uam_run::plausible::servo_stiffness_warnings(&r, dt) {
                eprintln!("warning: {}: {w}", a.file.display());
            }
            for w in crate::plausible::robot_warnings(&r) {
                eprintln!("warning: {}: {w}", a.file.display());
            }
            println!("{}: ok (robot {})", a.file.display(), r.summary());
        }
        FileKind::Sweep => {
            let sw = uam_sweep::SweepSpec::from_file_with(&a.file, registry)?;
            for n in uam_sweep::spec::sweep_path_notes(&text) {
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

/// Prints [`renamed_field_notes`] of `file` as `note: FILE: ...` on stderr.
fn print_renamed_field_notes(file: &Path, text: &str) {
    for n in uam_run::plausible::renamed_field_notes(text) {
        eprintln!("note: {}: {n}", file.display());
    }
}
