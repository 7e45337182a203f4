//! Controllers by name: the built-in variants ([`uam_control::Variant`]) and a user's own
//! controllers behind the [`FlightController`] boundary, registered under a name of their own.
//!
//! A user crate builds a [`ControllerRegistry`] (the built-ins plus its [`CustomController`]s) and
//! hands it to the CLI (`uam_cli::main_with`): every command that takes a controller name (`run`,
//! `compare`, `sweep`, `reproduce`, `fly`) then accepts the registered names too. A run of a
//! registered controller is set up exactly like a run of a built-in one (the scenario's sensors,
//! timing, structure, calibration; [`crate::runner::prepare`]); [`crate::runner::run_setup`] then
//! builds the user's controller from the [`Setup`] and flies it
//! ([`crate::runner::run_setup_with`]). The setup's `controller` parameters (nominal vehicle,
//! mixer, hover thrust) are those of the scenario's built-in variant; a custom controller may read
//! them or ignore them.

use crate::runner::Setup;
use crate::scenario::Scenario;
use std::sync::Arc;
use uam_control::{FlightController, Variant};

/// What builds a user's controller for one run (called once per run, on the run's thread).
pub type BuildController = dyn Fn(&Setup) -> Box<dyn FlightController> + Send + Sync;

/// A user's controller registered under a name ([`ControllerRegistry::with`]).
#[derive(Clone)]
pub struct CustomController {
    name: Arc<str>,
    build: Arc<BuildController>,
}

impl CustomController {
    /// A controller named `name` (its summaries' `controller`, its folder in `uam compare`), built
    /// for each run by `build`. The name should be what the built controller's
    /// [`FlightController::name`] returns.
    pub fn new(
        name: &str,
        build: impl Fn(&Setup) -> Box<dyn FlightController> + Send + Sync + 'static,
    ) -> Self {
        Self { name: name.into(), build: Arc::new(build) }
    }

    /// The registered name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Builds the controller for a prepared run.
    pub fn build(&self, setup: &Setup) -> Box<dyn FlightController> {
        (self.build)(setup)
    }
}

impl std::fmt::Debug for CustomController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CustomController").field("name", &self.name).finish_non_exhaustive()
    }
}

/// Two registered controllers are the same when their names are (a registry holds one per name).
impl PartialEq for CustomController {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// A controller picked by name: a built-in variant or a registered one.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerChoice {
    /// One of [`Variant::ALL`].
    Builtin(Variant),
    /// A user's controller.
    Custom(CustomController),
}

impl ControllerChoice {
    /// The name (`"dob"`, or the registered name).
    pub fn as_str(&self) -> &str {
        match self {
            ControllerChoice::Builtin(v) => v.as_str(),
            ControllerChoice::Custom(c) => c.name(),
        }
    }

    /// The built-in variant, if it is one.
    pub fn builtin(&self) -> Option<Variant> {
        match self {
            ControllerChoice::Builtin(v) => Some(*v),
            ControllerChoice::Custom(_) => None,
        }
    }

    /// Makes `scenario` fly this controller: a built-in variant replaces the scenario's
    /// `controller` (and drops a custom one); a custom controller is set beside it (the scenario's
    /// variant then only gives the setup's controller parameters).
    pub fn apply(&self, scenario: &mut Scenario) {
        match self {
            ControllerChoice::Builtin(v) => {
                scenario.controller = *v;
                scenario.custom_controller = None;
            }
            ControllerChoice::Custom(c) => scenario.custom_controller = Some(c.clone()),
        }
    }

    /// The controller `scenario` flies.
    pub fn of(scenario: &Scenario) -> Self {
        match &scenario.custom_controller {
            Some(c) => ControllerChoice::Custom(c.clone()),
            None => ControllerChoice::Builtin(scenario.controller),
        }
    }
}

impl std::fmt::Display for ControllerChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a controller could not be registered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegistryError {
    /// The name is a built-in variant's or was registered already.
    #[error("controller name \"{0}\" is taken (taken: {1})")]
    Taken(String, String),
    /// The name is empty, or has characters other than ASCII letters, digits, `-` and `_` (it
    /// names a folder in `uam compare` and a cell in CSV files).
    #[error("controller name \"{0}\" is not allowed (allowed: ASCII letters, digits, '-' and '_')")]
    BadName(String),
}

/// The controllers a command can fly by name: the built-in variants, then the registered ones in
/// the order they were added.
#[derive(Debug, Clone, Default)]
pub struct ControllerRegistry {
    custom: Vec<CustomController>,
}

