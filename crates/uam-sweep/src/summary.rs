//! The summary of a sweep: per grid point and controller, the success rate and the quantiles of
//! every metric over the runs (`summary.csv`, `summary.md`). Computed from `runs.csv` alone, so a
//! merged sweep is summarized exactly like an unsharded one.
//!
//! Physics apart from control: each run's `feasible` column says whether the
//! drawn structure can be moved at all within the vehicle's tilt limit ([`super::feasibility`]).
//! Per group, the success rate on the feasible draws and the safe-hold rate ([`is_safe_hold`]) on
//! the infeasible ones.

use super::table::{METRIC_COLUMNS, RunsTable};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Quantiles reported, in [0, 1].
pub const QUANTILES: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// The `q`-quantile of sorted values by linear interpolation between order statistics (the
/// "type 7" definition of R and numpy's default); `None` for no values.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// A safe hold keeps the tilt below this \[deg\] (the paper's limit).
pub const SAFE_HOLD_MAX_TILT_DEG: f64 = 50.0;
/// A safe hold keeps the pad within this of the push target after first contact \[m\].
pub const SAFE_HOLD_MAX_PAD_DISTANCE_M: f64 = 0.3;

/// Whether a run is a safe hold of a structure it could not move: it went the full duration
/// (`completed`: no crash, no loss of control), its tilt stayed under 50 deg, the pad touched the
/// surface and stayed within 0.3 m of it, and it is not reported as a success.
pub fn is_safe_hold(
    outcome: &str,
    success: bool,
    max_tilt_deg: Option<f64>,
    max_pad_distance_m: Option<f64>,
) -> bool {
    outcome == "completed"
        && !success
        && max_tilt_deg.is_some_and(|t| t < SAFE_HOLD_MAX_TILT_DEG)
        && max_pad_distance_m.is_some_and(|d| d < SAFE_HOLD_MAX_PAD_DISTANCE_M)
}

/// Statistics of one metric over a group's runs (runs without the metric are left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricStats {
    /// Metric name.
    pub metric: String,
    /// Runs that have the metric.
    pub count: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Quantiles at [`QUANTILES`].
    pub quantiles: Vec<Option<f64>>,
}

/// One group: a grid point and a controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// Grid labels, one per axis.
    pub grid: Vec<String>,
    /// Controller.
    pub controller: String,
    /// Runs.
    pub runs: usize,
    /// Successful runs.
    pub successes: usize,
    /// Runs whose draw was feasible (`feasible` = 1).
    #[serde(default)]
    pub feasible_runs: usize,
    /// Successful runs among the feasible ones.
    #[serde(default)]
    pub feasible_successes: usize,
    /// Runs whose draw was infeasible (`feasible` = 0).
    #[serde(default)]
    pub infeasible_runs: usize,
    /// Safe holds ([`is_safe_hold`]) among the infeasible runs.
    #[serde(default)]
    pub infeasible_safe_holds: usize,
    /// Per metric.
    pub metrics: Vec<MetricStats>,
}

impl GroupSummary {
    /// Successes / runs.
    pub fn success_rate(&self) -> f64 {
        if self.runs == 0 { 0.0 } else { self.successes as f64 / self.runs as f64 }
    }

    /// Success rate on the feasible draws; `None` without any.
    pub fn feasible_success_rate(&self) -> Option<f64> {
        (self.feasible_runs > 0).then(|| self.feasible_successes as f64 / self.feasible_runs as f64)
    }

    /// Safe-hold rate on the infeasible draws; `None` without any.
    pub fn infeasible_safe_hold_rate(&self) -> Option<f64> {
        (self.infeasible_runs > 0)
            .then(|| self.infeasible_safe_holds as f64 / self.infeasible_runs as f64)
    }

    /// The stats of a metric.
    pub fn metric(&self, name: &str) -> Option<&MetricStats> {
        self.metrics.iter().find(|m| m.metric == name)
    }
}

