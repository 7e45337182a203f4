//! Writing one run's files: `log.csv`, `summary.json`, `figure.png`, `figure.svg`.

use crate::error::{CliError, io_error};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use uam_run::runner::RunResult;
use uam_sim::structures::Motion;
use uam_viz::figure::write_figures;

/// Writes the four files of a run into `dir` (created if needed).
pub fn write_run(dir: &Path, result: &RunResult) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let log_path = dir.join("log.csv");
    let f = std::fs::File::create(&log_path).map_err(|e| io_error(&log_path, e))?;
    result.log.write_csv(std::io::BufWriter::new(f)).map_err(|e| io_error(&log_path, e))?;
    let sum_path = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&result.summary).map_err(|e| io_error(&sum_path, e))?;
    std::fs::write(&sum_path, json + "\n").map_err(|e| io_error(&sum_path, e))?;
    let title = format!(
        "{} ({}, seed {})",
        result.summary.scenario, result.summary.controller, result.summary.seed
    );
    // How the structure moved, from the summary's metrics (the door's angle, the cart's
    // displacement; neither for a wall).
    let s = &result.summary;
    let motion = if s.door_angle_deg.is_some() {
        Motion::Rotation
    } else if s.structure_displacement_m.is_some() {
        Motion::Translation
    } else {
        Motion::None
    };
    write_figures(&result.log, &title, motion, &dir.join("figure.png"), &dir.join("figure.svg"))
        .map_err(CliError::BadInput)
}

/// A progress bar over simulated time, drawn on stderr only when it is a terminal.
pub fn progress_bar(label: &str) -> ProgressBar {
    let pb = ProgressBar::new(1000);
    if let Ok(style) =
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label.to_string());
    pb
}
