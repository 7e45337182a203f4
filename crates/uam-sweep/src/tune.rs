//! `uam tune`: a controller's exposed gains searched within stated bounds, for the best score over
//! training scenarios and noise seeds; the result is a controller-gains file
//! ([`uam_run::controller_file`]).
//!
//! **Objective** (minimized; the mean over the training runs of each run's cost):
//! - a run that meets the success criteria ([`crate::metrics::is_success`], the criteria of
//!   docs/RESULTS.md) costs `min(tracking_rms_m / 0.2 m, 1) + min(max_tilt_deg / 50 deg, 1)`,
//!   in `[0, 2]`: tracking first, then the peak tilt, each scaled by its success bound;
//! - a run that fails costs [`FAIL_COST`] plus how far it fell short, each term in `[0, 1]`: the
//!   part of the duration not flown, the tilt over 50 deg (per 20 deg), the structure's missing
//!   motion (per the criterion: 0.3 m, 15 deg; a wall: no contact), the contact missing under 80 %.
//!
//! A failure costs more than any success can (`FAIL_COST` > 2 + 4 per run), so with `n` training
//! runs one more success always lowers the mean (success first, for up to
//! `FAIL_COST / 6` runs, [`MAX_RUNS_PER_CANDIDATE`]); the shortfall terms give the search a slope
//! while every candidate still fails (a baseline at the shared calibration fails every cart).
//!
//! **Search**: argmin's particle swarm (inertia 1/(2 ln 2), cognitive and social 1/2 + ln 2) in
//! the unit box of the gains' coordinates (log scale for a gain whose bounds span a factor of 4 or
//! more with a positive lower bound, linear otherwise). Particle 0 starts at the shared
//! calibration (clamped into the bounds), so the result is never worse on the training runs than
//! the calibration; the others start uniformly at random. Each candidate's gains are rounded to 4
//! significant digits before they run, so the file holds exactly the gains that were scored.
//! Everything random comes from one Xoshiro256++ generator seeded by the tune's seed; the runs of
//! one swarm step run in parallel (rayon) and are collected in order, so the same inputs and seed
//! give the same file on any number of threads.
//!
//! **Budget**: in runs. Each candidate costs `scenarios x seeds` runs; the swarm has
//! `min(12, candidates)` particles and runs `candidates / particles - 1` steps after the first
//! evaluation. Runs left over (fewer than a whole step) are not spent.

use crate::metrics::{RunMetrics, run_metrics};
use crate::spec::SuccessCriteria;
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;
use std::sync::Mutex;
use uam_run::controller_file::ControllerFile;
use uam_run::runner;
use uam_run::scenario::{ControllerName, Scenario};

/// Cost of a failed run before its shortfall terms.
pub const FAIL_COST: f64 = 1000.0;
/// Most runs per candidate for which one more success always lowers the objective.
pub const MAX_RUNS_PER_CANDIDATE: usize = 166;
/// Largest swarm.
pub const MAX_PARTICLES: usize = 10;

/// One searchable gain: a field of `uam_control::ControllerConfig`, scalar or some components of
/// an array (tied: all get the same value), with its bounds and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// Dotted path under `[controller_config]`, e.g. `attitude.rate_ki_per_s2`.
    pub path: &'static str,
    /// Components of an array field set to the value (empty: a scalar).
    pub components: &'static [usize],
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// The physical reason for the bounds.
    pub why: &'static str,
}

impl Gain {
    /// The name used on the command line and in files: the path, with `[0,1]` for tied components.
    pub fn name(&self) -> String {
        if self.components.is_empty() {
            self.path.to_string()
        } else {
            let c: Vec<String> = self.components.iter().map(|i| i.to_string()).collect();
            format!("{}[{}]", self.path, c.join(","))
        }
    }

    fn log_scale(&self) -> bool {
        self.low > 0.0 && self.high >= 4.0 * self.low
    }

    /// The gain at unit coordinate `u` in `[0, 1]`, rounded to 4 significant digits.
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let x = if self.log_scale() {
            (self.low.ln() + u * (self.high.ln() - self.low.ln())).exp()
        } else {
            self.low + u * (self.high - self.low)
        };
        round4(x).clamp(self.low, self.high)
    }

    /// The unit coordinate of `x` (clamped into the bounds).
    pub fn unit(&self, x: f64) -> f64 {
        let x = x.clamp(self.low, self.high);
        let u = if self.log_scale() {
            (x.ln() - self.low.ln()) / (self.high.ln() - self.low.ln())
        } else {
            (x - self.low) / (self.high - self.low)
        };
        u.clamp(0.0, 1.0)
    }
}