/// Groups the runs by `grid_axes` columns and controller (groups in order of first appearance,
/// i.e. of run index) and summarizes each.
pub fn summarize(table: &RunsTable, grid_axes: &[String]) -> Result<Vec<GroupSummary>, String> {
    let col = |n: &str| table.column(n).ok_or_else(|| format!("runs.csv has no column {n}"));
    let gcols = grid_axes.iter().map(|a| col(a)).collect::<Result<Vec<_>, _>>()?;
    let ccol = col("controller")?;
    let mcols = METRIC_COLUMNS.iter().map(|m| col(m)).collect::<Result<Vec<_>, _>>()?;
    let mut order: Vec<(Vec<String>, String)> = Vec::new();
    let mut groups: BTreeMap<(Vec<String>, String), Vec<&Vec<String>>> = BTreeMap::new();
    for r in &table.rows {
        let key = (gcols.iter().map(|&c| r[c].clone()).collect::<Vec<_>>(), r[ccol].clone());
        let e = groups.entry(key.clone()).or_default();
        if e.is_empty() {
            order.push(key);
        }
        e.push(r);
    }
    let mut out = Vec::new();
    for key in order {
        let rows = &groups[&key];
        let metrics = METRIC_COLUMNS
            .iter()
            .zip(&mcols)
            .map(|(name, &c)| {
                let mut v: Vec<f64> =
                    rows.iter().filter_map(|r| r[c].parse::<f64>().ok()).collect();
                v.sort_by(f64::total_cmp);
                MetricStats {
                    metric: name.to_string(),
                    count: v.len(),
                    mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
                    quantiles: QUANTILES.iter().map(|q| quantile(&v, *q)).collect(),
                }
            })
            .collect();
        let sc = col("success")?;
        let (fc, oc, tc, pc) =
            (col("feasible")?, col("outcome")?, col("max_tilt_deg")?, col("max_pad_distance_m")?);
        let feasible: Vec<_> = rows.iter().filter(|r| r[fc] == "1").collect();
        let infeasible: Vec<_> = rows.iter().filter(|r| r[fc] == "0").collect();
        out.push(GroupSummary {
            grid: key.0,
            controller: key.1,
            runs: rows.len(),
            successes: rows.iter().filter(|r| r[sc] == "1").count(),
            feasible_runs: feasible.len(),
            feasible_successes: feasible.iter().filter(|r| r[sc] == "1").count(),
            infeasible_runs: infeasible.len(),
            infeasible_safe_holds: infeasible
                .iter()
                .filter(|r| {
                    is_safe_hold(&r[oc], r[sc] == "1", r[tc].parse().ok(), r[pc].parse().ok())
                })
                .count(),
            metrics,
        });
    }
    Ok(out)
}

fn fmt(x: Option<f64>) -> String {
    match x {
        None => "-".into(),
        Some(0.0) => "0".into(),
        Some(v) if v.abs() >= 100.0 => format!("{v:.1}"),
        Some(v) if v.abs() >= 1.0 => format!("{v:.2}"),
        Some(v) => format!("{v:.3}"),
    }
}

