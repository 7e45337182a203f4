//! Monte Carlo and grid sweeps over scenario, robot and controller parameters (`uam sweep`).
//!
//! A sweep file ([`spec`]) names a scenario, the controllers, parameters drawn from distributions
//! ([`dist`]) and parameters stepped over a grid, each by its path in the scenario or robot tree
//! ([`path`], [`space`]). Every run is set up from its index and the sweep seed alone
//! ([`SweepSpec::plan`]), so the rows of `runs.csv` ([`table`]) are the same for any number of
//! threads, and a shard `K/N` ([`Shard`]) runs the indices `i % N == K - 1`: the union of the
//! shards, merged with [`RunsTable::merge`], equals the unsharded sweep row for row. [`summary`]
//! gives success rates and metric quantiles per grid point and controller; [`theorem1`] scores the
//! deviation from the nominal closed loop (7). [`shards`] records which sweep, `uam` version and
//! shard a folder holds, and checks shards before they are merged (docs/CLUSTER.md); [`cluster`]
//! finds a shard in a scheduler's environment and writes a Slurm job array's scripts.

pub mod cluster;
pub mod compare;
pub mod dist;
pub mod feasibility;
pub mod metrics;
pub mod path;
pub mod run;
pub mod shards;
pub mod space;
pub mod spec;
pub mod summary;
pub mod table;
pub mod theorem1;
pub mod tune;

pub use metrics::{METRIC_COLUMNS, NominalLoop, RunMetrics, run_metrics};
pub use run::{planned_setup, run_planned};
pub use spec::{RunPlan, Shard, SuccessCriteria, SweepSpec};
pub use table::RunsTable;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// `sweep.json`: what a sweep's output folder holds, so shards can be checked and merged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Sweep name.
    pub name: String,
    /// The sweep file.
    pub sweep_file: String,
    /// The sweep's seed.
    pub seed: u64,
    /// Runs of the whole sweep.
    pub total_runs: u64,
    /// The shard in this folder, `K/N` (`1/1` for the whole sweep or a merge).
    pub shard: String,
    /// Grid axis names (columns of `runs.csv`).
    pub grid_axes: Vec<String>,
    /// Controllers.
    pub controllers: Vec<String>,
    /// The figure to draw.
    pub plot: Option<spec::PlotSpec>,
    /// The `uam` version that wrote the folder (empty: written before shards recorded it).
    #[serde(default)]
    pub uam_version: String,
    /// SHA-256 of the files the runs were set up from: the sweep file, its scenario and robot
    /// (empty: written before shards recorded them).
    #[serde(default)]
    pub inputs: Vec<shards::InputHash>,
}

impl SweepMeta {
    /// The meta of a sweep run as `shard`, with the hashes of its files as they are now.
    pub fn of(spec: &SweepSpec, shard: Shard) -> Result<Self, String> {
        Ok(SweepMeta {
            name: spec.name.clone(),
            sweep_file: spec.file.display().to_string(),
            seed: spec.seed,
            total_runs: spec.total_runs(),
            shard: shard.to_string(),
            grid_axes: spec.grid.iter().map(|a| a.name.clone()).collect(),
            controllers: spec.controllers.iter().map(|c| c.as_str().to_string()).collect(),
            plot: spec.plot.clone(),
            uam_version: shards::UAM_VERSION.to_string(),
            inputs: shards::input_hashes(spec)?,
        })
    }

    /// Whether two metas describe the same sweep: all but the shard and the files' paths (the
    /// files' hashes and the `uam` version included).
    pub fn same_sweep(&self, other: &SweepMeta) -> bool {
        let strip = |m: &SweepMeta| SweepMeta {
            shard: String::new(),
            sweep_file: String::new(),
            inputs: m
                .inputs
                .iter()
                .map(|h| shards::InputHash { path: String::new(), ..h.clone() })
                .collect(),
            ..m.clone()
        };
        strip(self) == strip(other)
    }
}