fn round4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32 - 3;
    let s = 10f64.powi(-e);
    (x * s).round() / s
}

const RP: &[usize] = &[0, 1];

/// The attitude P-PID's roll/pitch gains: every variant flies them (the DOB variants add the
/// attitude DOB on top).
fn attitude_gains() -> Vec<Gain> {
    vec![
        Gain {
            path: "attitude.kp_per_s",
            components: RP,
            low: 3.0,
            high: 12.0,
            why: "attitude loop bandwidth: above half the calibration's 6 1/s it still outruns the \
                  position loop; at most 12 1/s keeps it a third of the slowest rate loop below",
        },
        Gain {
            path: "attitude.rate_kp_per_s",
            components: RP,
            low: 10.0,
            high: 40.0,
            why: "rate loop bandwidth: 40 1/s is about the rotors' 30 ms lag (33 rad/s), past which \
                  the lag's phase makes the loop ring",
        },
        Gain {
            path: "attitude.rate_ki_per_s2",
            components: RP,
            low: 0.0,
            high: 60.0,
            why: "integral action against the contact's pitching moment: up to 3 times the loop's \
                  own bandwidth product (rate P 20 x attitude P 6 / 2)",
        },
        Gain {
            path: "attitude.rate_integral_limit_rad_s2",
            components: &[],
            low: 10.0,
            high: 300.0,
            why: "how much moment the integral may hold: 300 rad/s^2 (9 N m on J = 0.03 kg m^2) is \
                  the attitude DOB's bound in the shared calibration, so a baseline gets the same \
                  authority as the observer",
        },
    ]
}

fn horizontal_pd_gains() -> Vec<Gain> {
    vec![
        Gain {
            path: "horizontal.kp_per_s2",
            components: &[],
            low: 1.0,
            high: 16.0,
            why: "position stiffness: at 16 1/s^2 (4 rad/s) the position loop stays a third under \
                  the attitude loop's bandwidth (12 1/s at most)",
        },
        Gain {
            path: "horizontal.kd_per_s",
            components: &[],
            low: 1.0,
            high: 10.0,
            why: "damping: ratio 0.125 to 5 over the stiffness range",
        },
    ]
}

/// The gains `uam tune` searches for a variant: the ones the variant flies (no gain of a loop the
/// variant lacks), the reference generator and safety envelope kept (equal terms).
pub fn search_space(v: ControllerName) -> Vec<Gain> {
    let mut g = attitude_gains();
    match v {
        ControllerName::Pid => g.extend([
            Gain {
                path: "pid.pos_kp_per_s",
                components: RP,
                low: 0.5,
                high: 4.0,
                why: "position P: velocity setpoint per metre; 4 1/s keeps it a third under the \
                      velocity loop's fastest 12 1/s",
            },
            Gain {
                path: "pid.vel_kp_per_s",
                components: RP,
                low: 1.0,
                high: 12.0,
                why: "velocity P: up to a third of the attitude loop's 36 1/s fastest",
            },
            Gain {
                path: "pid.vel_ki_per_s2",
                components: RP,
                low: 0.0,
                high: 10.0,
                why: "velocity I: the push is a steady force the integral must build",
            },
            Gain {
                path: "pid.integral_limit_m_s2",
                components: &[],
                low: 4.0,
                high: 12.0,
                why: "the push the integral may hold: 12 m/s^2 is the horizontal DOB's bound \
                      (Pi_u) in the shared calibration, the same authority",
            },
        ]),
        _ => g.extend(horizontal_pd_gains()),
    }
    if v.has_fully_actuated_dob() {
        g.push(Gain {
            path: "dob.eps_f_s",
            components: &[],
            low: 0.01,
            high: 0.1,
            why: "attitude Q-filter: 10 ms is 2.5 attitude periods (4 ms), 0.1 s leaves the \
                  contact moment mostly to the P-PID",
        });
    }
    if v.has_horizontal_dob() {
        g.push(Gain {
            path: "dob.eps_u_s",
            components: &[],
            low: 0.1,
            high: 0.4,
            why: "horizontal Q-filter: docs/CONTROLLER.md's 0.1-0.3 s and a little slower; below \
                  0.1 s it meets the attitude loop's lag (docs/RESULTS.md, Theorem 1)",
        });
    }
    g
}

