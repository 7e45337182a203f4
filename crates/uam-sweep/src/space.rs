//! The parameter space of a sweep: the scenario's tree, its robot's tree, and the simulator's
//! structure calibration, so any parameter can be named by its path.
//!
//! Paths:
//! - `robot.X`: field `X` of the robot file (TOML robots). It changes the TRUE robot only: the
//!   controller's nominal model stays the one built from the file, which is how the nominal-model
//!   errors of docs/EXPERIMENTS.md (mass, inertia, centre of mass) are swept.
//! - `plant.structure.X`: a calibration constant of the simulated structure that scenarios cannot
//!   set (cart `mu_static`, `mu_rolling`, `viscous_n_s_per_m`; door `hinge_friction_n_m`, `hinge_breakaway_ratio`,
//!   `hinge_viscous_n_m_s_per_rad`, `closer_stiffness_n_m_per_rad`, `mass_kg`), for friction
//!   uncertainty.
//! - `controller.X`: short for `controller_config.X` (the scenario's `controller` key is the variant).
//! - `sensors.mocap.X`: both `sensors.mocap_vehicle.X` and `sensors.mocap_structure.X`.
//! - anything else: a field of the scenario file, e.g. `structure.mass_kg`,
//!   `timing.position_period_s`, `sensors.gyro.noise_rad_s`, `controller_config.dob.eps_u_s`
//!   (sections the file leaves out are filled with their defaults first).

use super::path;
use super::spec::Target;
use std::path::{Path, PathBuf};
use toml::Value;
use uam_run::ControllerChoice;
use uam_run::error::{FieldError, LoadError};
use uam_run::runner::{self, Setup};
use uam_run::scenario::{ControllerName, Scenario};
use uam_sim::sensors::{MocapParams, SensorParams};
use uam_sim::structures::StructureParams;

/// A scenario ready to run, with the sweep's changes to the true robot and the plant.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The true robot's file text after the sweep's changes (`None`: the file as it is).
    pub robot_toml: Option<String>,
    /// Structure calibration changes: `(name, value)` in the order applied.
    pub plant_structure: Vec<(String, f64)>,
}

/// The trees a sweep edits.
#[derive(Debug, Clone)]
pub struct ParamSpace {
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The scenario file, parsed.
    pub scenario: Value,
    /// The robot file, parsed (`None` for a URDF robot).
    pub robot: Option<Value>,
    /// Defaults of sections the scenario may omit, as a tree shaped like the scenario.
    pub defaults: Value,
    /// The structure calibration of the base scenario, as a table.
    pub plant_structure: Value,
    /// The defaults overlaid by the scenario: every path a scenario parameter may take.
    view: Value,
    /// Controller-gains files for the runs of their variants (`uam sweep --controller-file`),
    /// replacing a file the scenario names for the same variant.
    pub controller_files: Vec<uam_run::ControllerFile>,
}

/// `over` deep-merged onto `base`.
fn overlay(base: &Value, over: &Value) -> Value {
    match (base, over) {
        (Value::Table(b), Value::Table(o)) => {
            let mut t = b.clone();
            for (k, v) in o {
                let merged = match t.get(k) {
                    Some(bv) => overlay(bv, v),
                    None => v.clone(),
                };
                t.insert(k.clone(), merged);
            }
            Value::Table(t)
        }
        _ => over.clone(),
    }
}

fn mocap_table(m: &MocapParams) -> Value {
    let mut t = toml::Table::new();
    t.insert("rate_hz".into(), Value::Float(m.rate_hz));
    t.insert("latency_s".into(), Value::Float(m.latency_s));
    t.insert("position_noise_m".into(), Value::Float(m.position_noise_m));
    t.insert("attitude_noise_rad".into(), Value::Float(m.attitude_noise_rad));
    Value::Table(t)
}

/// The sensors' defaults as a `[sensors]` tree (the simulator's parameters are not serializable).
fn sensor_defaults() -> Value {
    let s = SensorParams::default();
    let mut t = toml::Table::new();
    t.insert("mocap_vehicle".into(), mocap_table(&s.mocap_vehicle));
    t.insert("mocap_structure".into(), mocap_table(&s.mocap_structure));
    let mut g = toml::Table::new();
    g.insert("rate_hz".into(), Value::Float(s.gyro.rate_hz));
    g.insert("noise_rad_s".into(), Value::Float(s.gyro.noise_rad_s));
    g.insert(
        "bias_rad_s".into(),
        Value::Array(s.gyro.bias_rad_s.iter().map(|b| Value::Float(*b)).collect()),
    );
    t.insert("gyro".into(), Value::Table(g));
    let mut e = toml::Table::new();
    e.insert("resolution_rad".into(), Value::Float(s.encoder.resolution_rad));
    e.insert("noise_rad".into(), Value::Float(s.encoder.noise_rad));
    t.insert("encoder".into(), Value::Table(e));
    Value::Table(t)
}

