//! The paper's observations over many noise seeds (`uam reproduce --seeds N`).
//!
//! Seed set `i` runs every experiment with [`derived_seed`]`(scenario seed, i)` (set 0 is the
//! scenario's own seed) and checks the observations of [`crate::report::observations`] on those
//! runs; [`rates`] gives each observation's pass rate over the sets and the spread (median, 5 %,
//! 95 %) of the number it tests ([`observation_value`]).

use crate::metrics::Summary;
use crate::report::Observation;
use std::fmt::Write;

/// The seed of set `i` derived from a scenario's seed: `seed` itself for `i = 0`, else a
/// SplitMix64 mix of `seed` and `i` (well spread, never a small neighbour of a shipped seed).
pub fn derived_seed(seed: u64, i: u64) -> u64 {
    if i == 0 {
        return seed;
    }
    let mut z = seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The number an observation tests, from the summary of its experiment (the first one named in
/// `experiment`); `None` for pass/fail-only observations.
pub fn observation_value(o: &Observation, runs: &[(&str, &Summary)]) -> Option<f64> {
    let id = o.experiment.split_whitespace().next()?;
    let s = runs.iter().find(|(n, _)| *n == id)?.1;
    let p = o.paper.as_str();
    if p.starts_with("tilt and tilt reference") {
        Some(s.max_tilt_deg)
    } else if p.starts_with("arm joints") {
        Some(s.arm_tracking_max_deg)
    } else if p.starts_with("the end-effector stays in contact") {
        Some(s.contact_fraction)
    } else if p.starts_with("contact held stably") {
        s.pe_x_std_late_m.map(|v| v * 100.0)
    } else if p.starts_with("pitch over 30") || p.starts_with("slightly higher peak pitch") {
        Some(s.peak_pitch_deg)
    } else if p.starts_with("pitch reference 0 -> 20")
        || p.starts_with("slower 0 -> 20")
    {
        s.time_to_pitch_ref_20deg_s
    } else if p.starts_with("the cart moves") {
        s.time_to_move_0p3m_s
    } else if p.starts_with("penetrating reference") || p.starts_with("only a little penetrating") {
        Some(s.max_delta_m * 100.0)
    } else if p.starts_with("penetration starts to fall") {
        s.delta_peak_after_contact_s
    } else if p.starts_with("door opens") {
        s.time_to_open_15deg_s
    } else if p.starts_with("the 85 cm door needs more force") {
        s.mean_push_force_moving_n
    } else if p.starts_with("a second pitch-reference build-up") {
        Some(f64::from(s.pitch_ref_buildups))
    } else {
        None
    }
}

/// The unit of [`observation_value`] for a paper text.
fn value_unit(paper: &str) -> &'static str {
    if paper.starts_with("the end-effector stays in contact") {
        "(fraction)"
    } else if paper.starts_with("contact held stably")
        || paper.contains("penetrating reference")
    {
        "cm"
    } else if paper.starts_with("tilt")
        || paper.starts_with("arm")
        || paper.starts_with("pitch over")
        || paper.starts_with("slightly higher")
    {
        "deg"
    } else if paper.contains("force") {
        "N"
    } else if paper.contains("build-up") {
        ""
    } else {
        "s"
    }
}

/// One observation over the seed sets.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationRate {
    /// Experiment id (or pair).
    pub experiment: String,
    /// The paper's words.
    pub paper: String,
    /// The test.
    pub criterion: String,
    /// Sets on which it passed.
    pub passed: usize,
    /// Sets checked.
    pub total: usize,
    /// The tested number on every set where it exists.
    pub values: Vec<f64>,
}

impl ObservationRate {
    /// `passed / total`.
    pub fn rate(&self) -> f64 {
        if self.total == 0 { 0.0 } else { self.passed as f64 / self.total as f64 }
    }
    /// `(5 %, median, 95 %)` of the values (nearest rank), if any.
    pub fn spread(&self) -> Option<(f64, f64, f64)> {
        let mut v = self.values.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        Some((q(0.05), q(0.5), q(0.95)))
    }
}

