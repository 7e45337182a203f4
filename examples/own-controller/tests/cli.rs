//! The example's program (`uam_cli::main_with` with `plain-pd` registered) runs the user's
//! controller in every command: `run` writes its log, summary and figure; `compare` puts it beside
//! the built-in controllers (its log the same bytes as `run`'s, run in-process through
//! `uam_cli::run_with`); a sweep file and `uam check` accept its name; `reproduce` flies it in the
//! five experiments; `uam fly`'s companion flies its position loop (in-process rehearsal against the
//! PX4 emulator). Unknown names are bad input listing every name (exit 2).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("own-controller-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The example's binary, in the repository's root.
fn program(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_own-controller"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// One column of a CSV file, as text.
fn column(path: &Path, name: &str) -> Vec<String> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let i = r.headers().unwrap().iter().position(|h| h == name).unwrap_or_else(|| {
        panic!("{}: no column {name}", path.display());
    });
    r.records().map(|x| x.unwrap()[i].to_string()).collect()
}

fn floats(path: &Path, name: &str) -> Vec<f64> {
    column(path, name).iter().map(|x| x.parse().unwrap()).collect()
}

/// How far the structure moved over a log \[m\] and the peak tilt \[deg\].
fn moved_and_tilt(log: &Path) -> (f64, f64) {
    let (x, y) = (floats(log, "structure_x_m"), floats(log, "structure_y_m"));
    let moved = (x[x.len() - 1] - x[0]).hypot(y[y.len() - 1] - y[0]);
    let tilt = floats(log, "tilt_rad").into_iter().fold(0.0, f64::max).to_degrees();
    (moved, tilt)
}

fn cart() -> String {
    repo().join("scenarios/cart-33kg.toml").display().to_string()
}

