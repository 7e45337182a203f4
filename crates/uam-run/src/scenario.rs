//! Scenario files: one experiment (structure, robot, controller, sensors, timing, seed, duration).
//!
//! A scenario is a TOML file with a typed schema (`deny_unknown_fields`, `kind = "wall" | "cart" |
//! "door"` for the structure). [`Scenario::from_file`] parses and validates it into read-only
//! parameters; every problem is reported with the file, the dotted field and what is allowed.
//!
//! World frame: ENU, the vehicle starts in front of the structure and pushes along +x. The contact
//! face of every structure is vertical; its geometry (face position, door hinge and lever arm) is
//! given here, its physics (friction, mass distribution, size, hinge friction and closer) is the
//! simulator's shared calibration (`uam_sim::structures`) unless `[structure.physics]` overrides
//! it, and the contact law's (stiffness, damping, friction) unless `[contact]` does. The paper's
//! five scenarios override nothing.
//!
//! ```toml
//! robot = "../robots/s500-2dof.toml"   # relative to this file
//! duration_s = 10.0
//! seed = 1
//! controller = "dob"                  # a name of uam_control::Variant::ALL
//! [initial]
//! position_m = [0.0, 0.0, 1.0]        # multirotor CoM in W
//! yaw_deg = 0.0
//! [structure]
//! kind = "cart"
//! mass_kg = 42.0
//! position_m = [1.0, 0.0]              # cart CoM on the floor (its face at x = 0.6 m)
//! [structure.physics]                  # optional: your own structure (uam_sim::structures::CartParams)
//! mu_static = 0.06
//! mu_rolling = 0.04
//! [contact]                            # optional: the contact law (uam_sim::contact::ContactParams)
//! stiffness_n_per_m = 8000.0
//! ```
//!
//! Whether the vehicle starts in front of the face is checked when the run is set up
//! ([`crate::runner::check`]), where the face geometry is known.

#![allow(non_snake_case)]

use crate::controller_file::ControllerFile;
use crate::error::{FieldError, LoadError, field_error_from_toml};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Controller variant names accepted in files and on the command line (docs/CONTROLLER.md, variants):
/// the controller crate's own [`Variant`](uam_control::Variant).
pub type ControllerName = uam_control::Variant;

/// The allowed controller names, for error messages: [`uam_control::Variant::NAMES`], built from
/// `Variant::ALL` (a new variant is listed without an edit here).
pub const CONTROLLER_NAMES: &str = uam_control::Variant::NAMES;

/// Parses a controller name; the error names `field` and the allowed names.
pub fn parse_controller(name: &str, field: &str) -> Result<ControllerName, FieldError> {
    name.parse::<ControllerName>().map_err(|_| {
        FieldError::new(field, format!("unknown controller \"{name}\""), CONTROLLER_NAMES)
    })
}

/// Where the vehicle starts (hovering at rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Multirotor centre of mass in W \[m\].
    pub position_m: [f64; 3],
    /// Initial yaw \[deg\] (degrees at the edge; stored in radians after validation).
    #[serde(default)]
    pub yaw_deg: f64,
}

/// The structure pushed, tagged by `kind`: the simulator's own `[structure]` section
/// ([`uam_sim::structures::StructureSection`], each kind's section, its range checks and its
/// `[structure.physics]` overrides there).
pub type StructureSpec = uam_sim::structures::StructureSection;
/// `kind = "wall"`: [`uam_sim::structures::WallSection`].
pub type WallSpec = uam_sim::structures::WallSection;
/// `kind = "cart"`: [`uam_sim::structures::CartSection`].
pub type CartSpec = uam_sim::structures::CartSection;
/// `kind = "door"`: [`uam_sim::structures::DoorSection`].
pub type DoorSpec = uam_sim::structures::DoorSection;

