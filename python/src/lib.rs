//! `uam._uam`: the Rust side of the `uam` Python package (python/uam/ holds the Python side).
//!
//! - [`run`]: a whole run, as `uam run` does it (the runner's library API, not a copy of it), with
//!   the summary as JSON text and the log as one NumPy array per `log.csv` column;
//! - [`sim`]: the stepping core driven from Python (`uam.Sim`), with a Python controller at the
//!   level the user chooses;
//! - [`vec_env`]: N worlds stepped in Rust threads with the GIL released (the vector environment).
//!
//! Bad input (an unknown scenario key, a wrong array shape, a NaN command, a controller that
//! raises) is a Python exception naming the problem; nothing here panics on input.

use pyo3::create_exception;
use pyo3::prelude::*;

mod convert;
mod core;
mod env;
mod run;
mod shipped;
mod sim;

create_exception!(
    _uam,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario (or an override of it) that cannot be read, parsed or validated: the message names the file and the field."
);
create_exception!(
    _uam,
    ControllerError,
    pyo3::exceptions::PyRuntimeError,
    "A Python controller raised or returned a bad command: the run ended there (the message says when and why)."
);

/// The Rust extension of the `uam` package.
#[pymodule]
fn _uam(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("ControllerError", m.py().get_type::<ControllerError>())?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_python, m)?)?;
    m.add_class::<sim::PySim>()?;
    m.add_class::<env::PyPushEnv>()?;
    m.add_class::<env::PyVecPushEnv>()?;
    m.add_function(wrap_pyfunction!(run::log_columns, m)?)?;
    m.add_function(wrap_pyfunction!(shipped::write_shipped, m)?)?;
    m.add_function(wrap_pyfunction!(shipped::shipped_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(run::controller_names, m)?)?;
    Ok(())
}