/// Applies `bounds` (`(name, low, high)`) to `space`; errors name the gain.
pub fn with_bounds(
    mut space: Vec<Gain>,
    bounds: &[(String, f64, f64)],
) -> Result<Vec<Gain>, String> {
    for (name, low, high) in bounds {
        let names: Vec<String> = space.iter().map(Gain::name).collect();
        let Some(g) = space.iter_mut().find(|g| &g.name() == name || g.path == name) else {
            return Err(format!(
                "--bound {name}: not a gain this controller exposes (allowed: {})",
                names.join(", ")
            ));
        };
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(format!("--bound {name}={low}:{high}: allowed: finite LOW < HIGH"));
        }
        g.low = *low;
        g.high = *high;
    }
    Ok(space)
}

/// Checks each gain's bounds lie in the configuration's valid range: the calibration with the gain
/// at its low and at its high bound must validate. Errors name the gain and the range.
pub fn check_bounds(v: ControllerName, space: &[Gain]) -> Result<(), String> {
    let base = calibrated(v, space);
    for (i, g) in space.iter().enumerate() {
        for (which, x) in [("low", g.low), ("high", g.high)] {
            let mut vals = base.clone();
            vals[i] = x;
            if let Err(e) = ControllerFile::new(v, gains_table(v, space, &vals), None) {
                return Err(format!(
                    "{}: the {which} bound {x} is outside the gain's valid range: {e}",
                    g.name()
                ));
            }
        }
    }
    Ok(())
}

/// The shared calibration's value of each gain (its first component).
pub fn calibrated(_v: ControllerName, space: &[Gain]) -> Vec<f64> {
    let cal = toml::Table::try_from(uam_run::calibration::controller_config()).unwrap_or_default();
    space
        .iter()
        .map(|g| {
            let v = lookup(&cal, g.path);
            match v {
                Some(toml::Value::Array(a)) => {
                    a.get(g.components.first().copied().unwrap_or(0)).and_then(as_f64)
                }
                Some(x) => as_f64(x),
                None => None,
            }
            .unwrap_or(g.low)
        })
        .collect()
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn lookup<'a>(t: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut cur = t.get(parts.next()?)?;
    for p in parts {
        cur = cur.as_table()?.get(p)?;
    }
    Some(cur)
}

