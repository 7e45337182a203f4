//! `runs.csv`: one row per run, sorted by run index: the run's identity (index, grid point, draw,
//! controller, seed), the grid labels and drawn values, the outcome, and the metrics. Rows are
//! strings formatted once (numbers in Rust's shortest round-trip form), so merging shards copies
//! them byte for byte and the union of the shards equals the unsharded sweep.

pub use super::metrics::METRIC_COLUMNS;
use super::metrics::RunMetrics;
use super::spec::{RunPlan, SweepSpec, value_text};
use std::collections::BTreeMap;
use std::path::Path;

/// Leading columns of every `runs.csv`.
pub const ID_COLUMNS: [&str; 5] = ["run_index", "grid_index", "sample_index", "controller", "seed"];

/// A table of runs (header and rows of text).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunsTable {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, sorted by run index.
    pub rows: Vec<Vec<String>>,
}

/// The header of a sweep's `runs.csv`.
pub fn header(spec: &SweepSpec) -> Vec<String> {
    let mut h: Vec<String> = ID_COLUMNS.iter().map(|s| s.to_string()).collect();
    h.extend(spec.grid.iter().map(|a| a.name.clone()));
    h.extend(spec.params.iter().map(|p| p.target.column()));
    h.push("outcome".into());
    h.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    h
}

fn num(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// The row of one run: its metrics, or the error that stopped it from running.
pub fn row(plan: &RunPlan, result: &Result<RunMetrics, String>) -> Vec<String> {
    let mut r = vec![
        plan.run_index.to_string(),
        plan.grid_index.to_string(),
        plan.sample_index.to_string(),
        plan.controller.as_str().to_string(),
        plan.seed.to_string(),
    ];
    r.extend(plan.grid_labels.iter().cloned());
    r.extend(plan.values.iter().map(value_text));
    match result {
        Ok(m) => {
            r.push(m.outcome.clone());
            r.extend(m.numbers().iter().map(|x| num(*x)));
        }
        Err(e) => {
            r.push(format!("error: {e}"));
            r.extend(
                METRIC_COLUMNS
                    .iter()
                    .map(|c| if *c == "success" { "0".into() } else { String::new() }),
            );
        }
    }
    r
}

impl RunsTable {
    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The run index of a row.
    fn run_index(row: &[String]) -> Option<u64> {
        row.first().and_then(|s| s.parse().ok())
    }

    /// Writes the table as CSV.
    pub fn write_csv(&self, path: &Path) -> Result<(), String> {
        let mut w = csv::Writer::from_path(path)
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
        w.write_record(&self.header).map_err(|e| e.to_string())?;
        for r in &self.rows {
            w.write_record(r).map_err(|e| e.to_string())?;
        }
        w.flush().map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Reads a `runs.csv`.
    pub fn read_csv(path: &Path) -> Result<RunsTable, String> {
        let mut rd = csv::Reader::from_path(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let header: Vec<String> = rd
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        if header.first().map(String::as_str) != Some("run_index") {
            return Err(format!(
                "{}: not a runs.csv (its first column is not run_index)",
                path.display()
            ));
        }
        let mut rows = Vec::new();
        for (i, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| format!("{}: row {}: {e}", path.display(), i + 1))?;
            let row: Vec<String> = rec.iter().map(str::to_string).collect();
            if Self::run_index(&row).is_none() {
                return Err(format!(
                    "{}: row {}: run_index is not a number",
                    path.display(),
                    i + 1
                ));
            }
            rows.push(row);
        }
        Ok(RunsTable { header, rows })
    }

    /// Joins shards: same header, no run twice, sorted by run index; with `expected_total`, every
    /// index `0..expected_total` must be present.
    pub fn merge(parts: &[RunsTable], expected_total: Option<u64>) -> Result<RunsTable, String> {
        let Some(first) = parts.first() else { return Err("no shards to merge".into()) };
        let mut by_index: BTreeMap<u64, Vec<String>> = BTreeMap::new();
        for (k, p) in parts.iter().enumerate() {
            if p.header != first.header {
                return Err(format!(
                    "shard {} has different columns from shard 1 (not the same sweep)",
                    k + 1
                ));
            }
            for r in &p.rows {
                let i = Self::run_index(r).ok_or("a row without a run index")?;
                if by_index.insert(i, r.clone()).is_some() {
                    return Err(format!("run {i} appears in more than one shard"));
                }
            }
        }
        if let Some(n) = expected_total {
            let missing: Vec<u64> = (0..n).filter(|i| !by_index.contains_key(i)).take(10).collect();
            if !missing.is_empty() {
                return Err(format!(
                    "the shards miss runs {missing:?}... of 0..{n}: is a shard absent?"
                ));
            }
            if by_index.keys().next_back().is_some_and(|&i| i >= n) {
                return Err(format!("a run index is beyond the sweep's {n} runs"));
            }
        }
        Ok(RunsTable { header: first.header.clone(), rows: by_index.into_values().collect() })
    }
}
