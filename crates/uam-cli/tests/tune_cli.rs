//! `uam tune` end to end: the same seed writes the same file; the file is accepted by `uam run`,
//! `uam compare` and a scenario's `[controller_config] file`, and changes the run; bad input is an
//! error naming the problem with exit code 2.

mod common;
use common::{scenario_text, scratch, uam};

/// A short cart push (1.5 s) so a tune of a few candidates takes seconds.
fn short_cart(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("short.toml");
    std::fs::write(&p, scenario_text("cart-33kg").replace("duration_s = 10.0", "duration_s = 1.5"))
        .unwrap();
    p
}

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn same_seed_same_file_and_every_command_accepts_it() {
    let d = scratch("tune-same");
    let scen = short_cart(&d);
    let s = scen.to_str().unwrap();
    let run = |out: &str, jobs: &str| {
        let out = d.join(out);
        ok(&uam(&[
            "tune",
            s,
            "--controller",
            "pid",
            "--budget",
            "8",
            "--seeds",
            "1",
            "--seed",
            "5",
            "--jobs",
            jobs,
            "--out",
            out.to_str().unwrap(),
        ]));
        out
    };
    let a = run("a.toml", "1");
    let b = run("b.toml", "2");
    let ta = std::fs::read_to_string(&a).unwrap();
    assert_eq!(ta, std::fs::read_to_string(&b).unwrap(), "same seed, different files");
    assert_eq!(
        std::fs::read_to_string(a.with_extension("history.csv")).unwrap(),
        std::fs::read_to_string(b.with_extension("history.csv")).unwrap()
    );
    assert!(ta.contains("controller = \"pid\"") && ta.contains("[tuned"), "{ta}");
    // 8 runs of 1 run per candidate: 2 particles, 3 steps after the first; the history has every candidate.
    let hist = std::fs::read_to_string(a.with_extension("history.csv")).unwrap();
    assert_eq!(hist.lines().count(), 1 + 8, "{hist}");
    // Another seed searches elsewhere.
    let out = d.join("c.toml");
    ok(&uam(&[
        "tune",
        s,
        "--controller",
        "pid",
        "--budget",
        "8",
        "--seeds",
        "1",
        "--seed",
        "6",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_ne!(ta, std::fs::read_to_string(&out).unwrap());

    // `uam run --controller-file` flies the file's controller with its gains.
    let r1 = d.join("r1");
    ok(&uam(&["run", s, "--controller-file", a.to_str().unwrap(), "--out", r1.to_str().unwrap()]));
    let sum = common::summary(&r1);
    assert_eq!(sum["controller"], "pid");
    // A scenario naming the file runs the same.
    let named = d.join("named.toml");
    std::fs::write(
        &named,
        std::fs::read_to_string(&scen)
            .unwrap()
            .replace("controller = \"dob\"", "controller = \"pid\"")
            + &format!(
                "\n[controller_config]\nfile = {:?}\n",
                a.file_name().unwrap().to_str().unwrap()
            ),
    )
    .unwrap();
    let r2 = d.join("r2");
    ok(&uam(&["run", named.to_str().unwrap(), "--out", r2.to_str().unwrap()]));
    assert_eq!(
        std::fs::read(r1.join("log.csv")).unwrap(),
        std::fs::read(r2.join("log.csv")).unwrap(),
        "the file through --controller-file and through [controller_config] file differ"
    );
    // `uam compare` applies it to pid only.
    let c = d.join("cmp");
    ok(&uam(&[
        "compare",
        s,
        "--controllers",
        "pid,dob",
        "--controller-file",
        a.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
    ]));
    assert_eq!(
        std::fs::read(c.join("pid/log.csv")).unwrap(),
        std::fs::read(r1.join("log.csv")).unwrap()
    );
}

/// The scenario must fly pid for a check of whether the gains change anything: a tuned file with
/// the attitude gains doubled gives another log than the shared calibration.
#[test]
fn a_controller_file_changes_the_run() {
    let d = scratch("tune-changes");
    let scen = short_cart(&d);
    let f = d.join("pd.toml");
    std::fs::write(
        &f,
        "controller = \"pd\"\n[controller_config]\nattitude.kp_per_s = [12.0, 12.0, 6.0]\n",
    )
    .unwrap();
    let (r1, r2) = (d.join("r1"), d.join("r2"));
    ok(&uam(&["run", scen.to_str().unwrap(), "--controller", "pd", "--out", r1.to_str().unwrap()]));
    ok(&uam(&[
        "run",
        scen.to_str().unwrap(),
        "--controller-file",
        f.to_str().unwrap(),
        "--out",
        r2.to_str().unwrap(),
    ]));
    assert_eq!(common::summary(&r2)["controller"], "pd");
    assert_ne!(
        std::fs::read(r1.join("log.csv")).unwrap(),
        std::fs::read(r2.join("log.csv")).unwrap()
    );
}

#[test]
fn bad_input_names_the_problem_and_exits_2() {
    let d = scratch("tune-bad");
    let scen = short_cart(&d);
    let s = scen.to_str().unwrap();
    let out = d.join("x.toml");
    let o = out.to_str().unwrap();
    let broken = d.join("broken.toml");
    std::fs::write(&broken, scenario_text("cart-33kg").replace("mass_kg = 33.0", "mass_kg = -1.0"))
        .unwrap();
    let bad_gains = d.join("bad.toml");
    std::fs::write(
        &bad_gains,
        "controller = \"pid\"\n[controller_config]\npid.vel_kp_per_s = [-1.0, 1.0, 1.0]\n",
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["tune", s, "--controller", "lqr", "--out", o], "unknown controller \"lqr\""),
        (vec!["tune", s, "--controller", "pid", "--budget", "0", "--out", o], "--budget: 0"),
        (
            vec!["tune", s, "--controller", "pid", "--budget", "3", "--seeds", "2", "--out", o],
            "--budget 3",
        ),
        (
            vec!["tune", s, "--controller", "pid", "--bound", "attitude.kp_per_s=-1:5", "--out", o],
            "attitude.kp_per_s[0,1]: the low bound -1 is outside the gain's valid range",
        ),
        (
            vec![
                "tune",
                s,
                "--controller",
                "pid",
                "--bound",
                "horizontal.kp_per_s2=1:5",
                "--out",
                o,
            ],
            "not a gain this controller exposes",
        ),
        (
            vec!["tune", s, "--controller", "pid", "--bound", "nonsense", "--out", o],
            "GAIN=LOW:HIGH",
        ),
        (
            vec!["tune", broken.to_str().unwrap(), "--controller", "pid", "--out", o],
            "structure.mass_kg",
        ),
        (
            vec!["run", s, "--controller-file", bad_gains.to_str().unwrap()],
            "controller_config.pid.vel_kp_per_s",
        ),
        (
            vec!["run", s, "--controller", "dob", "--controller-file", bad_gains.to_str().unwrap()],
            "controller_config.pid.vel_kp_per_s",
        ),
    ];
    for (args, expect) in cases {
        let r = uam(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: expected {expect:?} in {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!out.exists(), "no file written on bad input");
    // The scenario that does not check is named.
    let r = uam(&["tune", broken.to_str().unwrap(), "--controller", "pid", "--out", o]);
    assert!(String::from_utf8_lossy(&r.stderr).contains("broken.toml: does not check"));
    // A file for another controller than --controller.
    let pid_file = d.join("pid.toml");
    std::fs::write(&pid_file, "controller = \"pid\"\n").unwrap();
    let r =
        uam(&["run", s, "--controller", "dob", "--controller-file", pid_file.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("no file holds gains for --controller dob")
    );
}