/// Loop periods (docs/CONTROLLER.md, "Loop rates"). Every period must be a whole multiple of the
/// physics step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingSpec {
    /// Physics (RK4) step \[s\].
    pub physics_dt_s: f64,
    /// Position loop, horizontal and z DOB, reference generator \[s\] (100 Hz).
    pub position_period_s: f64,
    /// Attitude loop and attitude DOB \[s\] (250 Hz).
    pub attitude_period_s: f64,
}

impl Default for TimingSpec {
    fn default() -> Self {
        Self { physics_dt_s: 0.002, position_period_s: 0.01, attitude_period_s: 0.004 }
    }
}

/// When a run ends early (docs/MODEL.md, "Run outcome").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EndSpec {
    /// Tilt (angle between body z and world z) that ends the run \[deg\].
    pub max_tilt_deg: f64,
    /// Lowest allowed multirotor CoM height \[m\]; below it the run ends as a floor crash.
    pub min_altitude_m: f64,
    /// How long the thrust may stay saturated before the run ends \[s\]: the controller's collective
    /// thrust command clamped to its range, or the rotor allocation delivering another collective
    /// (air-mode shift, rotors at their limits). A torque scaled down at the commanded collective
    /// does not count.
    pub max_thrust_saturated_s: f64,
    /// Whether losing contact while pushing ends the run.
    pub lost_contact_fails: bool,
    /// How long contact may be lost after first contact before the run ends (if it fails) \[s\].
    pub max_lost_contact_s: f64,
    /// After first contact, a heading error (vehicle yaw against the yaw reference) beyond this ends
    /// the run as `heading_lost` \[deg\]: the vehicle no longer faces the structure.
    pub max_heading_error_deg: f64,
    /// After first contact, the pad farther than this from the structure's face plane (either side)
    /// or from the end-effector reference ends the run as `left_surface` \[m\].
    pub max_pad_distance_m: f64,
}

impl Default for EndSpec {
    fn default() -> Self {
        Self {
            max_tilt_deg: 70.0,
            min_altitude_m: 0.1,
            max_thrust_saturated_s: 1.0,
            lost_contact_fails: true,
            max_lost_contact_s: 2.0,
            max_heading_error_deg: 45.0,
            max_pad_distance_m: 0.5,
        }
    }
}

/// The scenario's `[task]`: push the structure (a box, `kind = "box"`) to a goal pose
/// (`uam_control::planar_reference`). Absent: the paper's push (Algorithm 1 on the default face).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Goal position of the box's centre on the floor, `[x, y]` in W \[m\].
    pub goal_m: [f64; 2],
    /// Goal yaw of the box's x axis \[deg\]; absent: any yaw.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_yaw_deg: Option<f64>,
    /// The summary counts the goal reached within this distance \[m\].
    #[serde(default = "default_goal_tolerance_m")]
    pub tolerance_m: f64,
    /// ... and within this yaw (with a goal yaw) \[deg\].
    #[serde(default = "default_goal_yaw_tolerance_deg")]
    pub yaw_tolerance_deg: f64,
}

fn default_goal_tolerance_m() -> f64 {
    0.10
}

fn default_goal_yaw_tolerance_deg() -> f64 {
    10.0
}

/// The file as written (before validation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name used in outputs (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Robot file, relative to the scenario file.
    pub robot: PathBuf,
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Seed of every noise stream of the run.
    pub seed: u64,
    /// Controller variant.
    #[serde(default)]
    pub controller: ControllerName,
    /// Initial hover pose.
    pub initial: InitialSpec,
    /// The structure.
    pub structure: StructureSpec,
    /// Loop periods.
    #[serde(default)]
    pub timing: TimingSpec,
    /// Early-end conditions.
    #[serde(default)]
    pub end: EndSpec,
    /// Overrides of the controller's configuration (fields of `uam_control::ControllerConfig`).
    #[serde(default)]
    pub controller_config: Option<toml::Table>,
    /// Overrides of the sensor parameters (fields of the simulator's sensor parameters).
    #[serde(default)]
    pub sensors: Option<toml::Table>,
    /// Overrides of the pad-on-face contact law (fields of `uam_sim::contact::ContactParams`:
    /// `stiffness_n_per_m`, `damping_n_s_per_m`, `friction_mu`, `v_eps_m_s`). Absent: the shared
    /// calibration.
    #[serde(default)]
    pub contact: Option<toml::Table>,
    /// A goal pose for the structure (a box only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskSpec>,
}

