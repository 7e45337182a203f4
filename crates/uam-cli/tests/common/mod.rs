//! Helpers shared by the CLI's end-to-end tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uam-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `uam` with arguments.
pub fn uam(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uam")).args(args).current_dir(repo()).output().unwrap()
}

/// A scenario file's text with the robot path made absolute (so it can be written anywhere).
pub fn scenario_text(name: &str) -> String {
    let text =
        std::fs::read_to_string(repo().join("scenarios").join(format!("{name}.toml"))).unwrap();
    let robot = repo().join("robots/s500-2dof.toml");
    text.replace("\"../robots/s500-2dof.toml\"", &format!("{:?}", robot.display().to_string()))
}

/// Reads a summary.json.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}