/// Pass rates over seed sets: `sets[i]` are the observations of set `i` with the summaries they
/// were computed from.
pub fn rates(sets: &[(Vec<Observation>, Vec<(&str, &Summary)>)]) -> Vec<ObservationRate> {
    let mut out: Vec<ObservationRate> = Vec::new();
    for (obs, runs) in sets {
        for o in obs {
            let i = match out
                .iter()
                .position(|r| r.experiment == o.experiment && r.paper == o.paper)
            {
                Some(i) => i,
                None => {
                    out.push(ObservationRate {
                        experiment: o.experiment.clone(),
                        paper: o.paper.clone(),
                        criterion: o.criterion.clone(),
                        passed: 0,
                        total: 0,
                        values: Vec::new(),
                    });
                    out.len() - 1
                }
            };
            let r = &mut out[i];
            r.total += 1;
            r.passed += usize::from(o.pass);
            if let Some(v) = observation_value(o, runs).filter(|v| v.is_finite()) {
                r.values.push(v);
            }
        }
    }
    out
}

/// The `report.md` section of the rates.
pub fn render_rates_markdown(rates: &[ObservationRate], header: &str, min_rate: f64) -> String {
    let mut s = String::new();
    let below = rates.iter().filter(|r| r.rate() < min_rate).count();
    let n = rates.iter().map(|r| r.total).max().unwrap_or(0);
    let _ = writeln!(s, "# Reproduction of Lee et al., RA-L 2021: observations over {n} seeds\n");
    let _ = writeln!(s, "{header}\n");
    let _ = writeln!(
        s,
        "**{} of {} observations pass in at least {:.0} % of the seeds.**\n",
        rates.len() - below,
        rates.len(),
        100.0 * min_rate
    );
    let _ = writeln!(
        s,
        "| experiment | paper's observation | test | pass rate | measured: median (5 %-95 %) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for r in rates {
        let cell = |t: &str| t.replace('|', "\\|");
        let spread = r
            .spread()
            .map(|(lo, med, hi)| {
                format!("{med:.3} ({lo:.3}-{hi:.3}) {}", value_unit(&r.paper)).trim_end().to_string()
            })
            .unwrap_or_else(|| "-".into());
        let mark = if r.rate() < min_rate { " **below**" } else { "" };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}/{} ({:.0} %){mark} | {spread} |",
            cell(&r.experiment),
            cell(&r.paper),
            cell(&r.criterion),
            r.passed,
            r.total,
            100.0 * r.rate()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_zero_is_the_scenario_seed_and_derived_seeds_differ() {
        assert_eq!(derived_seed(7, 0), 7);
        let v: Vec<u64> = (0..200).map(|i| derived_seed(1, i)).collect();
        let mut u = v.clone();
        u.sort_unstable();
        u.dedup();
        assert_eq!(u.len(), v.len());
        assert!(v[1..].iter().all(|&s| s > 1000), "derived seeds are not small neighbours");
    }

    #[test]
    fn rates_count_passes_and_spread_is_nearest_rank() {
        let o = |pass: bool| Observation {
            experiment: "wall".into(),
            paper: "p".into(),
            criterion: "c".into(),
            measured: String::new(),
            pass,
        };
        let sets: Vec<(Vec<Observation>, Vec<(&str, &Summary)>)> =
            (0..20).map(|i| (vec![o(i != 3)], vec![])).collect();
        let r = rates(&sets);
        assert_eq!((r[0].passed, r[0].total), (19, 20));
        assert!((r[0].rate() - 0.95).abs() < 1e-12);
        let r = ObservationRate { values: (1..=21).map(f64::from).collect(), ..r[0].clone() };
        assert_eq!(r.spread(), Some((2.0, 11.0, 20.0)));
        let md = render_rates_markdown(&[r], "h", 0.95);
        assert!(md.contains("19/20 (95 %)") && !md.contains("below"));
    }
}