/// A validated scenario: read-only parameters of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it was read from (or a label for built-in scenarios).
    pub file: PathBuf,
    /// Name used in outputs.
    pub name: String,
    /// Robot file, resolved against the scenario's folder.
    pub robot_path: PathBuf,
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Seed of every noise stream.
    pub seed: u64,
    /// Controller variant (with a [`Scenario::custom_controller`], the variant whose parameters
    /// the setup carries).
    pub controller: ControllerName,
    /// A user's own controller flown instead of the variant (set by name through a
    /// [`crate::registry::ControllerRegistry`]; never read from a file).
    pub custom_controller: Option<crate::registry::CustomController>,
    /// Initial multirotor CoM in W \[m\].
    pub p_WB0_m: [f64; 3],
    /// Initial yaw \[rad\].
    pub yaw0_rad: f64,
    /// The structure.
    pub structure: StructureSpec,
    /// Loop periods.
    pub timing: TimingSpec,
    /// Early-end conditions.
    pub end: EndSpec,
    /// Controller configuration overrides (validated when the controller is built), without the
    /// `file` key (its file is in `controller_files`).
    pub controller_config: toml::Table,
    /// Controller-gains files ([`crate::controller_file`]): the one for the run's variant, if any,
    /// goes under `controller_config` ([`Scenario::controller_overrides`]).
    pub controller_files: Vec<ControllerFile>,
    /// Sensor parameter overrides (validated when the sensors are built).
    pub sensors: toml::Table,
    /// Contact-law overrides (validated here).
    pub contact: toml::Table,
    /// A goal pose for the structure (a box only), validated.
    pub task: Option<TaskSpec>,
}

impl Scenario {
    /// The overrides of the shared calibration a run of this scenario's controller gets: the
    /// controller file for that variant (if any), overlaid by the scenario's own
    /// `[controller_config]` keys.
    pub fn controller_overrides(&self) -> toml::Table {
        let mut t = self
            .controller_files
            .iter()
            .find(|f| f.controller == self.controller)
            .map(|f| f.gains.clone())
            .unwrap_or_default();
        merge_table(&mut t, &self.controller_config);
        t
    }

