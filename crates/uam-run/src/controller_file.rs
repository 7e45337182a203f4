//! Controller-gains files (`controllers/*.toml`, written by `uam tune`): one controller variant and
//! the fields of its `uam_control::ControllerConfig` that differ from the shared calibration.
//!
//! ```toml
//! controller = "pid"                 # the variant these gains are for
//! [controller_config]                # merged on the shared calibration, like a scenario's
//! attitude.kp_per_s = [7.5, 7.5, 6.0]
//! pid.vel_ki_per_s2 = [2.0, 2.0, 2.0]
//! [tuned]                            # optional: how the gains were found (not read by runs)
//! objective = "..."
//! ```
//!
//! Where the gains go, from the lowest to the highest precedence: the shared calibration
//! ([`crate::calibration`]), the controller file, the scenario's own `[controller_config]` keys,
//! a sweep's `controller.*` parameters. A file holds the gains of ONE variant: a run of another
//! variant ignores it (so `uam compare` with a `pid` file runs the other variants at the shared
//! calibration). A scenario names a file with `[controller_config] file = "PATH"` (relative to the
//! scenario file); the CLI's `--controller-file FILE` replaces a scenario's file of the same
//! variant.

use crate::error::{FieldError, LoadError, field_error_from_toml};
use crate::scenario::{CONTROLLER_NAMES, ControllerName, merge_overrides};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Keys of `[controller_config]` a controller file may not set: the runner sets them from the
/// scenario (`[timing]`, `[structure].kind`).
const RUNNER_SET: [&str; 2] = ["position_period_s", "attitude_period_s"];

/// The file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFileText {
    controller: String,
    #[serde(default)]
    controller_config: toml::Table,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tuned: Option<toml::Table>,
}

/// A validated controller-gains file.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerFile {
    /// Where it was read from (or a label).
    pub path: PathBuf,
    /// The variant the gains are for.
    pub controller: ControllerName,
    /// Overrides of the shared calibration (fields of `uam_control::ControllerConfig`).
    pub gains: toml::Table,
    /// How the gains were found (`uam tune`'s record), kept as written.
    pub tuned: Option<toml::Table>,
}

impl ControllerFile {
    /// Reads and validates a controller file.
    pub fn from_file(path: &Path) -> Result<ControllerFile, LoadError> {
        let src = LoadError::read_toml_text(path)?;
        Self::from_str_at(&src, path)
    }

    /// Parses and validates controller-file text as if read from `path`.
    pub fn from_str_at(src: &str, path: &Path) -> Result<ControllerFile, LoadError> {
        let f: ControllerFileText = toml::from_str(src)
            .map_err(|e| LoadError::one(path, field_error_from_toml(src, &e)))?;
        let controller = crate::scenario::parse_controller(&f.controller, "controller")
            .map_err(|e| LoadError::one(path, e))?;
        let cf = ControllerFile {
            path: path.to_path_buf(),
            controller,
            gains: f.controller_config,
            tuned: f.tuned,
        };
        cf.validate().map_err(|e| LoadError::one(path, e))?;
        Ok(cf)
    }

    /// Builds a file from gains (validated as [`ControllerFile::from_str_at`] does).
    pub fn new(
        controller: ControllerName,
        gains: toml::Table,
        tuned: Option<toml::Table>,
    ) -> Result<ControllerFile, FieldError> {
        let cf = ControllerFile { path: PathBuf::from("(generated)"), controller, gains, tuned };
        cf.validate()?;
        Ok(cf)
    }

    /// The configuration a run of this variant starts from: the shared calibration with the
    /// file's gains; errors name `controller_config.<field>`.
    pub fn config(&self) -> Result<uam_control::ControllerConfig, FieldError> {
        merge_overrides(&crate::calibration::controller_config(), &self.gains, "controller_config")
    }

    fn validate(&self) -> Result<(), FieldError> {
        for key in RUNNER_SET {
            if self.gains.contains_key(key) {
                return Err(FieldError::new(
                    format!("controller_config.{key}"),
                    "loop periods are set once, in a scenario's [timing]",
                    format!("timing.{key} of the scenario"),
                ));
            }
        }
        if self.gains.contains_key("file") {
            return Err(FieldError::new(
                "controller_config.file",
                "a controller file cannot name another",
                "gains (fields of uam_control::ControllerConfig)",
            ));
        }
        if self
            .gains
            .get("reference")
            .and_then(|r| r.as_table())
            .is_some_and(|r| r.contains_key("structure"))
        {
            return Err(FieldError::new(
                "controller_config.reference.structure",
                "the structure kind comes from a scenario's [structure].kind",
                "structure.kind of the scenario",
            ));
        }
        let config = self.config()?;
        config.validate().map_err(|e| {
            FieldError::new(
                format!("controller_config.{}", e.path()),
                format!("got {}", e.value),
                e.requirement,
            )
        })
    }

