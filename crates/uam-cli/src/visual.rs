//! The visual outputs of a run beside its files: `--animate` (`animation.gif`, default build) and
//! `--rrd` (a Rerun recording, with the `rerun` cargo feature), and `uam view` (opens recordings in
//! the Rerun viewer). See docs/VISUALIZATION.md.

use crate::error::{CliError, io_error};
use std::path::{Path, PathBuf};
use uam_run::Scenario;
use uam_run::runner::RunResult;
use uam_viz::animate::write_animation;
use uam_viz::scene::SceneParams;

/// The `rerun` crate version the feature builds; the viewer must be the PyPI `rerun-sdk` of it.
pub const RERUN_VERSION: &str = "0.36.3";

/// Visual outputs of `uam run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunVisualArgs {
    /// Also write `animation.gif` (top and side views, 10 frames per simulated second).
    #[arg(long)]
    pub animate: bool,
    /// Also write a Rerun recording to FILE (needs a build with `--features rerun`).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
}

/// Visual outputs of `uam reproduce`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReproduceVisualArgs {
    /// Also write `animation.gif` in every experiment's folder.
    #[arg(long)]
    pub animate: bool,
    /// Also write one Rerun recording per experiment, `DIR/<experiment>.rrd` (needs a build with
    /// `--features rerun`).
    #[arg(long, value_name = "DIR")]
    pub rrd: Option<PathBuf>,
}

/// The error for `--rrd` in a build without the feature (checked before anything runs).
pub fn check_rrd_available(rrd: &Option<PathBuf>) -> Result<(), CliError> {
    if rrd.is_some() && !cfg!(feature = "rerun") {
        return Err(CliError::BadInput(
            "--rrd: this `uam` was built without Rerun support (allowed: rebuild with \
             `cargo build --release -p uam-cli --features rerun`, or drop --rrd)"
                .to_string(),
        ));
    }
    Ok(())
}

/// The scene parameters of a scenario (the robot and structure its run used).
fn scene_params(scenario: &Scenario) -> Result<SceneParams, CliError> {
    let setup = uam_run::runner::prepare(scenario)?;
    Ok(SceneParams::new(setup.robot, setup.structure))
}

fn title(r: &RunResult) -> String {
    format!("{} ({}, seed {})", r.summary.scenario, r.summary.controller, r.summary.seed)
}

/// Writes `dir/topview.png` and `dir/topview.svg` for a run pushing a box (its footprint along
/// the path, the pad's contact points, the goal); nothing for another structure. Returns whether
/// it wrote them.
pub fn top_view(dir: &Path, scenario: &Scenario, result: &RunResult) -> Result<bool, CliError> {
    let setup = uam_run::runner::prepare(scenario)?;
    let goal = result.summary.goal.as_ref();
    let Some(p) = uam_viz::topview::TopViewParams::for_run(&setup.structure, goal) else {
        return Ok(false);
    };
    let (png, svg) = (dir.join("topview.png"), dir.join("topview.svg"));
    uam_viz::topview::write_top_view(&result.log, &p, &title(result), &png, &svg)
        .map_err(|e| io_error(&png, e))?;
    Ok(true)
}

/// Writes `dir/animation.gif`; returns its path.
pub fn animate(dir: &Path, scenario: &Scenario, result: &RunResult) -> Result<PathBuf, CliError> {
    let params = scene_params(scenario)?;
    let path = dir.join("animation.gif");
    write_animation(&path, &params, &result.log, &title(result)).map_err(|e| io_error(&path, e))?;
    Ok(path)
}

/// Writes a Rerun recording of a run to `path`.
#[cfg(feature = "rerun")]
pub fn record(path: &Path, scenario: &Scenario, result: &RunResult) -> Result<(), CliError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| io_error(parent, e))?;
    }
    let params = scene_params(scenario)?;
    uam_viz::record::write_recording(path, &params, &result.log, &title(result))
        .map_err(|e| io_error(path, e))
}

/// Without the feature: the same error as [`check_rrd_available`].
#[cfg(not(feature = "rerun"))]
pub fn record(_path: &Path, _scenario: &Scenario, _result: &RunResult) -> Result<(), CliError> {
    check_rrd_available(&Some(PathBuf::new()))
}