fn defaults() -> Value {
    let mut t = toml::Table::new();
    if let Ok(mut c) = toml::Table::try_from(uam_control::ControllerConfig::default()) {
        // Set by the runner from [timing] and [structure], not from the configuration.
        c.remove("position_period_s");
        c.remove("attitude_period_s");
        if let Some(Value::Table(r)) = c.get_mut("reference") {
            r.remove("structure");
        }
        t.insert("controller_config".into(), Value::Table(c));
    }
    for (k, v) in [
        ("timing", toml::Table::try_from(uam_run::scenario::TimingSpec::default())),
        ("end", toml::Table::try_from(uam_run::scenario::EndSpec::default())),
    ] {
        if let Ok(v) = v {
            t.insert(k.into(), Value::Table(v));
        }
    }
    let mut initial = toml::Table::new();
    initial.insert("yaw_deg".into(), Value::Float(0.0));
    t.insert("initial".into(), Value::Table(initial));
    t.insert("sensors".into(), sensor_defaults());
    Value::Table(t)
}

fn knob_table(s: &StructureParams) -> Value {
    let mut s = s.clone();
    let t: toml::Table =
        s.calibration_knobs().into_iter().map(|(k, v)| (k.to_string(), Value::Float(*v))).collect();
    let mut root = toml::Table::new();
    root.insert("structure".into(), Value::Table(t));
    Value::Table(root)
}

/// The controller name of a string, if it is one.
pub fn controller_named(s: &str) -> Option<ControllerName> {
    ControllerName::ALL.into_iter().find(|c| c.as_str() == s)
}

impl ParamSpace {
    /// Reads the scenario (validating it) and its robot.
    pub fn load(scenario_path: &Path) -> Result<ParamSpace, LoadError> {
        let base = Scenario::from_file(scenario_path)?;
        let read = |p: &Path| -> Result<Value, LoadError> {
            let text = LoadError::read_toml_text(p)?;
            toml::from_str(&text).map_err(|e| {
                LoadError::one(p, FieldError::new("(file)", e.message().to_string(), ""))
            })
        };
        let scenario = read(scenario_path)?;
        let robot = if base.robot_path.extension().is_some_and(|e| e == "toml") {
            Some(read(&base.robot_path)?)
        } else {
            None
        };
        let plant_structure = knob_table(&runner::structure_params(&base.structure));
        let defaults = defaults();
        let view = overlay(&defaults, &scenario);
        Ok(ParamSpace {
            scenario_path: scenario_path.to_path_buf(),
            scenario,
            robot,
            defaults,
            plant_structure,
            view,
            controller_files: Vec::new(),
        })
    }

    /// The scenario's own controller.
    pub fn base_controller(&self) -> ControllerName {
        self.scenario
            .get("controller")
            .and_then(Value::as_str)
            .and_then(controller_named)
            .unwrap_or_default()
    }

    /// The scenario's own controller, as a choice.
    pub fn base_choice(&self) -> ControllerChoice {
        ControllerChoice::Builtin(self.base_controller())
    }

    /// Top-level names valid besides the scenario's own keys (for "nearest keys").
    fn extra_names(&self) -> Vec<String> {
        let mut v: Vec<String> = match &self.robot {
            Some(Value::Table(t)) => t.keys().map(|k| format!("robot.{k}")).collect(),
            _ => Vec::new(),
        };
        if let Value::Table(t) = &self.defaults {
            v.extend(t.keys().cloned());
        }
        v.push("plant.structure".into());
        v
    }

    /// Applies `value` at every path of `target`.
    fn apply_to(
        &self,
        scenario: &mut Value,
        robot: &mut Option<Value>,
        plant: &mut Value,
        target: &Target,
        value: &Value,
        field: &str,
    ) -> Result<(), FieldError> {
        let prefixed = |e: FieldError, pre: &str, p: &str| FieldError {
            problem: format!("\"{p}\" names no parameter"),
            allowed: e
                .allowed
                .replace("keys: ", &format!("keys: {pre}"))
                .replace(", ", &format!(", {pre}")),
            ..e
        };
        for p in &target.paths {
            if let Some(rest) = p.strip_prefix("robot.") {
                let Some(r) = robot.as_mut() else {
                    return Err(FieldError::new(
                        field,
                        format!("\"{p}\": the scenario's robot is a URDF"),
                        "robot.* paths need a TOML robot file",
                    ));
                };
                path::get(r, rest, field, &[]).map_err(|e| prefixed(e, "robot.", p))?;
                path::apply(r, rest, target.mode, value, field)?;
            } else if let Some(rest) = p.strip_prefix("plant.") {
                path::get(plant, rest, field, &[]).map_err(|e| prefixed(e, "plant.", p))?;
                path::apply(plant, rest, target.mode, value, field)?;
            } else {
                let canon = match p.strip_prefix("controller.") {
                    Some(rest) => vec![format!("controller_config.{rest}")],
                    None => match p.strip_prefix("sensors.mocap.") {
                        Some(rest) => vec![
                            format!("sensors.mocap_vehicle.{rest}"),
                            format!("sensors.mocap_structure.{rest}"),
                        ],
                        None => vec![p.clone()],
                    },
                };
                for c in canon {
                    if c == "controller" || c == "seed" {
                        return Err(FieldError::new(
                            field,
                            format!("\"{p}\" is set by the sweep itself"),
                            "the sweep's `controllers` list and `seed`",
                        ));
                    }
                    path::get(&self.view, &c, field, &self.extra_names())?;
                    path::fill_from_defaults(scenario, &self.defaults, &c);
                    path::apply(scenario, &c, target.mode, value, field)?;
                }
            }
        }
        Ok(())
    }