    /// The file's text (what `uam tune` writes): `controller`, `[controller_config]`, `[tuned]`.
    pub fn to_toml_string(&self) -> String {
        let text = ControllerFileText {
            controller: self.controller.as_str().to_string(),
            controller_config: self.gains.clone(),
            tuned: self.tuned.clone(),
        };
        toml::to_string(&text).unwrap_or_default()
    }
}

/// Reads the file a scenario's `[controller_config] file = "PATH"` names (relative to the scenario
/// file) and checks it is for the scenario's controller; errors name `controller_config.file`.
pub(crate) fn named_by_scenario(
    value: &toml::Value,
    scenario_path: &Path,
    controller: ControllerName,
) -> Result<ControllerFile, FieldError> {
    let Some(rel) = value.as_str() else {
        return Err(FieldError::new(
            "controller_config.file",
            format!("got {}", value.type_str()),
            "the path of a controller-gains file, relative to the scenario",
        ));
    };
    let path = scenario_path.parent().unwrap_or(Path::new(".")).join(rel);
    let cf = ControllerFile::from_file(&path).map_err(|e| {
        FieldError::new(
            "controller_config.file",
            format!("\"{rel}\": {e}"),
            "a controller-gains file (docs/TUNING.md)",
        )
    })?;
    if cf.controller != controller {
        return Err(FieldError::new(
            "controller_config.file",
            format!(
                "\"{rel}\" holds gains for {}, the scenario's controller is {controller}",
                cf.controller
            ),
            format!("a file for the scenario's controller (one of {CONTROLLER_NAMES})"),
        ));
    }
    Ok(cf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(src: &str) -> Result<ControllerFile, LoadError> {
        ControllerFile::from_str_at(src, Path::new("gains.toml"))
    }

    #[test]
    fn gains_merge_on_the_shared_calibration() {
        let f = load(
            "controller = \"pid\"\n[controller_config]\npid.vel_ki_per_s2 = [3.0, 3.0, 2.0]\n",
        )
        .unwrap();
        assert_eq!(f.controller, ControllerName::Pid);
        let c = f.config().unwrap();
        assert_eq!(c.pid.vel_ki_per_s2, [3.0, 3.0, 2.0]);
        // The rest is the shared calibration, not the crate's defaults.
        let cal = crate::calibration::controller_config();
        assert_eq!(c.limits.tilt_limit_deg, cal.limits.tilt_limit_deg);
        assert_eq!(c.attitude, cal.attitude);
        // Written and read back: the same file.
        let again = load(&f.to_toml_string()).unwrap();
        assert_eq!((again.controller, &again.gains), (f.controller, &f.gains));
    }

    #[test]
    fn bad_files_name_the_field() {
        let cases: &[(&str, &str)] = &[
            ("controller = \"lqr\"\n", "controller"),
            ("controller = \"pd\"\ncolour = 1\n", "colour"),
            (
                "controller = \"pd\"\n[controller_config]\nhorizontal.kp_per_s2 = -1.0\n",
                "controller_config.horizontal.kp_per_s2",
            ),
            (
                "controller = \"pd\"\n[controller_config]\nhorizontal.kq = 1.0\n",
                "controller_config.horizontal.kq",
            ),
            (
                "controller = \"pd\"\n[controller_config]\nposition_period_s = 0.02\n",
                "controller_config.position_period_s",
            ),
            (
                "controller = \"pd\"\n[controller_config]\nreference.structure = \"door\"\n",
                "controller_config.reference.structure",
            ),
            (
                "controller = \"pd\"\n[controller_config]\nlimits.tilt_limit_deg = 80.0\n",
                "controller_config.limits.tilt_limit_deg",
            ),
        ];
        for (src, field) in cases {
            let e = load(src).expect_err(src);
            assert_eq!(e.errors[0].field, *field, "{src}: {e}");
            assert!(e.to_string().contains("gains.toml"), "{e}");
        }
    }
}
