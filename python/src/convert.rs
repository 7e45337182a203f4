//! Conversions between Python values and the runner's: override values to TOML, the log to NumPy
//! arrays, the runner's errors to Python exceptions.

use crate::ScenarioError;
use numpy::IntoPyArray;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use uam_run::{LoadError, RunLog};

/// A scenario load error as `uam.ScenarioError`, every problem on its own line.
pub fn load_error(e: &LoadError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// A Python override value as TOML: bool, int, float, str, or a list/tuple of them.
pub fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|x| to_toml(key, x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // NumPy scalars and anything else that is a number.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "overrides[{key:?}]: got a {}, allowed: a bool, int, float, str, or a list of them",
        v.get_type().name()?
    )))
}

/// The overrides dict as `(dotted path, value)` pairs, in the dict's order.
pub fn overrides(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, toml::Value)>> {
    let Some(d) = d else { return Ok(Vec::new()) };
    let mut out = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(
                "overrides: keys must be dotted parameter paths such as \"structure.mass_kg\"",
            )
        })?;
        let val = to_toml(&key, &v)?;
        out.push((key, val));
    }
    Ok(out)
}

/// Names of the integer columns of `log.csv` (flags and phases), from the row type itself.
fn integer_columns() -> Vec<String> {
    match serde_json::to_value(uam_run::LogRow::default()) {
        Ok(serde_json::Value::Object(m)) => {
            m.into_iter().filter(|(_, v)| v.is_u64()).map(|(k, _)| k).collect()
        }
        _ => Vec::new(),
    }
}

/// The log as `{column: ndarray}`, columns in `log.csv`'s order: read back from the CSV text the
/// CLI writes, so every value is the file's (floats round-trip exactly; flags as int64).
pub fn log_to_dict<'py>(py: Python<'py>, log: &RunLog) -> PyResult<Bound<'py, PyDict>> {
    let mut buf = Vec::new();
    log.write_csv(&mut buf)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let mut rd = csv::Reader::from_reader(buf.as_slice());
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let ints = integer_columns();
    let n = header.len();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(log.rows.len()); n];
    for rec in rd.records() {
        let rec = rec.map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        for (i, f) in rec.iter().enumerate().take(n) {
            cols[i].push(f.parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    let d = PyDict::new(py);
    for (name, col) in header.into_iter().zip(cols) {
        if ints.contains(&name) {
            let v: Vec<i64> = col.iter().map(|x| *x as i64).collect();
            d.set_item(name, v.into_pyarray(py))?;
        } else {
            d.set_item(name, col.into_pyarray(py))?;
        }
    }
    Ok(d)
}