impl RunVisualArgs {
    /// Writes what was asked for after a run whose files are in `dir`.
    pub fn write(
        &self,
        dir: &Path,
        scenario: &Scenario,
        result: &RunResult,
    ) -> Result<(), CliError> {
        top_view(dir, scenario, result)?;
        if self.animate {
            let p = animate(dir, scenario, result)?;
            println!("wrote {}", p.display());
        }
        if let Some(rrd) = &self.rrd {
            record(rrd, scenario, result)?;
            println!("wrote {}", rrd.display());
        }
        Ok(())
    }
}

impl ReproduceVisualArgs {
    /// Writes what was asked for after one experiment whose files are in `dir`.
    pub fn write(
        &self,
        dir: &Path,
        scenario: &Scenario,
        result: &RunResult,
    ) -> Result<(), CliError> {
        if self.animate {
            animate(dir, scenario, result)?;
        }
        if let Some(rrd_dir) = &self.rrd {
            record(&rrd_dir.join(format!("{}.rrd", scenario.name)), scenario, result)?;
        }
        Ok(())
    }
}

/// Arguments of `uam view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A recording (`.rrd`) or a folder holding recordings (searched one level deep too).
    pub path: PathBuf,
}

/// The recordings a path names: the file itself, or the `.rrd` files in the folder and its
/// sub-folders (one level), sorted.
pub fn recordings(path: &Path) -> Result<Vec<PathBuf>, CliError> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    if !path.is_dir() {
        return Err(CliError::BadInput(format!(
            "{}: no such file or folder (allowed: a .rrd recording or a folder of them)",
            path.display()
        )));
    }
    let is_rrd = |p: &Path| p.extension().is_some_and(|e| e == "rrd") && p.is_file();
    let mut out = Vec::new();
    let read = |d: &Path| std::fs::read_dir(d).map_err(|e| io_error(d, e));
    for entry in read(path)?.flatten() {
        let p = entry.path();
        if is_rrd(&p) {
            out.push(p);
        } else if p.is_dir() {
            out.extend(read(&p)?.flatten().map(|e| e.path()).filter(|q| is_rrd(q)));
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(CliError::BadInput(format!(
            "{}: no .rrd recordings in this folder (allowed: write them with `uam run ... --rrd \
             FILE` or `uam reproduce --rrd DIR`)",
            path.display()
        )));
    }
    Ok(out)
}

/// The `rerun` viewer on the PATH, if any.
fn find_viewer() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join("rerun")).find(|p| p.is_file())
}

/// Runs `uam view`: opens the recordings in the Rerun viewer, or says how to get it.
pub fn view(a: &ViewArgs) -> Result<(), CliError> {
    let files = recordings(&a.path)?;
    let Some(viewer) = find_viewer() else {
        return Err(CliError::BadInput(format!(
            "the Rerun viewer `rerun` is not on the PATH (allowed: install it with \
             `pip install rerun-sdk=={RERUN_VERSION}`, the version the recordings are written \
             with); then `rerun {}`",
            files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(" ")
        )));
    };
    let status = std::process::Command::new(&viewer)
        .args(&files)
        .status()
        .map_err(|e| CliError::RunFailed(format!("{}: cannot start: {e}", viewer.display())))?;
    if status.success() {
        Ok(())
    } else {
        Err(CliError::RunFailed(format!("{} exited with {status}", viewer.display())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_lists_recordings_and_explains_missing_ones() {
        let dir = std::env::temp_dir().join(format!("uam-view-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let e = recordings(&dir).unwrap_err().to_string();
        assert!(e.contains("no .rrd recordings"), "{e}");
        std::fs::write(dir.join("b.rrd"), b"x").unwrap();
        std::fs::write(dir.join("sub/a.rrd"), b"x").unwrap();
        std::fs::write(dir.join("log.csv"), b"x").unwrap();
        let found = recordings(&dir).unwrap();
        assert_eq!(found, vec![dir.join("b.rrd"), dir.join("sub/a.rrd")]);
        assert_eq!(recordings(&dir.join("b.rrd")).unwrap(), vec![dir.join("b.rrd")]);
        let e = recordings(&dir.join("nope")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rrd_without_the_feature_is_a_clear_error() {
        let r = check_rrd_available(&Some(PathBuf::from("x.rrd")));
        if cfg!(feature = "rerun") {
            assert!(r.is_ok());
        } else {
            let e = r.unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("--features rerun"), "{e}");
        }
        assert!(check_rrd_available(&None).is_ok());
    }
}