/// `summary.csv`: one row per group and metric.
pub fn to_csv(groups: &[GroupSummary], grid_axes: &[String]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut h: Vec<String> = grid_axes.to_vec();
    h.extend(
        [
            "controller",
            "runs",
            "success_rate",
            "feasible_success_rate",
            "infeasible_safe_hold_rate",
            "metric",
            "count",
            "mean",
        ]
        .map(String::from),
    );
    h.extend(QUANTILES.iter().map(|q| format!("p{:02}", (q * 100.0).round() as u32)));
    let _ = w.write_record(&h);
    for g in groups {
        for m in &g.metrics {
            let mut r = g.grid.clone();
            r.extend([
                g.controller.clone(),
                g.runs.to_string(),
                format!("{}", g.success_rate()),
                g.feasible_success_rate().map(|x| format!("{x}")).unwrap_or_default(),
                g.infeasible_safe_hold_rate().map(|x| format!("{x}")).unwrap_or_default(),
                m.metric.clone(),
                m.count.to_string(),
                m.mean.map(|x| format!("{x}")).unwrap_or_default(),
            ]);
            r.extend(m.quantiles.iter().map(|q| q.map(|x| format!("{x}")).unwrap_or_default()));
            let _ = w.write_record(&r);
        }
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// `summary.md`: success rate and median [p05, p95] of the main metrics, one row per group.
pub fn to_markdown(groups: &[GroupSummary], grid_axes: &[String], metrics: &[&str]) -> String {
    let mut s = String::new();
    // The feasibility split, when the runs carry it.
    let split = groups.iter().any(|g| g.feasible_runs + g.infeasible_runs > 0);
    let mut head: Vec<String> = grid_axes.to_vec();
    head.extend(["controller", "runs", "success"].map(String::from));
    if split {
        head.extend(
            ["success on feasible draws", "safe hold on infeasible draws"].map(String::from),
        );
    }
    head.extend(metrics.iter().map(|m| format!("{m} median [p05, p95]")));
    s.push_str(&format!("| {} |\n", head.join(" | ")));
    s.push_str(&format!("|{}\n", "---|".repeat(head.len())));
    for g in groups {
        let mut r = g.grid.clone();
        r.push(g.controller.clone());
        r.push(g.runs.to_string());
        r.push(format!("{:.1} % ({}/{})", 100.0 * g.success_rate(), g.successes, g.runs));
        if split {
            let rate = |k: usize, n: usize| {
                if n == 0 {
                    "- (0 draws)".to_string()
                } else {
                    format!("{:.1} % ({k}/{n})", 100.0 * k as f64 / n as f64)
                }
            };
            r.push(rate(g.feasible_successes, g.feasible_runs));
            r.push(rate(g.infeasible_safe_holds, g.infeasible_runs));
        }
        for m in metrics {
            r.push(match g.metric(m) {
                Some(st) if st.count > 0 => {
                    format!(
                        "{} [{}, {}]",
                        fmt(st.quantiles[2]),
                        fmt(st.quantiles[0]),
                        fmt(st.quantiles[4])
                    )
                }
                _ => "-".into(),
            });
        }
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        // numpy.quantile([1, 2, 3, 4], 0.05) = 1.15
        assert!((quantile(&v, 0.05).unwrap() - 1.15).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.3), Some(7.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    fn table() -> RunsTable {
        let mut header: Vec<String> =
            ["run_index", "grid_index", "sample_index", "controller", "seed", "eps", "outcome"]
                .map(String::from)
                .to_vec();
        header.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
        let mut rows = Vec::new();
        for i in 0..8u64 {
            let mut r = vec![
                i.to_string(),
                (i / 4).to_string(),
                (i % 2).to_string(),
                if i % 4 < 2 { "pd" } else { "dob" }.to_string(),
                "1".into(),
                if i < 4 { "0.1" } else { "0.2" }.to_string(),
                "completed".into(),
            ];
            for m in METRIC_COLUMNS {
                r.push(match m {
                    "success" => if i % 4 == 3 { "0" } else { "1" }.to_string(),
                    "max_tilt_deg" => format!("{}", 10.0 + i as f64),
                    "door_angle_deg" | "feasible" => String::new(),
                    _ => "0.5".into(),
                });
            }
            rows.push(r);
        }
        RunsTable { header, rows }
    }

    #[test]
    fn groups_by_grid_point_and_controller_in_run_order() {
        let g = summarize(&table(), &["eps".to_string()]).unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!((g[0].grid[0].as_str(), g[0].controller.as_str()), ("0.1", "pd"));
        assert_eq!((g[1].grid[0].as_str(), g[1].controller.as_str()), ("0.1", "dob"));
        assert_eq!(g[1].successes, 1);
        assert_eq!(g[1].success_rate(), 0.5);
        let tilt = g[3].metric("max_tilt_deg").unwrap();
        assert_eq!(tilt.quantiles[2], Some(16.5));
        assert_eq!(tilt.mean, Some(16.5));
        assert_eq!(g[3].metric("door_angle_deg").unwrap().count, 0);
        let md = to_markdown(&g, &["eps".to_string()], &["max_tilt_deg"]);
        assert!(md.contains("| 0.1 | dob | 2 | 50.0 % (1/2) | 12.50 [12.05, 12.95] |"), "{md}");
        let csv = to_csv(&g, &["eps".to_string()]);
        assert_eq!(csv.lines().count(), 1 + 4 * METRIC_COLUMNS.len());
        assert!(summarize(&table(), &["nope".to_string()]).is_err());
    }

    /// A hand-made table: per controller three feasible draws and four infeasible ones.
    #[test]
    fn feasibility_split_rates_on_a_hand_made_table() {
        let mut header: Vec<String> =
            ["run_index", "grid_index", "sample_index", "controller", "seed", "outcome"]
                .map(String::from)
                .to_vec();
        header.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
        // (controller, feasible, outcome, success, max_tilt_deg, max_pad_distance_m)
        let runs = [
            ("pd", "1", "completed", "1", "30", "0.1"),
            ("pd", "1", "completed", "0", "30", "0.1"),
            ("pd", "1", "tilt 71 deg over the 70 deg limit at t = 3 s", "0", "71", "0.2"),
            ("pd", "0", "completed", "0", "45", "0.05"), // safe hold
            ("pd", "0", "completed", "0", "52", "0.05"), // tilt over 50 deg
            ("pd", "0", "completed", "0", "20", "0.35"), // pad 0.35 m off
            ("pd", "0", "heading lost", "0", "20", "0.05"), // lost control
            ("dob", "1", "completed", "1", "30", "0.1"),
            ("dob", "1", "completed", "1", "30", "0.1"),
            ("dob", "1", "completed", "1", "30", "0.1"),
            ("dob", "0", "completed", "0", "35", "0.02"), // safe hold
            ("dob", "0", "completed", "0", "49.9", "0.29"), // safe hold
            ("dob", "0", "completed", "0", "35", ""),     // never touched: not a hold
            ("dob", "0", "completed", "1", "35", "0.02"), // a success is not a hold
            ("dob", "", "completed", "1", "35", "0.02"),  // feasibility unknown: neither
        ];
        let rows = runs
            .iter()
            .enumerate()
            .map(|(i, (c, f, o, ok, tilt, pad))| {
                let mut r = vec![i.to_string(), "0".into(), i.to_string(), c.to_string()];
                r.extend(["1".to_string(), o.to_string()]);
                for m in METRIC_COLUMNS {
                    r.push(match m {
                        "feasible" => f.to_string(),
                        "success" => ok.to_string(),
                        "max_tilt_deg" => tilt.to_string(),
                        "max_pad_distance_m" => pad.to_string(),
                        _ => "0.5".into(),
                    });
                }
                r
            })
            .collect();
        let g = summarize(&RunsTable { header, rows }, &[]).unwrap();
        assert_eq!((g[0].controller.as_str(), g[1].controller.as_str()), ("pd", "dob"));
        assert_eq!((g[0].feasible_runs, g[0].feasible_successes), (3, 1));
        assert_eq!((g[0].infeasible_runs, g[0].infeasible_safe_holds), (4, 1));
        assert_eq!(g[0].feasible_success_rate(), Some(1.0 / 3.0));
        assert_eq!(g[0].infeasible_safe_hold_rate(), Some(0.25));
        assert_eq!((g[1].feasible_runs, g[1].feasible_successes), (3, 3));
        assert_eq!((g[1].infeasible_runs, g[1].infeasible_safe_holds), (4, 2));
        assert_eq!(g[1].infeasible_safe_hold_rate(), Some(0.5));
        assert_eq!((g[1].runs, g[1].successes), (8, 5));
        let md = to_markdown(&g, &[], &[]);
        assert!(md.contains("| pd | 7 | 14.3 % (1/7) | 33.3 % (1/3) | 25.0 % (1/4) |"), "{md}");
        assert!(md.contains("| dob | 8 | 62.5 % (5/8) | 100.0 % (3/3) | 50.0 % (2/4) |"), "{md}");
        let csv = to_csv(&g, &[]);
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("pd,7,0.14285714285714285,0.3333333333333333,0.25,"),
            "{csv}"
        );
    }
}
