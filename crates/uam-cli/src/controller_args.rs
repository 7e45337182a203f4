//! `--controller NAME` (resolved in the command line's [`ControllerRegistry`]: the built-in
//! variants and the registered controllers) and `--controller-file FILE` (repeatable), shared by
//! `uam run`, `compare`, `sweep`, `reproduce` and `fly`: controller-gains files
//! (`controllers/*.toml`, written by `uam tune`), each for the runs of its own variant, replacing a
//! file the scenario's `[controller_config] file` names for it.

use crate::error::CliError;
use std::path::PathBuf;
use uam_run::{ControllerChoice, ControllerFile, ControllerName, ControllerRegistry, Scenario};

/// The controller named by `--controller` (`field`), if given; an unknown name is bad input that
/// lists every name `registry` knows.
pub fn resolve(
    registry: &ControllerRegistry,
    name: Option<&str>,
    field: &str,
) -> Result<Option<ControllerChoice>, CliError> {
    name.map(|n| registry.resolve(n, field).map_err(CliError::BadInput)).transpose()
}

/// Sets `--controller` (if given) and the `--controller-file`s on `scenario` (see
/// [`ControllerFileArgs::apply`]). A registered controller has no gains file: with one, a
/// `--controller-file` is refused.
pub fn apply_controller(
    scenario: &mut Scenario,
    controller: Option<&ControllerChoice>,
    files: &ControllerFileArgs,
    fly_file: bool,
) -> Result<(), CliError> {
    if let Some(c @ ControllerChoice::Custom(_)) = controller
        && !files.controller_file.is_empty()
    {
        return Err(CliError::BadInput(format!(
            "--controller-file: holds gains of a built-in controller; --controller {c} is a registered one (allowed: no --controller-file with it)"
        )));
    }
    if let Some(c) = controller {
        c.apply(scenario);
    }
    files.apply(scenario, controller.and_then(ControllerChoice::builtin), fly_file)
}

/// The scenario file at `path` with `--controller` (`name`, resolved in `registry`) and the
/// `--controller-file`s applied, as `uam run` and `uam fly` fly it.
pub fn scenario_with_controller(
    registry: &ControllerRegistry,
    path: &std::path::Path,
    name: Option<&str>,
    files: &ControllerFileArgs,
) -> Result<Scenario, CliError> {
    let controller = resolve(registry, name, "--controller")?;
    let mut scenario = Scenario::from_file(path)?;
    apply_controller(&mut scenario, controller.as_ref(), files, true)?;
    Ok(scenario)
}

/// The shared argument (flattened into each command's arguments).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ControllerFileArgs {
    /// Controller-gains file (`uam tune`'s output, `controllers/*.toml`): the gains of its
    /// controller, on the shared calibration; runs of other controllers ignore it. Repeatable,
    /// one per controller. With one file, `run`, `reproduce` and `fly` fly its controller unless
    /// `--controller` names one.
    #[arg(long = "controller-file", value_name = "FILE")]
    pub controller_file: Vec<PathBuf>,
}

impl ControllerFileArgs {
    /// Reads and validates every file; two files for one controller are an error.
    pub fn load(&self) -> Result<Vec<ControllerFile>, CliError> {
        let mut out: Vec<ControllerFile> = Vec::new();
        for p in &self.controller_file {
            let f = ControllerFile::from_file(p)?;
            if let Some(prev) = out.iter().find(|o| o.controller == f.controller) {
                return Err(CliError::BadInput(format!(
                    "--controller-file: {} and {} both hold gains for {} (allowed: one file per controller)",
                    prev.path.display(),
                    p.display(),
                    f.controller
                )));
            }
            out.push(f);
        }
        Ok(out)
    }

    /// Puts the files on `scenario`. `controller`: the command's `--controller`, if given; without
    /// it and with exactly one file, the scenario flies the file's controller (`fly_file`).
    pub fn apply(
        &self,
        scenario: &mut Scenario,
        controller: Option<ControllerName>,
        fly_file: bool,
    ) -> Result<(), CliError> {
        let files = self.load()?;
        if fly_file && controller.is_none() && files.len() == 1 {
            scenario.controller = files[0].controller;
        }
        if let Some(c) = controller
            && !files.is_empty()
            && !files.iter().any(|f| f.controller == c)
        {
            return Err(CliError::BadInput(format!(
                "--controller-file: no file holds gains for --controller {c} (the files are for {})",
                files.iter().map(|f| f.controller.as_str()).collect::<Vec<_>>().join(", ")
            )));
        }
        for f in files {
            scenario.set_controller_file(f);
        }
        Ok(())
    }
}