/// Runs the shard's runs on `jobs` threads (0: rayon's default) with `run`, calling `on_done`
/// after each; returns the rows sorted by run index. The rows do not depend on `jobs`.
pub fn execute<F>(
    spec: &SweepSpec,
    shard: Shard,
    jobs: usize,
    run: F,
    on_done: &(dyn Fn() + Sync),
) -> Result<RunsTable, String>
where
    F: Fn(&SweepSpec, &RunPlan) -> Result<RunMetrics, String> + Sync,
{
    let indices = shard.indices(spec.total_runs());
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(jobs).build().map_err(|e| e.to_string())?;
    let rows: Vec<Vec<String>> = pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let plan = spec.plan(i);
                let r = run(spec, &plan);
                on_done();
                table::row(&plan, &r)
            })
            .collect()
    });
    Ok(RunsTable { header: table::header(spec), rows })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A scratch folder with a robot, a cart scenario and a sweep file.
    pub(crate) struct Dir(pub(crate) PathBuf);
    impl Dir {
        pub(crate) fn new(sweep: &str) -> Self {
            use std::sync::atomic::{AtomicU32, Ordering};
            static N: AtomicU32 = AtomicU32::new(0);
            let p = std::env::temp_dir().join(format!(
                "uam-sweep-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            std::fs::create_dir_all(&p).unwrap();
            let robot = std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../robots/s500-2dof.toml"
            ))
            .unwrap();
            std::fs::write(p.join("robot.toml"), robot).unwrap();
            std::fs::write(
                p.join("cart.toml"),
                "robot = \"robot.toml\"\nduration_s = 10.0\nseed = 1\ncontroller = \"dob\"\n[initial]\n\
                 position_m = [-0.8, 0.0, 1.0]\n[structure]\nkind = \"cart\"\nmass_kg = 42.0\nposition_m = [0.4, 0.0]\n",
            )
            .unwrap();
            std::fs::write(p.join("sweep.toml"), sweep).unwrap();
            Dir(p)
        }
        pub(crate) fn spec(&self) -> Result<SweepSpec, uam_run::LoadError> {
            SweepSpec::from_file(&self.0.join("sweep.toml"))
        }
    }
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    pub(crate) const SWEEP: &str = r#"
scenario = "cart.toml"
seed = 42
samples = 5
controllers = ["pd", "dob"]
[[set]]
path = "duration_s"
value = 2.0
[[param]]
path = "structure.mass_kg"
kind = "uniform"
low = 20.0
high = 60.0
[[param]]
path = "robot.base.mass_kg"
mode = "scale"
kind = "normal"
mean = 1.0
std = 0.1
min = 0.8
max = 1.2
[[param]]
path = "controller.dob.eps_u_s"
kind = "list"
values = [0.1, 0.2]
[[grid]]
name = "rate"
paths = ["timing.position_period_s", "sensors.mocap.rate_hz"]
values = [[0.02, 50.0], [0.01, 100.0]]
labels = ["50Hz", "100Hz"]
"#;

    /// A stand-in for the simulator: metrics that are a fixed function of the prepared scenario, so
    /// that any mix-up of plans, seeds or values between runs would change the rows.
    fn fake_run(spec: &SweepSpec, plan: &RunPlan) -> Result<RunMetrics, String> {
        let p = spec
            .space
            .prepare(&spec.assignments(plan), &plan.controller, plan.seed, "run")
            .map_err(|e| e.to_string())?;
        let s = &p.scenario;
        // The section's own `mass_kg` (a cart's), whatever the kind's section type.
        let mass = toml::Table::try_from(&s.structure)
            .ok()
            .and_then(|t| t.get("mass_kg").and_then(toml::Value::as_float))
            .unwrap_or(0.0);
        let robot_mass = p
            .robot_toml
            .as_ref()
            .map(|t| uam_model::RobotParams::from_toml_str(t).unwrap().base_mass_kg());
        Ok(RunMetrics {
            outcome: "completed".into(),
            success: mass < 40.0,
            tracking_rms_m: mass * 1e-3 + s.timing.position_period_s,
            lateral_rms_m: robot_mass,
            max_tilt_deg: (s.seed % 1000) as f64,
            peak_pitch_deg: s.duration_s,
            time_to_move_s: None,
            structure_displacement_m: Some(s.controller.as_str().len() as f64),
            door_angle_deg: None,
            contact_fraction: 1.0,
            max_contact_force_n: 0.0,
            theorem1_deviation_m: s
                .controller_config
                .get("dob")
                .map(|d| d["eps_u_s"].as_float().unwrap()),
            sim_time_s: s.duration_s,
            max_pad_distance_m: None,
            feasible: Some(mass < 40.0),
        })
    }

    /// A draw whose true robot cannot hover where the run starts (six times the base mass: beyond
    /// the rotors' thrust) is refused when the sweep file is read, and a draw that gets past that
    /// (the file's values are probed one at a time; here the plan is edited after the check) is a
    /// run that could not be set up (an `error:` row), not a panic of the runner
    /// (`runner::check_hover`; the fuzz test found the panic).
    #[test]
    fn a_true_robot_that_cannot_hover_is_a_setup_error_not_a_panic() {
        let d = Dir::new(
            "scenario = \"cart.toml\"\nseed = 1\nsamples = 1\ncontrollers = [\"dob\"]\n\
             [[set]]\npath = \"duration_s\"\nvalue = 1.0\n\
             [[param]]\npath = \"robot.base.mass_kg\"\nmode = \"scale\"\nkind = \"list\"\nvalues = [6.0]\n",
        );
        let e = d.spec().unwrap_err().to_string();
        assert!(e.contains("cannot hover"), "{e}");
        std::fs::write(
            d.0.join("sweep.toml"),
            std::fs::read_to_string(d.0.join("sweep.toml")).unwrap().replace("[6.0]", "[1.0]"),
        )
        .unwrap();
        let spec = d.spec().unwrap();
        let mut plan = spec.plan(0);
        plan.values[0] = toml::Value::Float(6.0);
        let e = run::run_planned(&spec, &plan).unwrap_err();
        assert!(e.contains("cannot hover"), "{e}");
    }

    #[test]
    fn plans_follow_the_index_layout_and_share_draws_across_controllers() {
        let d = Dir::new(SWEEP);
        let spec = d.spec().unwrap();
        assert_eq!(spec.total_runs(), 2 * 2 * 5);
        let p = spec.plan(13); // grid 1, controller 0 (pd), sample 3
        assert_eq!((p.grid_index, p.controller.as_str(), p.sample_index), (1, "pd", 3));
        assert_eq!(p.grid_labels, vec!["100Hz".to_string()]);
        let q = spec.plan(8); // grid 0, controller 1 (dob), sample 3
        assert_eq!((q.grid_index, q.controller.as_str(), q.sample_index), (0, "dob", 3));
        assert_eq!((p.seed, &p.values), (q.seed, &q.values), "paired draws");
        assert_ne!(spec.plan(0).values, spec.plan(1).values);
        let prepared =
            spec.space.prepare(&spec.assignments(&p), &p.controller, p.seed, "run").unwrap();
        assert_eq!(prepared.scenario.timing.position_period_s, 0.01);
        assert_eq!(prepared.scenario.sensors["mocap_structure"]["rate_hz"].as_float(), Some(100.0));
        assert_eq!(prepared.scenario.sensors["mocap_vehicle"]["rate_hz"].as_float(), Some(100.0));
        assert_eq!(prepared.scenario.duration_s, 2.0);
        let robot =
            uam_model::RobotParams::from_toml_str(prepared.robot_toml.as_ref().unwrap()).unwrap();
        let factor = p.values[1].as_float().unwrap();
        assert!((robot.base_mass_kg() - 2.3 * factor).abs() < 1e-12);
    }

    #[test]
    fn rows_do_not_depend_on_jobs_and_shards_union_to_the_whole() {
        let d = Dir::new(SWEEP);
        let spec = d.spec().unwrap();
        let whole = execute(&spec, Shard::ALL, 1, fake_run, &|| {}).unwrap();
        assert_eq!(whole.rows.len(), 20);
        assert!(
            whole.rows.iter().all(|r| !r[spec_col(&whole, "outcome")].starts_with("error")),
            "{:?}",
            whole.rows[0]
        );
        let two = execute(&spec, Shard::ALL, 2, fake_run, &|| {}).unwrap();
        assert_eq!(whole, two);
        let shards: Vec<RunsTable> = (1..=3)
            .map(|k| execute(&spec, Shard { k, n: 3 }, 2, fake_run, &|| {}).unwrap())
            .collect();
        assert_eq!(shards[0].rows.len(), 7);
        let merged = RunsTable::merge(&shards, Some(spec.total_runs())).unwrap();
        assert_eq!(merged, whole);
        // Missing and duplicated shards are refused.
        assert!(RunsTable::merge(&shards[..2], Some(spec.total_runs())).is_err());
        assert!(RunsTable::merge(&[shards[0].clone(), shards[0].clone()], None).is_err());
        // Round trip through the file.
        let f = d.0.join("runs.csv");
        whole.write_csv(&f).unwrap();
        assert_eq!(RunsTable::read_csv(&f).unwrap(), whole);
    }

    fn spec_col(t: &RunsTable, n: &str) -> usize {
        t.column(n).unwrap()
    }

    #[test]
    fn bad_paths_and_distributions_are_named() {
        let cases = [
            (
                "structure.mass_kg\"",
                "structure.mas_kg\"",
                "param[0].path",
                "nearest valid keys: structure.mass_kg",
            ),
            ("robot.base.mass_kg", "robot.base.mas", "param[1].path", "robot.base.mass_kg"),
            (
                "controller.dob.eps_u_s",
                "controller.dob.eps_uu",
                "param[2].path",
                "controller_config.dob.eps_u_s",
            ),
            ("low = 20.0", "low = 70.0", "param[0].high", "impossible"),
            ("std = 0.1", "std = -0.1", "param[1].std", "impossible"),
            ("values = [0.1, 0.2]", "values = []", "param[2].values", "impossible"),
            ("low = 20.0", "low = -5.0", "param[0].path", "structure.mass_kg"),
            ("samples = 5", "samples = 0", "samples", "1 to"),
            ("[\"pd\", \"dob\"]", "[\"pd\", \"lqr\"]", "controllers", crate::spec::CONTROLLERS),
            ("seed = 42", "seed = 42\nsed = 1", "sed", "scenario"),
            (
                "[[0.02, 50.0], [0.01, 100.0]]",
                "[[0.02], [0.01, 100.0]]",
                "grid[0].values[0]",
                "one value per path",
            ),
            ("value = 2.0", "value = \"long\"", "set[0].path", "cannot set it to a string"),
        ];
        for (from, to, field, what) in cases {
            let d = Dir::new(&SWEEP.replacen(from, to, 1));
            let e = d.spec().expect_err(to);
            let hit = e
                .errors
                .iter()
                .find(|x| x.field == field)
                .unwrap_or_else(|| panic!("{to}: no {field} in {e}"));
            assert!(hit.to_string().contains(what), "{to}: {hit}");
            assert!(e.to_string().contains("sweep.toml"), "{e}");
        }
    }

    #[test]
    fn a_150_kg_cart_draw_is_infeasible_and_a_33_kg_one_feasible() {
        let sweep = "scenario = \"cart.toml\"\nseed = 3\nsamples = 2\ncontrollers = [\"dob\", \"pd\"]\n\
                     [[param]]\npath = \"structure.mass_kg\"\nkind = \"list\"\nvalues = [150.0, 33.0]\n";
        let d = Dir::new(sweep);
        let spec = d.spec().unwrap();
        let mut seen = Vec::new();
        for i in 0..spec.total_runs() {
            let plan = spec.plan(i);
            let p = spec
                .space
                .prepare(&spec.assignments(&plan), &plan.controller, plan.seed, "r")
                .unwrap();
            let setup = space::setup(&p).unwrap();
            let mass = match &setup.structure {
                uam_sim::structures::StructureParams::Cart(c) => c.mass_kg,
                _ => unreachable!(),
            };
            // 150 kg: 0.038 * 150 * 9.81 = 55.9 N against about 2.7 kg * 9.81 * tan(40 deg) = 22 N.
            assert_eq!(feasibility::setup_feasible(&setup), Some(mass < 100.0), "{mass} kg");
            seen.push(mass);
        }
        assert!(seen.contains(&150.0) && seen.contains(&33.0), "{seen:?}");
    }
}
