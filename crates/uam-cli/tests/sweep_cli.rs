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

fn uam(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uam")).args(args).output().unwrap()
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
    // A missing shard is refused.
    let o = uam(&["sweep", "merge", "--out", &dir("bad"), &dir("k1"), &dir("k2")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("miss runs"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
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