/// The `[controller_config]` table setting each gain of `space` to `values` (array fields: the
/// tied components set, the others from the shared calibration).
pub fn gains_table(_v: ControllerName, space: &[Gain], values: &[f64]) -> toml::Table {
    let cal = toml::Table::try_from(uam_run::calibration::controller_config()).unwrap_or_default();
    let mut out = toml::Table::new();
    for (g, &x) in space.iter().zip(values) {
        let (sec, key) = g.path.split_once('.').unwrap_or(("", g.path));
        let value = if g.components.is_empty() {
            toml::Value::Float(x)
        } else {
            let mut arr: Vec<toml::Value> = match out
                .get(sec)
                .and_then(|s| s.as_table())
                .and_then(|s| s.get(key))
                .or_else(|| lookup(&cal, g.path))
            {
                Some(toml::Value::Array(a)) => a.clone(),
                _ => Vec::new(),
            };
            for &c in g.components {
                if c < arr.len() {
                    arr[c] = toml::Value::Float(x);
                }
            }
            toml::Value::Array(arr)
        };
        let entry =
            out.entry(sec.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(t) = entry {
            t.insert(key.to_string(), value);
        }
    }
    out
}

/// The cost of one run (see the module's objective).
pub fn run_cost(m: &RunMetrics, duration_s: f64, c: &SuccessCriteria) -> f64 {
    let unit = |x: f64| if x.is_finite() { x.clamp(0.0, 1.0) } else { 1.0 };
    if m.success {
        return unit(m.tracking_rms_m / 0.2) + unit(m.max_tilt_deg / c.max_tilt_deg);
    }
    let time = unit(1.0 - m.sim_time_s / duration_s);
    let tilt = unit((m.max_tilt_deg - c.max_tilt_deg) / 20.0);
    let motion = match (m.structure_displacement_m, m.door_angle_deg) {
        (Some(d), _) => unit(1.0 - d / c.min_displacement_m),
        (None, Some(a)) => unit(1.0 - a / c.min_door_angle_deg),
        (None, None) => {
            if m.contact_fraction > 0.0 {
                0.0
            } else {
                1.0
            }
        }
    };
    let contact = unit((c.min_contact_fraction - m.contact_fraction) / c.min_contact_fraction);
    FAIL_COST + time + tilt + motion + contact
}

/// What to tune.
#[derive(Debug, Clone)]
pub struct TuneSpec {
    /// The variant.
    pub controller: ControllerName,
    /// Training scenarios (validated).
    pub scenarios: Vec<Scenario>,
    /// Noise seeds per scenario.
    pub seeds: u64,
    /// The tune's seed: the optimizer's generator and the training noise seeds.
    pub seed: u64,
    /// Budget in runs.
    pub budget_runs: u64,
    /// The gains searched, with their bounds.
    pub space: Vec<Gain>,
    /// Success criteria.
    pub success: SuccessCriteria,
}

/// The training noise seeds of scenario `s`: `derived_seed(seed, k)` for `k = 1..=K`, `seed` the
/// tune's, mixed with the scenario's own so two scenarios get different noise (never `k = 0`:
/// the scenario's own seed, which `uam compare` and `uam reproduce` judge on).
pub fn training_seeds(tune_seed: u64, scenario_seed: u64, k: u64) -> Vec<u64> {
    (1..=k)
        .map(|i| uam_run::seeds::derived_seed(tune_seed ^ scenario_seed.rotate_left(32), i))
        .collect()
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// Swarm step (0: the first evaluation).
    pub step: u64,
    /// Particle.
    pub particle: usize,
    /// Gain values (in the order of the space).
    pub values: Vec<f64>,
    /// Runs that met the criteria.
    pub successes: usize,
    /// Runs.
    pub runs: usize,
    /// Runs that reached the run-ending tilt.
    pub tilt_ended: usize,
    /// Largest tilt over the runs \[deg\].
    pub max_tilt_deg: f64,
    /// Per training scenario (in the spec's order): `(successes, runs ended by the tilt)`.
    pub per_scenario: Vec<(usize, usize)>,
    /// Objective.
    pub cost: f64,
}

/// The tune's result.
#[derive(Debug, Clone)]
pub struct TuneResult {
    /// Every candidate, in evaluation order.
    pub history: Vec<Evaluated>,
    /// Index of the best in `history` (lowest cost, earliest on ties).
    pub best: usize,
    /// The controller file of the best.
    pub file: ControllerFile,
    /// Particles and steps.
    pub particles: usize,
    /// Swarm steps after the first evaluation.
    pub steps: u64,
}

impl TuneSpec {
    /// Runs per candidate.
    pub fn runs_per_candidate(&self) -> u64 {
        self.scenarios.len() as u64 * self.seeds
    }

    /// `(particles, steps)` for the budget; errors when the budget buys fewer than two candidates.
    pub fn plan(&self) -> Result<(usize, u64), String> {
        let per = self.runs_per_candidate();
        if per == 0 {
            return Err("no training runs: give at least one scenario and --seeds 1".into());
        }
        if per as usize > MAX_RUNS_PER_CANDIDATE {
            return Err(format!(
                "{per} runs per candidate (scenarios x --seeds): allowed: at most {MAX_RUNS_PER_CANDIDATE} \
                 (success first in the objective)"
            ));
        }
        let candidates = self.budget_runs / per;
        if candidates < 2 {
            return Err(format!(
                "--budget {}: buys {candidates} candidate(s) of {per} runs; allowed: at least {} runs",
                self.budget_runs,
                2 * per
            ));
        }
        let particles = (candidates as usize / 4).clamp(2, MAX_PARTICLES);
        Ok((particles, candidates / particles as u64 - 1))
    }

    /// The runs of the candidate `values`, in order: `(scenario index, seed)`.
    fn jobs(&self) -> Vec<(usize, u64)> {
        let mut v = Vec::new();
        for (i, s) in self.scenarios.iter().enumerate() {
            for seed in training_seeds(self.seed, s.seed, self.seeds) {
                v.push((i, seed));
            }
        }
        v
    }

    fn run_one(&self, values: &[f64], scenario: usize, seed: u64) -> (f64, RunMetrics) {
        let base = &self.scenarios[scenario];
        let gains = gains_table(self.controller, &self.space, values);
        let mut s = Scenario { controller: self.controller, seed, ..base.clone() };
        match ControllerFile::new(self.controller, gains, None) {
            Ok(f) => s.set_controller_file(f),
            Err(_) => return (2.0 * FAIL_COST, invalid_metrics()),
        }
        let Ok(setup) = runner::prepare(&s) else { return (2.0 * FAIL_COST, invalid_metrics()) };
        let r = runner::run_setup(&setup, &mut |_| {});
        let m = run_metrics(&r.log, &r.summary, &self.success, None);
        (run_cost(&m, base.duration_s, &self.success), m)
    }

    /// Scores candidates (unit coordinates) in parallel; results in order.
    fn evaluate(
        &self,
        units: &[Vec<f64>],
        step: u64,
        on_run: &(dyn Fn() + Sync),
    ) -> Vec<Evaluated> {
        let jobs = self.jobs();
        let values: Vec<Vec<f64>> = units
            .iter()
            .map(|u| self.space.iter().zip(u).map(|(g, &x)| g.at(x)).collect())
            .collect();
        let flat: Vec<(usize, usize, u64)> = (0..units.len())
            .flat_map(|c| jobs.iter().map(move |&(s, seed)| (c, s, seed)))
            .collect();
        let out: Vec<(f64, RunMetrics)> = flat
            .par_iter()
            .map(|&(c, s, seed)| {
                let r = self.run_one(&values[c], s, seed);
                on_run();
                r
            })
            .collect();
        let n = jobs.len();
        values
            .into_iter()
            .enumerate()
            .map(|(c, values)| {
                let rs = &out[c * n..(c + 1) * n];
                let per_scenario = (0..self.scenarios.len())
                    .map(|k| {
                        let mine = jobs.iter().zip(rs).filter(|((s, _), _)| *s == k);
                        mine.fold((0, 0), |(ok, tilt), (_, (_, m))| {
                            (ok + m.success as usize, tilt + m.outcome.starts_with("tilt") as usize)
                        })
                    })
                    .collect();
                Evaluated {
                    step,
                    particle: c,
                    values,
                    successes: rs.iter().filter(|(_, m)| m.success).count(),
                    runs: n,
                    tilt_ended: rs.iter().filter(|(_, m)| m.outcome.starts_with("tilt")).count(),
                    max_tilt_deg: rs.iter().map(|(_, m)| m.max_tilt_deg).fold(0.0, f64::max),
                    per_scenario,
                    cost: rs.iter().map(|(c, _)| c).sum::<f64>() / n as f64,
                }
            })
            .collect()
    }

    /// Runs the search. `on_run` is called after each simulated run (a progress bar).
    pub fn run(&self, on_run: &(dyn Fn() + Sync)) -> Result<TuneResult, String> {
        let (particles, steps) = self.plan()?;
        check_bounds(self.controller, &self.space)?;
        let dim = self.space.len();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let cal: Vec<f64> = calibrated(self.controller, &self.space)
            .iter()
            .zip(&self.space)
            .map(|(&x, g)| g.unit(x))
            .collect();
        let mut starts = vec![cal];
        for _ in 1..particles {
            starts.push((0..dim).map(|_| unit_f64(&mut rng)).collect());
        }
        let velocities: Vec<Vec<f64>> =
            (0..particles).map(|_| (0..dim).map(|_| unit_f64(&mut rng) - 0.5).collect()).collect();
        let first = self.evaluate(&starts, 0, on_run);
        let population: Vec<Particle<Vec<f64>, f64>> = starts
            .iter()
            .zip(velocities)
            .zip(&first)
            .map(|((p, v), e)| Particle::new(p.clone(), e.cost, v))
            .collect();
        let problem =
            SwarmProblem { spec: self, history: Mutex::new(first), step: Mutex::new(0), on_run };
        if steps > 0 {
            let solver = ParticleSwarm::new((vec![0.0; dim], vec![1.0; dim]), particles)
                .with_rng_generator(rng);
            let best = population
                .iter()
                .min_by(|a, b| a.cost.total_cmp(&b.cost))
                .cloned()
                .ok_or("empty swarm")?;
            Executor::new(&problem, solver)
                .configure(|s| {
                    s.population(population)
                        .individual(best.clone())
                        .cost(best.cost)
                        .max_iters(steps)
                })
                .timer(false)
                .run()
                .map_err(|e| format!("particle swarm: {e}"))?;
        }
        let history = problem.history.into_inner().map_err(|e| e.to_string())?;
        let best = history
            .iter()
            .enumerate()
            .min_by(|(i, a), (j, b)| a.cost.total_cmp(&b.cost).then(i.cmp(j)))
            .map(|(i, _)| i)
            .ok_or("no candidate evaluated")?;
        let gains = gains_table(self.controller, &self.space, &history[best].values);
        let file = ControllerFile::new(
            self.controller,
            gains,
            Some(self.record(&history, best, particles, steps)),
        )
        .map_err(|e| e.to_string())?;
        Ok(TuneResult { history, best, file, particles, steps })
    }

    /// The `[tuned]` table: what was searched, how, and what it found.
    fn record(&self, h: &[Evaluated], best: usize, particles: usize, steps: u64) -> toml::Table {
        let mut t = toml::Table::new();
        let s = |x: &str| toml::Value::String(x.to_string());
        let cal = &h[0];
        let b = &h[best];
        t.insert("objective".into(), s("mean over the training runs of the run cost: a success costs min(tracking_rms_m / 0.2, 1) + min(max_tilt_deg / 50, 1); a failure 1000 plus its shortfall (duration not flown, tilt over 50 deg per 20 deg, missing structure motion, missing contact; each in [0, 1]); uam_sweep::tune"));
        t.insert("optimizer".into(), s(&format!("argmin particle swarm, {particles} particles, {steps} steps after the first evaluation, particle 0 at the shared calibration")));
        t.insert("seed".into(), toml::Value::Integer(self.seed as i64));
        t.insert("budget_runs".into(), toml::Value::Integer(self.budget_runs as i64));
        t.insert("runs".into(), toml::Value::Integer(h.iter().map(|e| e.runs as i64).sum()));
        t.insert(
            "scenarios".into(),
            toml::Value::Array(self.scenarios.iter().map(|x| s(&x.name)).collect()),
        );
        t.insert("seeds_per_scenario".into(), toml::Value::Integer(self.seeds as i64));
        let mut bounds = toml::Table::new();
        for g in &self.space {
            bounds.insert(
                g.name(),
                toml::Value::Array(vec![toml::Value::Float(g.low), toml::Value::Float(g.high)]),
            );
        }
        t.insert("bounds".into(), toml::Value::Table(bounds));
        let score = |e: &Evaluated| {
            let mut x = toml::Table::new();
            x.insert("successes".into(), toml::Value::Integer(e.successes as i64));
            x.insert("runs".into(), toml::Value::Integer(e.runs as i64));
            x.insert("tilt_ended".into(), toml::Value::Integer(e.tilt_ended as i64));
            x.insert("max_tilt_deg".into(), toml::Value::Float(round4(e.max_tilt_deg)));
            x.insert("cost".into(), toml::Value::Float(round4(e.cost)));
            toml::Value::Table(x)
        };
        t.insert("best".into(), score(b));
        t.insert("calibration".into(), score(cal));
        t
    }
}

/// A uniform number in `[0, 1)` from the top 53 bits of the generator's next word.
fn unit_f64(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn invalid_metrics() -> RunMetrics {
    RunMetrics {
        outcome: "invalid gains".into(),
        success: false,
        tracking_rms_m: 0.0,
        lateral_rms_m: None,
        max_tilt_deg: 0.0,
        peak_pitch_deg: 0.0,
        time_to_move_s: None,
        structure_displacement_m: None,
        door_angle_deg: None,
        contact_fraction: 0.0,
        max_contact_force_n: 0.0,
        theorem1_deviation_m: None,
        sim_time_s: 0.0,
        max_pad_distance_m: None,
        feasible: None,
    }
}

/// The swarm's cost function: every candidate of a step scored at once ([`TuneSpec::evaluate`]).
struct SwarmProblem<'a> {
    spec: &'a TuneSpec,
    history: Mutex<Vec<Evaluated>>,
    step: Mutex<u64>,
    on_run: &'a (dyn Fn() + Sync),
}

impl CostFunction for &SwarmProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(self.bulk_cost(std::slice::from_ref(p))?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
        f64: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        let step = {
            let mut s = self.step.lock().map_err(|e| argmin::core::Error::msg(e.to_string()))?;
            *s += 1;
            *s
        };
        let units: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let ev = self.spec.evaluate(&units, step, self.on_run);
        let costs = ev.iter().map(|e| e.cost).collect();
        self.history.lock().map_err(|e| argmin::core::Error::msg(e.to_string()))?.extend(ev);
        Ok(costs)
    }
}