#[test]
fn run_flies_plain_pd_and_writes_its_log_summary_and_figure() {
    let out = scratch("run");
    let o = program(&["run", &cart(), "--controller", "plain-pd", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["controller"], "plain-pd");
    assert_eq!(s["outcome"], "completed");
    let log = out.join("log.csv");
    // 10 s at the 10 ms position loop: one row per tick.
    assert_eq!(column(&log, "t_s").len(), 1000);
    let (moved, tilt) = moved_and_tilt(&log);
    assert!(moved > 0.3, "the cart moved only {moved:.3} m");
    assert!(tilt < 50.0, "peak tilt {tilt:.1} deg");
    // The summary's displacement is the log's.
    let d = s["structure_displacement_m"].as_f64().unwrap();
    assert!((d - moved).abs() < 1e-3, "summary {d} vs log {moved}");
    for f in ["figure.png", "figure.svg"] {
        let n = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(n > 1000, "{f}: {n} bytes");
    }
    // The plain PD is not the paper's controller: its references differ from `dob`'s.
    let dob = scratch("run-dob");
    let o = uam_cli::run_with(
        ["uam", "run", &cart(), "--out", dob.to_str().unwrap()],
        &own_controller::registry(),
    );
    assert_eq!(o, 0);
    assert_eq!(summary(&dob)["controller"], "dob");
    assert_ne!(column(&log, "pitch_ref_rad"), column(&dob.join("log.csv"), "pitch_ref_rad"));
}

#[test]
fn compare_puts_plain_pd_beside_the_builtins_with_the_same_log_as_run() {
    let out = scratch("compare");
    let o = program(&[
        "compare",
        &cart(),
        "--controllers",
        "plain-pd,pd",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(column(&out.join("compare.csv"), "controller"), ["plain-pd", "pd"]);
    assert!(text(&o.stdout).contains("| plain-pd | completed |"), "{}", text(&o.stdout));
    assert_eq!(summary(&out.join("plain-pd"))["controller"], "plain-pd");
    assert_eq!(summary(&out.join("pd"))["controller"], "pd");
    assert!(out.join("overlay.png").is_file() && out.join("overlay.svg").is_file());
    // `run` in-process through `uam_cli::run_with`: the same scenario, seed and controller give
    // the same log, byte for byte, as compare's run in the example's binary.
    let single = scratch("compare-run");
    let code = uam_cli::run_with(
        ["uam", "run", &cart(), "--controller", "plain-pd", "--out", single.to_str().unwrap()],
        &own_controller::registry(),
    );
    assert_eq!(code, 0);
    let a = std::fs::read(out.join("plain-pd/log.csv")).unwrap();
    assert_eq!(a, std::fs::read(single.join("log.csv")).unwrap());
    assert_ne!(a, std::fs::read(out.join("pd/log.csv")).unwrap());
}

#[test]
fn a_sweep_file_and_uam_check_accept_the_registered_name() {
    let dir = scratch("sweep");
    let file = dir.join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"own\"\nscenario = {:?}\nseed = 3\nsamples = 2\ncontrollers = [\"plain-pd\", \"pd\"]\n\n\
             [[param]]\npath = \"structure.mass_kg\"\nkind = \"uniform\"\nlow = 30.0\nhigh = 36.0\n",
            cart()
        ),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = program(&["check", f]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("controllers plain-pd, pd"), "{}", text(&o.stdout));
    // Without the registration the name is unknown (the built-in `uam`).
    assert_eq!(uam_cli::run_with(["uam", "check", f], &uam_cli::ControllerRegistry::builtins()), 2);
    let out = dir.join("out");
    let o = program(&["sweep", f, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let runs = out.join("runs.csv");
    assert_eq!(column(&runs, "controller"), ["plain-pd", "plain-pd", "pd", "pd"]);
    // Each draw is run by both controllers with the same seed.
    let seeds = column(&runs, "seed");
    assert_eq!((&seeds[0], &seeds[1]), (&seeds[2], &seeds[3]));
    // Both flew (past the approach: whether the plain PD also holds the 30-36 kg push on a draw
    // is its own borderline matter), and differently: the registered law, not the scenario's.
    let flown: Vec<f64> = column(&runs, "sim_time_s").iter().map(|t| t.parse().unwrap()).collect();
    assert!(flown.iter().all(|&t| t > 2.0), "{flown:?}");
    let rms = column(&runs, "tracking_rms_m");
    assert!(rms[0] != rms[2] && rms[1] != rms[3], "{rms:?}");
    let o = program(&["sweep", f, "--slurm", "2", "--out", dir.join("slurm").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("registered controllers (plain-pd)"), "{}", text(&o.stderr));
}

#[test]
fn reproduce_flies_plain_pd_in_the_five_experiments() {
    let out = scratch("reproduce");
    let o = program(&["reproduce", "--controller", "plain-pd", "--out", out.to_str().unwrap()]);
    // The plain PD loses some experiments (exit 1 with the failed observations named); the
    // report is written either way.
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o.stderr));
    assert!(out.join("report.md").is_file());
    let mut n = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.join("summary.json").is_file() {
            assert_eq!(summary(&p)["controller"], "plain-pd", "{}", p.display());
            n += 1;
        }
    }
    assert_eq!(n, 5);
}

#[test]
fn fly_companion_flies_the_registered_position_loop() {
    // `uam fly`'s companion in-process against the PX4 emulator (the paper's inner loop): once
    // with `plain-pd`, once with the scenario's `dob`.
    let path = repo().join("scenarios/cart-33kg.toml");
    let fly = |name: &str| {
        let mut sc = uam_run::Scenario::from_file(&path).unwrap();
        own_controller::registry().resolve(name, "--controller").unwrap().apply(&mut sc);
        let setup = uam_run::runner::prepare(&sc).unwrap();
        let inner = uam_flight::emulator::InnerLoop::Dob;
        uam_flight::rehearsal::rehearse(&setup, inner, sc.duration_s + 60.0)
    };
    let (mine, dob) = (fly("plain-pd"), fly("dob"));
    assert_eq!(mine.companion, Ok(()), "the companion lands and disarms");
    assert_eq!(mine.fly.ticks().0, 1000, "every 10 ms tick of the 10 s task");
    // The plain PD's pad reference advances into the face at 0.05 m/s from contact on: the push
    // force grows (not enough in 10 s to start this cart under the autopilot's attitude loop).
    let peak_n = mine.run.log.rows.iter().map(|r| r.contact_force_n).fold(0.0, f64::max);
    assert!(peak_n > 3.0, "peak contact force {peak_n:.2} N");
    let refs = |r: &uam_flight::rehearsal::Rehearsal| -> Vec<u64> {
        r.run.log.rows.iter().map(|x| x.pitch_ref_rad.to_bits()).collect()
    };
    assert_ne!(refs(&mine), refs(&dob), "the references flown are plain-pd's, not dob's");
}

#[test]
fn unknown_names_are_bad_input_that_lists_every_name() {
    let c = cart();
    let cases: [(&[&str], &str); 5] = [
        (&["run", &c, "--controller", "nope"], "--controller: unknown controller \"nope\""),
        (
            &["compare", &c, "--controllers", "pd,nope"],
            "--controllers: unknown controller \"nope\"",
        ),
        (&["reproduce", "--controller", "nope"], "--controller: unknown controller \"nope\""),
        (&["fly", &c, "--mavlink", "udpin:127.0.0.1:0", "--controller", "nope"], "\"nope\""),
        (
            &["tune", &c, "--controller", "plain-pd", "--out", "x.toml"],
            "is a registered controller",
        ),
    ];
    for (args, expect) in cases {
        let o = program(args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        if expect.contains("unknown") || expect == "\"nope\"" {
            let names = format!("(allowed: {}, plain-pd)", uam_control::Variant::NAMES);
            assert!(err.contains(&names), "{args:?}: {err}");
        }
    }
    // A gains file belongs to a built-in controller.
    let pid = repo().join("controllers/pid.toml");
    let o = program(&[
        "run",
        &c,
        "--controller",
        "plain-pd",
        "--controller-file",
        pid.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--controller-file"), "{}", text(&o.stderr));
    // The help names the registered controller.
    let o = program(&["run", "--help"]);
    assert!(text(&o.stdout).contains("registered: plain-pd"), "{}", text(&o.stdout));
}