    /// Builds the scenario of one run: the assignments applied in order, then the controller and
    /// seed. Checks the scenario, the robot and the structure parameters; errors name `field`.
    pub fn prepare(
        &self,
        assignments: &[(Target, Value)],
        controller: &ControllerChoice,
        seed: u64,
        field: &str,
    ) -> Result<Prepared, FieldError> {
        let mut scenario = self.scenario.clone();
        let mut robot = self.robot.clone();
        let mut plant = self.plant_structure.clone();
        for (t, v) in assignments {
            self.apply_to(&mut scenario, &mut robot, &mut plant, t, v, field)?;
        }
        if let Value::Table(t) = &mut scenario {
            // A registered controller keeps the scenario's variant (its setup's parameters).
            if let Some(v) = controller.builtin() {
                t.insert("controller".into(), Value::String(v.as_str().into()));
            }
            t.insert("seed".into(), Value::Integer(seed as i64));
        }
        let invalid = |what: &str, e: &dyn std::fmt::Display| {
            FieldError::new(field, format!("makes the {what} invalid: {e}"), "")
        };
        let text = toml::to_string(&scenario).map_err(|e| invalid("scenario", &e))?;
        let mut s = Scenario::from_str_at(&text, &self.scenario_path).map_err(|e| {
            let first = e
                .errors
                .first()
                .cloned()
                .unwrap_or_else(|| FieldError::new("(file)", "invalid", ""));
            FieldError { allowed: first.allowed.clone(), ..invalid("scenario", &first) }
        })?;
        for f in &self.controller_files {
            s.set_controller_file(f.clone());
        }
        controller.apply(&mut s);
        let robot_toml = match (&robot, &self.robot) {
            (Some(r), Some(orig)) if r != orig => {
                let text = toml::to_string(r).map_err(|e| invalid("robot", &e))?;
                uam_model::RobotParams::from_toml_str(&text).map_err(|e| invalid("robot", &e))?;
                Some(text)
            }
            _ => None,
        };
        let plant_structure = match plant.get("structure") {
            Some(Value::Table(t)) if plant != self.plant_structure => {
                t.iter().filter_map(|(k, v)| v.as_float().map(|x| (k.clone(), x))).collect()
            }
            _ => Vec::new(),
        };
        Ok(Prepared { scenario: s, robot_toml, plant_structure })
    }

    /// Checks that putting `value` at `target` leaves a scenario that the runner accepts.
    pub fn probe(&self, target: &Target, value: &Value, field: &str) -> Result<(), FieldError> {
        let p = self.prepare(&[(target.clone(), value.clone())], &self.base_choice(), 0, field)?;
        setup(&p).map(|_| ()).map_err(|e| {
            FieldError::new(field, format!("{} = {}: {e}", target.paths.join(", "), value), "")
        })
    }
}

/// The runner's setup of a prepared run: the scenario validated and built by the runner, then the
/// true robot and the structure calibration replaced by the sweep's (the controller keeps the
/// nominal model of the robot file).
pub fn setup(p: &Prepared) -> Result<Setup, String> {
    let mut setup = runner::prepare(&p.scenario).map_err(|e| e.to_string())?;
    if let Some(text) = &p.robot_toml {
        setup.robot =
            uam_model::RobotParams::from_toml_str(text).map_err(|e| format!("robot: {e}"))?;
        // The true robot of this draw must hover where the run starts (prepare checked the file's).
        runner::check_hover(&setup).map_err(|e| format!("robot: {e}"))?;
    }
    if !p.plant_structure.is_empty() {
        let mut knobs = setup.structure.calibration_knobs();
        for (k, v) in &p.plant_structure {
            if let Some((_, slot)) = knobs.iter_mut().find(|(n, _)| n == k) {
                **slot = *v;
            }
        }
        setup
            .structure
            .validate()
            .map_err(|e| format!("plant.structure.{}: got {} ({})", e.field, e.value, e.allowed))?;
    }
    Ok(setup)
}