impl ControllerRegistry {
    /// The built-in variants only (what `uam` flies).
    pub fn builtins() -> Self {
        Self::default()
    }

    /// Adds a user's controller; its name must be new and of ASCII letters, digits, `-` and `_`.
    pub fn with(mut self, c: CustomController) -> Result<Self, RegistryError> {
        let name = c.name();
        let ok = !name.is_empty()
            && name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_');
        if !ok {
            return Err(RegistryError::BadName(name.to_string()));
        }
        if self.lookup(name).is_some() {
            return Err(RegistryError::Taken(name.to_string(), self.names()));
        }
        self.custom.push(c);
        Ok(self)
    }

    /// The registered (non-built-in) controllers.
    pub fn custom(&self) -> &[CustomController] {
        &self.custom
    }

    /// The controller named `name`, if there is one.
    pub fn lookup(&self, name: &str) -> Option<ControllerChoice> {
        if let Some(v) = Variant::ALL.into_iter().find(|v| v.as_str() == name) {
            return Some(ControllerChoice::Builtin(v));
        }
        self.custom.iter().find(|c| c.name() == name).cloned().map(ControllerChoice::Custom)
    }

    /// Every name, comma-separated (built-ins first), for error messages and help.
    pub fn names(&self) -> String {
        let mut s = Variant::NAMES.to_string();
        for c in &self.custom {
            s.push_str(", ");
            s.push_str(c.name());
        }
        s
    }

    /// The controller named `name`; the error names `field`, the name and every allowed name.
    pub fn resolve(&self, name: &str, field: &str) -> Result<ControllerChoice, String> {
        self.lookup(name).ok_or_else(|| {
            format!("{field}: unknown controller \"{name}\" (allowed: {})", self.names())
        })
    }

    /// A comma-separated list of names (`pd,dob,plain-pd`), without repeats, in the given order;
    /// an unknown name or an empty list is an error naming `field`.
    pub fn resolve_list(&self, list: &str, field: &str) -> Result<Vec<ControllerChoice>, String> {
        let mut out: Vec<ControllerChoice> = Vec::new();
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let c = self.resolve(name, field)?;
            if !out.contains(&c) {
                out.push(c);
            }
        }
        if out.is_empty() {
            return Err(format!(
                "{field}: empty (allowed: a comma-separated list of {})",
                self.names()
            ));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_control::Controller;

    fn custom(name: &str) -> CustomController {
        CustomController::new(name, |setup: &Setup| {
            Box::new(Controller::new(setup.controller)) as Box<dyn FlightController>
        })
    }

    #[test]
    fn builtins_resolve_to_their_variants_and_custom_names_follow() {
        let r = ControllerRegistry::builtins().with(custom("mine")).unwrap();
        for v in Variant::ALL {
            assert_eq!(r.lookup(v.as_str()), Some(ControllerChoice::Builtin(v)));
        }
        assert_eq!(r.lookup("mine").map(|c| c.as_str().to_string()), Some("mine".into()));
        assert_eq!(r.names(), format!("{}, mine", Variant::NAMES));
        let e = r.resolve("lqr", "--controller").unwrap_err();
        assert_eq!(
            e,
            format!("--controller: unknown controller \"lqr\" (allowed: {}, mine)", Variant::NAMES)
        );
    }

    #[test]
    fn taken_and_malformed_names_are_refused() {
        let r = ControllerRegistry::builtins().with(custom("mine")).unwrap();
        assert!(matches!(r.clone().with(custom("mine")), Err(RegistryError::Taken(..))));
        assert!(matches!(r.clone().with(custom("dob")), Err(RegistryError::Taken(..))));
        for bad in ["", "a b", "x/y", "a,b", "ü"] {
            assert!(matches!(r.clone().with(custom(bad)), Err(RegistryError::BadName(_))), "{bad}");
        }
    }

    #[test]
    fn lists_keep_order_drop_repeats_and_name_the_field() {
        let r = ControllerRegistry::builtins().with(custom("mine")).unwrap();
        let l = r.resolve_list("mine, pd,mine,dob", "--controllers").unwrap();
        let names: Vec<&str> = l.iter().map(ControllerChoice::as_str).collect();
        assert_eq!(names, ["mine", "pd", "dob"]);
        assert!(
            r.resolve_list(" , ", "--controllers").unwrap_err().starts_with("--controllers: empty")
        );
        assert!(r.resolve_list("pd,nope", "--controllers").unwrap_err().contains("\"nope\""));
    }
}
