//! `uam sweep` end to end: results do not depend on `--jobs`, the union of the shards equals the
//! unsharded sweep row for row, and bad sweep files get a clear error and exit code 2.
//! Sweeps here are tiny (12 runs of 1.5 s) to keep the test fast.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(tag: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("uam-sweep-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn scenario() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cart-33kg.toml");
    p.canonicalize().unwrap().display().to_string()
}

/// The scheduler variables `--shard auto` reads: removed from every child, so that the tests do
/// not depend on where they run.
const SCHEDULER_VARS: [&str; 8] = [
    "UAM_SHARD",
    "SLURM_JOB_ID",
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
];

/// `cmd` with the scheduler variables replaced by `env`.
fn with_env(mut cmd: Command, env: &[(&str, &str)]) -> Output {
    for v in SCHEDULER_VARS {
        cmd.env_remove(v);
    }
    cmd.envs(env.iter().copied()).output().unwrap()
}

fn uam(args: &[&str]) -> Output {
    uam_env(args, &[])
}

fn uam_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_uam"));
    c.args(args);
    with_env(c, env)
}

fn sweep_text() -> String {
    format!(
        r#"
scenario = "{}"
seed = 11
samples = 3
controllers = ["pd", "dob"]
[[set]]
path = "duration_s"
value = 1.5
[[param]]
path = "structure.mass_kg"
kind = "uniform"
low = 20.0
high = 60.0
[[param]]
path = "robot.base.mass_kg"
mode = "scale"
kind = "uniform"
low = 0.8
high = 1.2
[[param]]
path = "sensors.mocap.latency_s"
kind = "uniform"
low = 0.0
high = 0.02
[[grid]]
name = "eps_u_s"
path = "controller.dob.eps_u_s"
values = [0.1, 0.3]
"#,
        scenario()
    )
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}\nstdout {}\nstderr {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn jobs_do_not_change_results_and_shards_merge_to_the_whole() {
    let d = scratch("shards");
    let sweep = d.join("s.toml");
    std::fs::write(&sweep, sweep_text()).unwrap();
    let s = sweep.to_str().unwrap();
    let dir = |n: &str| d.join(n).to_str().unwrap().to_string();
    ok(&uam(&["sweep", s, "--jobs", "1", "--out", &dir("j1")]));
    ok(&uam(&["sweep", s, "--jobs", "2", "--out", &dir("j2")]));
    let whole = read(&d.join("j1/runs.csv"));
    assert_eq!(whole.lines().count(), 1 + 12, "{whole}");
    assert_eq!(whole, read(&d.join("j2/runs.csv")), "--jobs changed the rows");
    // Rows sorted by run index, every run present.
    let idx: Vec<u64> =
        whole.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(idx, (0..12).collect::<Vec<_>>());
    // Paired draws: run 0 (pd) and run 3 (dob) share the sampled values and seed.
    let rows: Vec<Vec<&str>> = whole.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0][4..9], rows[3][4..9]);
    assert_ne!(rows[0][3], rows[3][3]);
    for k in 1..=3 {
        ok(&uam(&[
            "sweep",
            s,
            "--shard",
            &format!("{k}/3"),
            "--jobs",
            "2",
            "--out",
            &dir(&format!("k{k}")),
        ]));
        assert_eq!(read(&d.join(format!("k{k}/runs.csv"))).lines().count(), 1 + 4);
    }
    ok(&uam(&["sweep", "merge", "--out", &dir("merged"), &dir("k3"), &dir("k1"), &dir("k2")]));
    assert_eq!(read(&d.join("merged/runs.csv")), whole, "union of shards != unsharded sweep");
    assert_eq!(read(&d.join("merged/summary.csv")), read(&d.join("j1/summary.csv")));
    assert!(read(&d.join("j1/summary.md")).contains("| eps_u_s | controller | runs | success |"));
    assert!(d.join("j1/success.png").is_file() && d.join("j1/success.svg").is_file());
    // A missing shard is refused, and named.
    let o = uam(&["sweep", "merge", "--out", &dir("bad"), &dir("k1"), &dir("k2")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("missing shard 3/3"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!d.join("bad").exists(), "a refused merge wrote its folder");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_sweep_files_exit_2_naming_the_file_and_field() {
    let d = scratch("bad");
    let cases = [
        (
            "path = \"structure.mass_kg\"",
            "path = \"structure.mas_kg\"",
            "param[0].path",
            "nearest valid keys: structure.mass_kg",
        ),
        (
            "path = \"robot.base.mass_kg\"",
            "path = \"robot.bse.mass_kg\"",
            "param[1].path",
            "robot.base",
        ),
        (
            "path = \"sensors.mocap.latency_s\"",
            "path = \"sensors.mocap.latncy_s\"",
            "param[2].path",
            "latency_s",
        ),
        ("low = 20.0", "low = 80.0", "param[0].high", "impossible distribution"),
        (
            "low = 0.8\nhigh = 1.2",
            "low = 1.2\nhigh = 0.8",
            "param[1].high",
            "impossible distribution",
        ),
        (
            "kind = \"uniform\"\nlow = 0.0\nhigh = 0.02",
            "kind = \"normal\"\nmean = 0.0\nstd = -1.0",
            "param[2].std",
            "impossible distribution",
        ),
        ("samples = 3", "samples = 3\nsampels = 4", "sampels", "samples"),
    ];
    for (i, (from, to, field, what)) in cases.iter().enumerate() {
        let text = sweep_text();
        assert!(text.contains(from), "{from}");
        let f = d.join(format!("bad{i}.toml"));
        std::fs::write(&f, text.replacen(from, to, 1)).unwrap();
        let o = uam(&["sweep", f.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.starts_with("error: "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        let line = err
            .lines()
            .find(|l| l.contains(&format!("bad{i}.toml: {field}")))
            .unwrap_or_else(|| panic!("{to}: no {field} in {err}"));
        assert!(line.contains(what), "{to}: {line}");
    }
    let f = d.join("good.toml");
    std::fs::write(&f, sweep_text()).unwrap();
    for shard in ["4/3", "0/2", "x"] {
        let o = uam(&["sweep", f.to_str().unwrap(), "--shard", shard]);
        assert_eq!(o.status.code(), Some(2), "--shard {shard}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--shard"));
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn shipped_sweeps_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            // Validate by running one run of a 1000-way shard.
            let out = scratch(&format!("ship-{n}"));
            let o = uam(&[
                "sweep",
                p.to_str().unwrap(),
                "--shard",
                "1/100000",
                "--out",
                out.to_str().unwrap(),
            ]);
            ok(&o);
            let _ = std::fs::remove_dir_all(&out);
            n += 1;
        }
    }
    assert!(n >= 3, "expected the robustness and Theorem-1 sweeps in {}", dir.display());
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `uam sweep --slurm 3` writes an array job, a merge job and a submit script; run here with bash
/// and the variables Slurm sets for `--array=1-3`, the shards merge to the unsharded sweep. Shards
/// of an edited sweep file, duplicated and missing shards are refused; a rerun shard replaces its
/// folder whole.
#[cfg(unix)]
#[test]
fn slurm_scripts_run_the_shards_and_merge_refuses_what_does_not_belong() {
    let d = scratch("slurm");
    let sweep = d.join("s.toml");
    std::fs::write(&sweep, sweep_text()).unwrap();
    let s = sweep.to_str().unwrap();
    let job = d.join("job");
    ok(&uam(&["sweep", s, "--jobs", "2", "--out", d.join("whole").to_str().unwrap()]));
    ok(&uam(&[
        "sweep",
        s,
        "--slurm",
        "3",
        "--slurm-cpus",
        "2",
        "--sbatch=--time=00:10:00",
        "--out",
        job.to_str().unwrap(),
    ]));
    let shards_sb = read(&job.join("shards.sbatch"));
    for want in ["#SBATCH --array=1-3", "#SBATCH --cpus-per-task=2", "#SBATCH --time=00:10:00"] {
        assert!(shards_sb.contains(want), "{want} not in\n{shards_sb}");
    }
    assert!(shards_sb.contains("--shard auto --shards 3"), "{shards_sb}");
    let submit = read(&job.join("submit.sh"));
    assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
    assert!(job.join("logs").is_dir(), "sbatch needs the log folder before the job starts");
    // The array's tasks as Slurm starts them (ids 1-3), then the merge job.
    let bash = |script: &str, env: &[(&str, &str)]| {
        let mut c = Command::new("bash");
        c.arg(job.join(script));
        with_env(c, env)
    };
    for id in ["1", "2", "3"] {
        let o = bash(
            "shards.sbatch",
            &[
                ("SLURM_JOB_ID", "100"),
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
                ("SLURM_ARRAY_TASK_STEP", "1"),
                ("SLURM_CPUS_PER_TASK", "2"),
            ],
        );
        ok(&o);
        assert!(err(&o).contains(&format!("shard {id}/3 (from SLURM_ARRAY_TASK_ID={id} of 1-3)")));
    }
    ok(&bash("merge.sbatch", &[]));
    let whole = read(&d.join("whole/runs.csv"));
    assert_eq!(read(&job.join("merged/runs.csv")), whole, "Slurm shards != unsharded sweep");
    let meta = read(&job.join("merged/sweep.json"));
    assert!(meta.contains("\"uam_version\"") && meta.contains("\"sha256\""), "{meta}");
    let shard_dir = |k: u64| job.join(format!("shards/shard-{k}-of-3"));
    let merge = |parts: &[PathBuf]| {
        let mut a = vec!["sweep", "merge", "--out"];
        let out = d.join("m");
        a.push(out.to_str().unwrap());
        let ps: Vec<&str> = parts.iter().map(|p| p.to_str().unwrap()).collect();
        a.extend(ps);
        uam(&a)
    };
    // Duplicated and missing shards.
    let o = merge(&[shard_dir(1), shard_dir(2), shard_dir(2)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("shard 2/3 is given 2 times"), "{}", err(&o));
    assert!(err(&o).contains("missing shard 3/3"), "{}", err(&o));
    // Rerun shard 2 alone, from an edited sweep file (UAM_SHARD as in a one-task rerun of the
    // array): its folder is replaced whole, and the merge refuses to mix the two sweep files.
    std::fs::write(shard_dir(2).join("stale.txt"), "from an interrupted run").unwrap();
    std::fs::write(&sweep, sweep_text().replace("seed = 11", "seed = 11 # edited")).unwrap();
    let o = bash(
        "shards.sbatch",
        &[
            ("UAM_SHARD", "2/3"),
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
        ],
    );
    ok(&o);
    assert!(!shard_dir(2).join("stale.txt").exists(), "the rerun did not replace the folder");
    let o = merge(&[shard_dir(1), shard_dir(2), shard_dir(3)]);
    assert_eq!(o.status.code(), Some(2));
    let e = err(&o);
    assert!(e.contains("shard-2-of-3: not a shard of the sweep in"), "{e}");
    assert!(e.contains("its sweep file"), "{e}");
    // The one-task rerun without UAM_SHARD is refused (it would be shard 1/1), naming the fix.
    let o = bash(
        "shards.sbatch",
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("UAM_SHARD=K/3"), "{}", err(&o));
    // The original file again, shard 2 rerun: the merge is whole again.
    std::fs::write(&sweep, sweep_text()).unwrap();
    ok(&uam(&["sweep", s, "--shard", "2/3", "--out", shard_dir(2).to_str().unwrap()]));
    ok(&merge(&[shard_dir(3), shard_dir(1), shard_dir(2)]));
    assert_eq!(read(&d.join("m/runs.csv")), whole);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn shard_auto_reads_each_scheduler_and_needs_one() {
    let d = scratch("auto");
    let sweep = d.join("s.toml");
    std::fs::write(&sweep, sweep_text()).unwrap();
    let s = sweep.to_str().unwrap();
    let out = d.join("o-{k}-{n}");
    let o_arg = out.to_str().unwrap();
    // Kubernetes: completion index 1 of 4 is shard 2/4: runs 1, 5, 9.
    ok(&uam_env(
        &["sweep", s, "--shard", "auto", "--shards", "4", "--out", o_arg],
        &[("JOB_COMPLETION_INDEX", "1")],
    ));
    let runs = read(&d.join("o-2-4/runs.csv"));
    let idx: Vec<&str> = runs.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(idx, ["1", "5", "9"]);
    assert!(read(&d.join("o-2-4/sweep.json")).contains("\"shard\": \"2/4\""));
    // Slurm --array=10-15: task 15 is shard 6/6; UAM_SHARD.
    ok(&uam_env(
        &["sweep", s, "--shard", "auto", "--out", o_arg],
        &[
            ("SLURM_ARRAY_TASK_ID", "15"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_MAX", "15"),
        ],
    ));
    assert_eq!(read(&d.join("o-6-6/runs.csv")).lines().count(), 1 + 2);
    ok(&uam_env(&["sweep", s, "--shard", "auto", "--out", o_arg], &[("UAM_SHARD", "12/12")]));
    assert_eq!(read(&d.join("o-12-12/runs.csv")).lines().count(), 1 + 1);
    // No scheduler, a Kubernetes index without --shards: exit 2, saying what is allowed.
    for (env, want) in [
        (vec![], "no shard in the environment"),
        (vec![("JOB_COMPLETION_INDEX", "0")], "--shards N"),
        (vec![("UAM_SHARD", "5/4")], "UAM_SHARD=\"5/4\" is not a shard"),
    ] {
        let o = uam_env(&["sweep", s, "--shard", "auto", "--out", o_arg], &env);
        assert_eq!(o.status.code(), Some(2), "{env:?}: {}", err(&o));
        assert!(err(&o).contains(want), "{env:?}: {}", err(&o));
        assert!(!err(&o).contains("panicked"));
    }
    let o = uam(&["sweep", s, "--shard", "1/2", "--shards", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--shards: only with --shard auto"), "{}", err(&o));
    let o = uam(&["sweep", s, "--slurm", "13", "--out", o_arg]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--slurm: 13 shards (allowed: 1 to the sweep's 12 runs)"));
    let _ = std::fs::remove_dir_all(&d);
}

/// `--replay I` runs run I alone with its drawn values, controller, grid point and seed: its
/// summary's outcome, seed, controller and metrics are the sweep row's, and it writes the files of
/// `uam run`. An index past the sweep and a replay with a shard are refused (exit 2).
#[test]
fn replay_reruns_one_row_of_the_sweep() {
    let d = scratch("replay");
    let sweep = d.join("s.toml");
    std::fs::write(&sweep, sweep_text()).unwrap();
    let s = sweep.to_str().unwrap();
    let dir = |n: &str| d.join(n).to_str().unwrap().to_string();
    ok(&uam(&["sweep", s, "--out", &dir("all")]));
    let csv = read(&d.join("all/runs.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Runs 4 and 10: a dob run on each grid point (eps_u_s 0.1 and 0.3), other draws and seeds.
    for i in [4usize, 10] {
        ok(&uam(&["sweep", s, "--replay", &i.to_string(), "--out", &dir(&format!("r{i}"))]));
        for f in ["log.csv", "summary.json", "figure.png", "figure.svg"] {
            assert!(d.join(format!("r{i}/{f}")).is_file(), "run {i}: no {f}");
        }
        let sum: serde_json::Value =
            serde_json::from_str(&read(&d.join(format!("r{i}/summary.json")))).unwrap();
        let row = &rows[i];
        assert_eq!(sum["seed"].as_u64().unwrap().to_string(), row[col("seed")], "run {i}");
        assert_eq!(sum["controller"].as_str().unwrap(), row[col("controller")], "run {i}");
        assert_eq!(sum["outcome"].as_str().unwrap(), row[col("outcome")], "run {i}");
        for m in ["max_tilt_deg", "peak_pitch_deg", "structure_displacement_m", "contact_fraction"]
        {
            let want: f64 = row[col(m)].parse().unwrap();
            let got = sum[m].as_f64().unwrap();
            assert_eq!(got, want, "run {i}: {m}");
        }
    }
    let o = uam(&["sweep", s, "--replay", "12", "--out", &dir("r12")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--replay: run 12"), "{}", err(&o));
    let o = uam(&["sweep", s, "--replay", "1", "--shard", "1/2", "--out", &dir("rs")]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&d);
}