/// The search history as CSV: one row per candidate (step, particle, each gain, successes, runs,
/// runs ended by the tilt, largest tilt, cost, then successes and tilt-ended runs per scenario,
/// `names` in the spec's order).
pub fn history_csv(space: &[Gain], names: &[String], h: &[Evaluated]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["step".to_string(), "particle".to_string()];
    head.extend(space.iter().map(Gain::name));
    head.extend(["successes", "runs", "tilt_ended", "max_tilt_deg", "cost"].map(String::from));
    for n in names {
        head.push(format!("{n}:successes"));
        head.push(format!("{n}:tilt_ended"));
    }
    let _ = w.write_record(&head);
    for e in h {
        let mut r = vec![e.step.to_string(), e.particle.to_string()];
        r.extend(e.values.iter().map(|v| v.to_string()));
        r.extend([
            e.successes.to_string(),
            e.runs.to_string(),
            e.tilt_ended.to_string(),
            format!("{:.3}", e.max_tilt_deg),
            format!("{:.6}", e.cost),
        ]);
        for (ok, tilt) in &e.per_scenario {
            r.push(ok.to_string());
            r.push(tilt.to_string());
        }
        let _ = w.write_record(&r);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(success: bool) -> RunMetrics {
        RunMetrics { success, sim_time_s: 10.0, contact_fraction: 1.0, ..invalid_metrics() }
    }

    /// Success first: the worst success costs less than the best failure; among failures, one that
    /// flew longer and moved the structure farther costs less.
    #[test]
    fn a_success_always_beats_a_failure() {
        let c = SuccessCriteria::default();
        let worst_ok = RunMetrics { tracking_rms_m: 9.0, max_tilt_deg: 49.9, ..metrics(true) };
        let best_fail = RunMetrics { structure_displacement_m: Some(1.0), ..metrics(false) };
        assert!(run_cost(&worst_ok, 10.0, &c) <= 2.0);
        assert!(run_cost(&best_fail, 10.0, &c) >= FAIL_COST);
        let early = RunMetrics {
            sim_time_s: 4.0,
            max_tilt_deg: 70.0,
            structure_displacement_m: Some(0.05),
            ..metrics(false)
        };
        let later = RunMetrics {
            sim_time_s: 8.0,
            max_tilt_deg: 70.0,
            structure_displacement_m: Some(0.05),
            ..metrics(false)
        };
        assert!(run_cost(&later, 10.0, &c) < run_cost(&early, 10.0, &c));
        // Mean of n runs: k + 1 successes always below k, for n up to MAX_RUNS_PER_CANDIDATE.
        let n = MAX_RUNS_PER_CANDIDATE as f64;
        let fail_max = FAIL_COST + 4.0;
        for k in [0.0, 1.0, n - 1.0] {
            let more = ((k + 1.0) * 2.0 + (n - k - 1.0) * fail_max) / n;
            let fewer = (n - k) * FAIL_COST / n;
            assert!(more < fewer, "k = {k}");
        }
    }

    #[test]
    fn coordinates_round_trip_within_bounds() {
        for v in ControllerName::ALL {
            for g in search_space(v) {
                assert!(g.low < g.high, "{}", g.name());
                for u in [0.0, 0.25, 0.5, 1.0] {
                    let x = g.at(u);
                    assert!(x >= g.low && x <= g.high, "{} at {u}: {x}", g.name());
                    assert!((g.unit(x) - u).abs() < 1e-3, "{} at {u}", g.name());
                }
            }
            // Every shipped bound is inside the configuration's valid range.
            check_bounds(v, &search_space(v)).unwrap();
        }
        assert_eq!(round4(12.3456), 12.35);
        assert_eq!(round4(0.0123456), 0.01235);
    }

    #[test]
    fn each_variant_searches_only_the_loops_it_flies() {
        let names = |v| search_space(v).iter().map(Gain::name).collect::<Vec<_>>();
        assert!(names(ControllerName::Pid).iter().any(|n| n.starts_with("pid.")));
        assert!(
            !names(ControllerName::Pid)
                .iter()
                .any(|n| n.starts_with("horizontal.") || n.starts_with("dob."))
        );
        assert!(
            !names(ControllerName::Pd)
                .iter()
                .any(|n| n.starts_with("pid.") || n.starts_with("dob."))
        );
        assert!(names(ControllerName::DobF).contains(&"dob.eps_f_s".to_string()));
        assert!(!names(ControllerName::DobF).contains(&"dob.eps_u_s".to_string()));
        assert!(names(ControllerName::Dob).contains(&"dob.eps_u_s".to_string()));
    }

    /// A bound outside the valid range is refused, naming the gain; an unknown gain too.
    #[test]
    fn bad_bounds_name_the_gain() {
        let v = ControllerName::Pid;
        let s = with_bounds(search_space(v), &[("attitude.kp_per_s".into(), -1.0, 5.0)]).unwrap();
        let e = check_bounds(v, &s).unwrap_err();
        assert!(e.contains("attitude.kp_per_s[0,1]") && e.contains("low bound -1"), "{e}");
        let e =
            with_bounds(search_space(v), &[("horizontal.kp_per_s2".into(), 1.0, 5.0)]).unwrap_err();
        assert!(e.contains("horizontal.kp_per_s2") && e.contains("pid.vel_kp_per_s"), "{e}");
        let e = with_bounds(search_space(v), &[("pid.vel_kp_per_s".into(), 5.0, 1.0)]).unwrap_err();
        assert!(e.contains("LOW < HIGH"), "{e}");
    }

    /// The gains table sets the tied components and keeps the others at the calibration.
    #[test]
    fn gains_table_ties_roll_and_pitch() {
        let v = ControllerName::Pd;
        let space = search_space(v);
        let mut vals = calibrated(v, &space);
        vals[0] = 9.0;
        let t = gains_table(v, &space, &vals);
        let f = ControllerFile::new(v, t, None).unwrap();
        let c = f.config().unwrap();
        let cal = uam_run::calibration::controller_config();
        assert_eq!(c.attitude.kp_per_s, [9.0, 9.0, cal.attitude.kp_per_s[2]]);
        assert_eq!(c.horizontal, cal.horizontal);
    }

    /// The same spec and seed give the same history and file on 1 and 2 threads; the calibration
    /// is particle 0 of step 0; every candidate stays in its bounds; the best is the lowest cost.
    #[test]
    fn a_tune_is_deterministic_and_stays_in_bounds() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/cart-42kg.toml");
        let mut s = Scenario::from_file(path.as_ref()).unwrap();
        s.duration_s = 1.0;
        let spec = TuneSpec {
            controller: ControllerName::Pd,
            scenarios: vec![s],
            seeds: 1,
            seed: 3,
            budget_runs: 8,
            space: search_space(ControllerName::Pd),
            success: SuccessCriteria::default(),
        };
        assert_eq!(spec.plan().unwrap(), (2, 3));
        let on = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| spec.run(&|| {}).unwrap())
        };
        let (a, b) = (on(1), on(2));
        assert_eq!(a.history, b.history);
        assert_eq!(a.file.to_toml_string(), b.file.to_toml_string());
        assert_eq!(a.history.len(), 8);
        let cal = calibrated(spec.controller, &spec.space);
        assert_eq!(
            a.history[0].values,
            cal.iter().zip(&spec.space).map(|(&x, g)| g.at(g.unit(x))).collect::<Vec<_>>()
        );
        for e in &a.history {
            for (g, &x) in spec.space.iter().zip(&e.values) {
                assert!(x >= g.low && x <= g.high, "{} = {x}", g.name());
            }
        }
        let min = a.history.iter().map(|e| e.cost).fold(f64::INFINITY, f64::min);
        assert_eq!(a.history[a.best].cost, min);
        // The file holds the best candidate's gains.
        let c = a.file.config().unwrap();
        assert_eq!(c.horizontal.kp_per_s2, a.history[a.best].values[4]);
    }
}