    /// Adds a controller file, replacing one for the same variant.
    pub fn set_controller_file(&mut self, file: ControllerFile) {
        self.controller_files.retain(|f| f.controller != file.controller);
        self.controller_files.push(file);
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario, LoadError> {
        let src = LoadError::read_toml_text(path)?;
        Self::from_str_at(&src, path)
    }

    /// Parses and validates scenario text as if read from `path` (used for errors and to resolve the
    /// robot path).
    pub fn from_str_at(src: &str, path: &Path) -> Result<Scenario, LoadError> {
        let file: ScenarioFile = toml::from_str(src)
            .map_err(|e| LoadError::one(path, field_error_from_toml(src, &e)))?;
        Self::validate(file, path)
    }

    /// Validates a parsed file; collects every problem.
    pub fn validate(f: ScenarioFile, path: &Path) -> Result<Scenario, LoadError> {
        let mut errs = Vec::new();
        let mut positive = |field: &str, v: f64, max: f64, unit: &str| {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                errs.push(FieldError::new(
                    field,
                    format!("got {v}"),
                    format!("a number in (0, {max}] {unit}"),
                ));
            }
        };
        positive("duration_s", f.duration_s, 3600.0, "s");
        positive("timing.physics_dt_s", f.timing.physics_dt_s, 0.01, "s");
        positive("timing.position_period_s", f.timing.position_period_s, 0.1, "s");
        positive("timing.attitude_period_s", f.timing.attitude_period_s, 0.1, "s");
        positive("end.max_tilt_deg", f.end.max_tilt_deg, 180.0, "deg");
        positive("end.max_thrust_saturated_s", f.end.max_thrust_saturated_s, 3600.0, "s");
        positive("end.max_lost_contact_s", f.end.max_lost_contact_s, 3600.0, "s");
        positive("end.max_heading_error_deg", f.end.max_heading_error_deg, 180.0, "deg");
        positive("end.max_pad_distance_m", f.end.max_pad_distance_m, 100.0, "m");
        if let Some(t) = &f.task {
            positive("task.tolerance_m", t.tolerance_m, 100.0, "m");
            positive("task.yaw_tolerance_deg", t.yaw_tolerance_deg, 180.0, "deg");
        }
        if let Some(t) = &f.task {
            for (i, g) in t.goal_m.iter().enumerate() {
                if !(g.is_finite() && g.abs() <= 1.0e3) {
                    errs.push(FieldError::new(
                        format!("task.goal_m[{i}]"),
                        format!("got {g}"),
                        "a number in [-1000, 1000] m",
                    ));
                }
            }
            if let Some(y) = t.goal_yaw_deg.filter(|y| !(y.is_finite() && y.abs() <= 360.0)) {
                errs.push(FieldError::new(
                    "task.goal_yaw_deg",
                    format!("got {y}"),
                    "a number in [-360, 360] deg",
                ));
            }
            if f.structure.kind() != "box" {
                errs.push(FieldError::new(
                    "task",
                    format!("a goal pose for a {}", f.structure.kind()),
                    "a [task] only with structure.kind = \"box\"",
                ));
            }
        }
        errs.extend(f.structure.check_values().iter().map(crate::runner::structure_error));
        // Below a microsecond a run of any length is hundreds of millions of steps: a typo, not a
        // reference run (the finest reference the docs use is 1/16 ms).
        if f.timing.physics_dt_s > 0.0 && f.timing.physics_dt_s < MIN_PHYSICS_DT_S {
            errs.push(FieldError::new(
                "timing.physics_dt_s",
                format!("got {}", f.timing.physics_dt_s),
                format!("a number in [{MIN_PHYSICS_DT_S}, 0.01] s"),
            ));
        }
        let dt = f.timing.physics_dt_s;
        for (field, p) in [
            ("timing.position_period_s", f.timing.position_period_s),
            ("timing.attitude_period_s", f.timing.attitude_period_s),
        ] {
            if dt > 0.0 && p > 0.0 && period_steps(p, dt).is_none() {
                errs.push(FieldError::new(
                    field,
                    format!("{p} s is not a whole multiple of timing.physics_dt_s = {dt} s"),
                    "a whole multiple of the physics step",
                ));
            }
        }
        let finite3 = f.initial.position_m.iter().all(|v| v.is_finite());
        if !finite3 || f.initial.position_m[2] <= f.end.min_altitude_m {
            errs.push(FieldError::new(
                "initial.position_m",
                format!("got {:?}", f.initial.position_m),
                format!(
                    "finite [x, y, z] m with z above end.min_altitude_m = {}",
                    f.end.min_altitude_m
                ),
            ));
        }
        if !f.initial.yaw_deg.is_finite() || f.initial.yaw_deg.abs() > 180.0 {
            errs.push(FieldError::new(
                "initial.yaw_deg",
                format!("got {}", f.initial.yaw_deg),
                "[-180, 180] deg",
            ));
        }
        if let Some(e) = f.structure.check_geometry() {
            errs.push(crate::runner::structure_error(&e));
        }
        // (A field the checks above already reported is not reported twice.)
        if let Err(e) = crate::runner::structure_params_checked(&f.structure)
            && !errs.iter().any(|x| x.field == e.field)
        {
            errs.push(e);
        }
        if let Err(e) =
            crate::runner::contact_params(f.contact.as_ref().unwrap_or(&toml::Table::new()))
        {
            errs.push(e);
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let robot_path = base.join(&f.robot);
        if !robot_path.is_file() {
            errs.push(FieldError::new(
                "robot",
                format!("robot file {} not found", robot_path.display()),
                "a path to a robot TOML or URDF file, relative to the scenario file",
            ));
        }
        if let Some(n) = &f.name
            && (n.is_empty()
                || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'))
        {
            errs.push(FieldError::new(
                "name",
                format!("got \"{n}\""),
                "letters, digits, '-' and '_'",
            ));
        }
        let mut controller_config = f.controller_config.clone().unwrap_or_default();
        let mut controller_files = Vec::new();
        if let Some(v) = controller_config.remove("file") {
            match crate::controller_file::named_by_scenario(&v, path, f.controller) {
                Ok(cf) => controller_files.push(cf),
                Err(e) => errs.push(e),
            }
        }
        let sensors = match expand_mocap(f.sensors.clone().unwrap_or_default()) {
            Ok(t) => t,
            Err(e) => {
                errs.push(e);
                toml::Table::new()
            }
        };
        if !errs.is_empty() {
            return Err(LoadError { file: path.to_path_buf(), errors: errs });
        }
        let name = f.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into())
        });
        Ok(Scenario {
            file: path.to_path_buf(),
            name,
            robot_path,
            duration_s: f.duration_s,
            seed: f.seed,
            controller: f.controller,
            custom_controller: None,
            p_WB0_m: f.initial.position_m,
            yaw0_rad: f.initial.yaw_deg.to_radians(),
            structure: f.structure,
            timing: f.timing,
            end: f.end,
            controller_config,
            controller_files,
            sensors,
            contact: f.contact.unwrap_or_default(),
            task: f.task,
        })
    }
}

