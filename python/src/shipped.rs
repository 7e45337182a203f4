//! The repository's scenario and robot files, embedded, so an installed package can run them
//! without the repository (`uam.scenario("cart-42kg")`).

use pyo3::prelude::*;
use std::path::PathBuf;

/// `(relative path, text)` of every shipped file.
const FILES: &[(&str, &str)] = &[
    ("scenarios/box-heavy.toml", include_str!("../../scenarios/box-heavy.toml")),
    ("scenarios/box-side.toml", include_str!("../../scenarios/box-side.toml")),
    ("scenarios/box-straight.toml", include_str!("../../scenarios/box-straight.toml")),
    ("scenarios/box-yaw.toml", include_str!("../../scenarios/box-yaw.toml")),
    ("scenarios/cart-33kg.toml", include_str!("../../scenarios/cart-33kg.toml")),
    ("scenarios/cart-42kg-braked.toml", include_str!("../../scenarios/cart-42kg-braked.toml")),
    ("scenarios/cart-42kg.toml", include_str!("../../scenarios/cart-42kg.toml")),
    ("scenarios/cart-90kg.toml", include_str!("../../scenarios/cart-90kg.toml")),
    ("scenarios/cart-overweight.toml", include_str!("../../scenarios/cart-overweight.toml")),
    ("scenarios/door-85cm.toml", include_str!("../../scenarios/door-85cm.toml")),
    ("scenarios/door-95cm.toml", include_str!("../../scenarios/door-95cm.toml")),
    ("scenarios/door-locked-85cm.toml", include_str!("../../scenarios/door-locked-85cm.toml")),
    ("scenarios/door-locked.toml", include_str!("../../scenarios/door-locked.toml")),
    ("scenarios/wall.toml", include_str!("../../scenarios/wall.toml")),
    ("robots/s500-2dof.toml", include_str!("../../robots/s500-2dof.toml")),
];

/// Writes the shipped scenarios and robots under `dir` (`dir/scenarios`, `dir/robots`, as in the
/// repository, so the scenarios' relative robot paths hold) unless they are there with the same
/// text; returns the scenario folder.
#[pyfunction]
pub fn write_shipped(dir: PathBuf) -> PyResult<PathBuf> {
    for (rel, text) in FILES {
        let p = dir.join(rel);
        if std::fs::read_to_string(&p).is_ok_and(|t| t == *text) {
            continue;
        }
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", parent.display()))
            })?;
        }
        std::fs::write(&p, text)
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", p.display())))?;
    }
    Ok(dir.join("scenarios"))
}

/// The names of the shipped scenarios.
#[pyfunction]
pub fn shipped_scenarios() -> Vec<String> {
    FILES
        .iter()
        .filter_map(|(rel, _)| rel.strip_prefix("scenarios/")?.strip_suffix(".toml"))
        .map(str::to_string)
        .collect()
}