/// `[sensors.mocap]`: settings of both motion-capture streams at once, the vehicle's
/// (`[sensors.mocap_vehicle]`) and the structure's (`[sensors.mocap_structure]`), as a sweep's
/// `sensors.mocap.X` path sets both. A key the specific table also sets keeps the specific value.
/// Returns the table with `mocap` folded into the two.
pub fn expand_mocap(mut sensors: toml::Table) -> Result<toml::Table, FieldError> {
    // The sections of `uam_sim::sensors::SensorParams`, and `mocap` for both streams (named here
    // so an unknown section's error lists `mocap` too).
    const SECTIONS: [&str; 5] = ["mocap", "mocap_vehicle", "mocap_structure", "gyro", "encoder"];
    if let Some(k) = sensors.keys().find(|k| !SECTIONS.contains(&k.as_str())) {
        return Err(FieldError::new(
            format!("sensors.{k}"),
            format!("unknown field \"{k}\""),
            format!("one of {}", SECTIONS.join(", ")),
        ));
    }
    let Some(both) = sensors.remove("mocap") else { return Ok(sensors) };
    let toml::Value::Table(both) = both else {
        return Err(FieldError::new(
            "sensors.mocap",
            format!("got {}", both.type_str()),
            "a table of motion-capture settings for the vehicle and the structure (rate_hz, \
             latency_s, position_noise_m, attitude_noise_rad)",
        ));
    };
    for stream in ["mocap_vehicle", "mocap_structure"] {
        let entry = sensors
            .entry(stream.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(specific) = entry else {
            return Err(FieldError::new(
                format!("sensors.{stream}"),
                format!("got {}", entry.type_str()),
                "a table of motion-capture settings",
            ));
        };
        for (k, v) in &both {
            specific.entry(k.clone()).or_insert_with(|| v.clone());
        }
    }
    Ok(sensors)
}

/// The finest physics step a scenario may ask for \[s\] (1 us).
pub const MIN_PHYSICS_DT_S: f64 = 1e-6;

/// `period / dt` as a whole number of steps, if it is one (to 1e-9 relative).
pub fn period_steps(period_s: f64, dt_s: f64) -> Option<u64> {
    let r = period_s / dt_s;
    let n = r.round();
    (n >= 1.0 && (r - n).abs() <= 1e-9 * r.max(1.0)).then_some(n as u64)
}

/// Deep-merges `overrides` onto the serialized `defaults` and deserializes the result, so a file may
/// set any subset of a parameter struct's fields. Errors name `section.field`.
pub fn merge_overrides<T>(
    defaults: &T,
    overrides: &toml::Table,
    section: &str,
) -> Result<T, FieldError>
where
    T: Serialize + serde::de::DeserializeOwned,
{
    let mut base = toml::Table::try_from(defaults)
        .map_err(|e| FieldError::new(section, format!("cannot serialize defaults: {e}"), ""))?;
    merge_table(&mut base, overrides);
    let text = toml::to_string(&base).map_err(|e| FieldError::new(section, format!("{e}"), ""))?;
    section_from_text(&text, section)
}

/// Deserializes generated TOML text (a merged or re-serialized table, not a user's file) as the
/// contents of `section`; errors name `section.field`.
pub(crate) fn section_from_text<T: serde::de::DeserializeOwned>(
    text: &str,
    section: &str,
) -> Result<T, FieldError> {
    toml::from_str::<T>(text).map_err(|e| generated_text_error(text, &e, section))
}

/// A parser's error on generated TOML text (a merged or re-serialized table) as a field error of
/// `section`: the field named by the error's line in `text`, without that line number.
pub(crate) fn generated_text_error(text: &str, e: &toml::de::Error, section: &str) -> FieldError {
    let mut fe = field_error_from_toml(text, e);
    // Line numbers refer to the generated text, not the user's file: drop them.
    if let Some(i) = fe.problem.find(" (line ") {
        fe.problem.truncate(i);
    }
    fe.field =
        if fe.field == "(file)" { section.to_string() } else { format!("{section}.{}", fe.field) };
    fe
}

fn merge_table(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_table(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot_dir() -> tempdir::Dir {
        tempdir::Dir::new()
    }

    /// A minimal scratch directory (no extra crates).
    mod tempdir {
        use std::path::PathBuf;
        pub struct Dir(pub PathBuf);
        impl Dir {
            pub fn new() -> Self {
                use std::sync::atomic::{AtomicU32, Ordering};
                static N: AtomicU32 = AtomicU32::new(0);
                let p = std::env::temp_dir().join(format!(
                    "uam-run-scn-{}-{}",
                    std::process::id(),
                    N.fetch_add(1, Ordering::Relaxed)
                ));
                std::fs::create_dir_all(&p).unwrap();
                std::fs::write(p.join("robot.toml"), "# robot\n").unwrap();
                Dir(p)
            }
        }
        impl Drop for Dir {
            fn drop(&mut self) {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    const GOOD: &str = r#"
robot = "robot.toml"
duration_s = 10.0
seed = 3
controller = "dob-f"
[initial]
position_m = [-0.8, 0.0, 1.0]
[structure]
kind = "cart"
mass_kg = 42.0
position_m = [0.4, 0.0]
"#;

    fn load(src: &str) -> Result<Scenario, LoadError> {
        let d = robot_dir();
        Scenario::from_str_at(src, &d.0.join("cart.toml"))
    }

    /// `[sensors.mocap]` sets both streams (the name a sweep's `sensors.mocap.X` uses); a value of
    /// the specific table wins; a non-table is an error naming `sensors.mocap`.
    #[test]
    fn sensors_mocap_sets_both_streams() {
        let src = format!(
            "{GOOD}[sensors.mocap]\nlatency_s = 0.06\nrate_hz = 120.0\n\
             [sensors.mocap_structure]\nrate_hz = 50.0\n"
        );
        let s = load(&src).unwrap();
        let get = |stream: &str, k: &str| s.sensors[stream][k].as_float();
        assert_eq!(get("mocap_vehicle", "latency_s"), Some(0.06));
        assert_eq!(get("mocap_structure", "latency_s"), Some(0.06));
        assert_eq!(get("mocap_vehicle", "rate_hz"), Some(120.0));
        assert_eq!(get("mocap_structure", "rate_hz"), Some(50.0));
        assert!(!s.sensors.contains_key("mocap"));
        let e = load(&format!("{GOOD}[sensors]\nmocap = 3\n")).unwrap_err().to_string();
        assert!(e.contains("sensors.mocap: got integer"), "{e}");
        let e = load(&format!("{GOOD}[sensors.mocapp]\nrate_hz = 3.0\n")).unwrap_err().to_string();
        assert!(e.contains("sensors.mocapp: unknown field") && e.contains("one of mocap,"), "{e}");
    }

    #[test]
    fn good_file_parses_with_defaults() {
        let s = load(GOOD).unwrap();
        assert_eq!(s.name, "cart");
        assert_eq!(s.controller, ControllerName::DobF);
        assert_eq!(s.timing, TimingSpec::default());
        assert!(
            matches!(s.structure, StructureSpec::Cart(CartSpec { mass_kg, .. }) if mass_kg == 42.0)
        );
    }

    /// Table-driven: each bad file names the field and what is allowed.
    #[test]
    fn bad_files_name_field_and_allowed() {
        let cases: &[(&str, &str, &str, &str)] = &[
            ("mass_kg = 42.0", "mass_kg = -1.0", "structure.mass_kg", "(0, 1000]"),
            ("kind = \"cart\"", "kind = \"boat\"", "structure.kind", "wall, cart, door"),
            ("controller = \"dob-f\"", "controller = \"lqr\"", "controller", CONTROLLER_NAMES),
            (
                "robot = \"robot.toml\"",
                "robot = \"nope.toml\"",
                "robot",
                "relative to the scenario",
            ),
            ("seed = 3", "seed = 3\ncolour = 1", "colour", "name"),
            ("duration_s = 10.0", "duration_s = \"long\"", "duration_s", ""),
            (
                "position_m = [-0.8, 0.0, 1.0]",
                "position_m = [-0.8, 0.0, -1.0]",
                "initial.position_m",
                "above",
            ),
            ("[0.4, 0.0]", "[0.4, 0.0]\nwheels = 4", "structure.wheels", "mass_kg"),
            (
                "[0.4, 0.0]",
                "[0.4, 0.0]\n[timing]\nposition_period_s = 0.0105",
                "timing.position_period_s",
                "multiple",
            ),
        ];
        for (from, to, field, allowed) in cases {
            let src = GOOD.replace(from, to);
            let e = load(&src).expect_err(to);
            let hit = e.errors.iter().find(|fe| fe.field == *field);
            let hit = hit.unwrap_or_else(|| panic!("{to}: expected field {field}, got {e}"));
            let text = format!("{} {}", hit.problem, hit.allowed);
            assert!(text.contains(allowed), "{to}: {hit} lacks {allowed}");
            assert!(e.to_string().contains("cart.toml"), "{e}");
        }
    }

    #[test]
    fn all_problems_are_reported_at_once() {
        let src = GOOD
            .replace("mass_kg = 42.0", "mass_kg = 0.0")
            .replace("duration_s = 10.0", "duration_s = -1.0");
        let e = load(&src).unwrap_err();
        assert_eq!(e.errors.len(), 2, "{e}");
    }

    #[test]
    fn period_steps_accepts_whole_multiples_only() {
        assert_eq!(period_steps(0.01, 0.001), Some(10));
        assert_eq!(period_steps(0.004, 0.001), Some(4));
        assert_eq!(period_steps(0.0045, 0.001), None);
        assert_eq!(period_steps(0.0005, 0.001), None);
    }

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct P {
        a: f64,
        inner: Q,
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Q {
        b: f64,
        c: f64,
    }

    #[test]
    fn merge_overrides_sets_a_subset_and_names_bad_fields() {
        let d = P { a: 1.0, inner: Q { b: 2.0, c: 3.0 } };
        let o: toml::Table = toml::from_str("[inner]\nc = 5.0").unwrap();
        assert_eq!(
            merge_overrides(&d, &o, "sec").unwrap(),
            P { a: 1.0, inner: Q { b: 2.0, c: 5.0 } }
        );
        let bad: toml::Table = toml::from_str("[inner]\nz = 5.0").unwrap();
        let e = merge_overrides(&d, &bad, "sec").unwrap_err();
        assert_eq!(e.field, "sec.inner.z", "{e}");
    }

    /// A scenario can describe its own structure: `[structure.physics]` sets friction, size, mass
    /// distribution, hinge friction and closer; `[contact]` the contact law; each is applied, and
    /// each bad value is an error naming its field.
    #[test]
    fn structure_physics_and_contact_are_settable_and_validated() {
        let door = GOOD.replace(
            "kind = \"cart\"\nmass_kg = 42.0\nposition_m = [0.4, 0.0]",
            "kind = \"door\"\nlever_arm_m = 0.95\nhinge_m = [0.4, 0.95]",
        );
        let locked = format!(
            "{door}[structure.physics]\nhinge_friction_n_m = 1000.0\nhinge_breakaway_ratio = 3.0\n\
             closer_stiffness_n_m_per_rad = 5.0\nwidth_m = 1.0\nmass_kg = 9.0\ninertia_kg_m2 = 3.0\n\
             [contact]\nstiffness_n_per_m = 8000.0\n"
        );
        let s = load(&locked).unwrap();
        let p = crate::runner::structure_params(&s.structure);
        let uam_sim::structures::StructureParams::Door(d) = p else { panic!() };
        assert_eq!(d.hinge_breakaway_n_m(), 3000.0, "a locked door");
        assert_eq!((d.closer_stiffness_n_m_per_rad, d.width_m, d.mass_kg), (5.0, 1.0, 9.0));
        assert_eq!((d.lever_arm_m, d.hinge_m), (0.95, [0.4, 0.95]), "geometry from [structure]");
        assert_eq!(crate::runner::contact_params(&s.contact).unwrap().stiffness_n_per_m, 8000.0);
        let cart = format!(
            "{GOOD}[structure.physics]\nmu_static = 0.2\nmu_rolling = 0.1\nlength_m = 1.5\n"
        );
        let uam_sim::structures::StructureParams::Cart(c) =
            crate::runner::structure_params(&load(&cart).unwrap().structure)
        else {
            panic!()
        };
        assert_eq!((c.mu_static, c.mu_rolling, c.length_m, c.mass_kg), (0.2, 0.1, 1.5, 42.0));

        let cases: &[(&str, &str, &str)] = &[
            ("[structure.physics]\nmu_statik = 0.1\n", "structure.physics.mu_statik", "mu_static"),
            ("[structure.physics]\nmu_static = 2.0\n", "structure.physics.mu_static", "[0, 1]"),
            ("[structure.physics]\nmu_static = nan\n", "structure.physics.mu_static", "finite"),
            ("[structure.physics]\nmu_rolling = inf\n", "structure.physics.mu_rolling", "finite"),
            ("[structure.physics]\nlength_m = \"long\"\n", "structure.physics.length_m", ""),
            (
                "[structure.physics]\nmass_kg = 5.0\n",
                "structure.physics.mass_kg",
                "structure.mass_kg",
            ),
            ("[contact]\nstiffness_n_per_m = -1.0\n", "contact.stiffness_n_per_m", ""),
            ("[contact]\nstifness = 1.0\n", "contact.stifness", "stiffness_n_per_m"),
            ("[contact]\nfriction_mu = nan\n", "contact.friction_mu", "finite"),
        ];
        for (extra, field, allowed) in cases {
            let e = load(&format!("{GOOD}{extra}")).expect_err(extra);
            let hit = e.errors.iter().find(|fe| fe.field == *field);
            let hit = hit.unwrap_or_else(|| panic!("{extra}: expected field {field}, got {e}"));
            assert!(format!("{} {}", hit.problem, hit.allowed).contains(allowed), "{extra}: {hit}");
        }
        let door_bad = format!("{door}[structure.physics]\nhinge_breakaway_ratio = 0.5\n");
        let e = load(&door_bad).unwrap_err();
        assert_eq!(e.errors[0].field, "structure.physics.hinge_breakaway_ratio", "{e}");
    }
}
