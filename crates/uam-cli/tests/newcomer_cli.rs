//! What a new user runs into, each tried as they would: unit slips `uam check` warns about (exit 0,
//! `warning:` with the likely cause), type errors that name the field and the kind of value in
//! words, one error style for robot, scenario and sweep files, one name for the motion-capture
//! settings (`[sensors.mocap]`, as sweeps spell them), help texts without Rust formatting.

mod common;
use common::{repo, scenario_text, scratch, uam};

fn check(path: &std::path::Path) -> (i32, String, String) {
    let out = uam(&["check", path.to_str().unwrap()]);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn robot_text() -> String {
    std::fs::read_to_string(repo().join("robots/s500-2dof.toml")).unwrap()
}

#[test]
fn implausible_robot_values_are_warnings_with_the_likely_cause() {
    let dir = scratch("plausible");
    let cases = [
        (
            "time_constant_s = 0.03",
            "time_constant_s = 30",
            "rotors[0].time_constant_s: 30 s",
            "ms?",
        ),
        (
            "speed_limit_rad_s = 4.8",
            "speed_limit_rad_s = 46",
            "servos[0].speed_limit_rad_s: 46",
            "rpm?",
        ),
        ("mass_kg = 2.3 ", "mass_kg = 2300 ", "base.mass_kg: 2300 kg", "grams?"),
        (
            "thrust_max_n = 20.0",
            "thrust_max_n = 2000.0",
            "rotors[0].thrust_max_n: 2000 N",
            "grams-force?",
        ),
    ];
    for (i, (from, to, field, cause)) in cases.iter().enumerate() {
        let text = robot_text();
        assert!(text.contains(from), "{from}");
        let f = dir.join(format!("robot-{i}.toml"));
        std::fs::write(&f, text.replacen(from, to, 1)).unwrap();
        let (code, stdout, stderr) = check(&f);
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.contains("ok (robot"), "{stdout}");
        let line = stderr.lines().find(|l| l.contains(field)).unwrap_or_else(|| panic!("{stderr}"));
        assert!(line.starts_with("warning: ") && line.contains(cause), "{line}");
    }
    // A scenario using such a robot warns too, naming the robot file (the servo's rpm-for-rad/s;
    // a 30 s rotor is refused there: the controller's nominal rotor model is checked too).
    let f = dir.join("robot-1.toml");
    let robot_path = repo().join("robots/s500-2dof.toml").display().to_string();
    let s = dir.join("scenario.toml");
    std::fs::write(&s, scenario_text("cart-33kg").replace(&robot_path, f.to_str().unwrap()))
        .unwrap();
    let (code, _, stderr) = check(&s);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("warning: ") && stderr.contains("robot-1.toml: servos[0]"), "{stderr}");
    // A scenario using the 30 s rotor: the warning with the likely cause comes first, then the
    // error names the robot file and its field (not a `controller_config` the scenario never
    // wrote), exit 2.
    let f = dir.join("robot-0.toml");
    std::fs::write(&s, scenario_text("cart-33kg").replace(&robot_path, f.to_str().unwrap()))
        .unwrap();
    let (code, _, stderr) = check(&s);
    assert_eq!(code, 2, "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    let warn = lines.iter().position(|l| l.starts_with("warning: ") && l.contains("ms?"));
    let err = lines.iter().position(|l| {
        l.starts_with(&format!("error: {}: rotors.time_constant_s: got 30", f.display()))
    });
    assert!(matches!((warn, err), (Some(w), Some(e)) if w < e), "{stderr}");
    assert!(!stderr.contains("controller_config"), "{stderr}");
    // A scenario's value of the wrong kind is said in words, an array too.
    std::fs::write(
        &s,
        scenario_text("cart-33kg").replacen("duration_s = ", "duration_s = [1] #", 1),
    )
    .unwrap();
    let (code, _, stderr) = check(&s);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("duration_s: wrong kind of value: got an array"), "{stderr}");
    // The shipped files get no warning.
    for f in ["robots/s500-2dof.toml", "scenarios/cart-42kg.toml", "scenarios/door-95cm.toml"] {
        let (code, _, stderr) = check(&repo().join(f));
        assert_eq!(code, 0);
        assert!(!stderr.contains("warning"), "{f}: {stderr}");
    }
}

#[test]
fn type_errors_name_the_field_and_the_kind_in_words_alike_in_every_file() {
    let dir = scratch("types");
    let scenario = dir.join("s.toml");
    std::fs::write(
        &scenario,
        scenario_text("door-95cm").replace("lever_arm_m = 0.95", "lever_arm_m = \"0.95\""),
    )
    .unwrap();
    let robot = dir.join("r.toml");
    std::fs::write(&robot, robot_text().replacen("mass_kg = 2.3 ", "mass_kg = \"2.3\" ", 1))
        .unwrap();
    let sweep = dir.join("w.toml");
    let sweep_text = std::fs::read_to_string(repo().join("scenarios/sweeps/theorem1.toml"))
        .unwrap()
        .replace(
            "\"../cart-33kg.toml\"",
            &format!("{:?}", repo().join("scenarios/cart-33kg.toml").display().to_string()),
        )
        .replace("samples = 3", "samples = \"3\"");
    std::fs::write(&sweep, sweep_text).unwrap();
    for (f, field, kind) in [
        (&scenario, "structure.lever_arm_m: wrong kind of value: got string \"0.95\"", "a number"),
        (&robot, "base.mass_kg: wrong kind of value: got string \"2.3\"", "a number"),
        (&sweep, "samples: wrong kind of value: got string \"3\"", "a whole number"),
    ] {
        let (code, _, stderr) = check(f);
        assert_eq!(code, 2, "{stderr}");
        let want = format!("error: {}: {field}", f.display());
        assert!(stderr.starts_with(&want), "{stderr}\nwanted: {want}");
        assert!(stderr.contains(&format!("(allowed: {kind}")), "{stderr}");
        for rust in ["f64", "u64", "invalid type", "`"] {
            assert!(!stderr.contains(rust), "{rust} in {stderr}");
        }
    }
}

#[test]
fn sensors_mocap_is_one_name_in_scenarios_and_sweeps() {
    let dir = scratch("mocap");
    let f = dir.join("mocap.toml");
    std::fs::write(&f, scenario_text("cart-33kg") + "\n[sensors.mocap]\nlatency_s = 0.06\n")
        .unwrap();
    let (code, stdout, stderr) = check(&f);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("ok (scenario"), "{stdout}");
    // A typo lists `mocap` among the allowed names, and the path is not doubled.
    std::fs::write(&f, scenario_text("cart-33kg") + "\n[sensors.mocapp]\nlatency_s = 0.06\n")
        .unwrap();
    let (code, _, stderr) = check(&f);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("sensors.mocapp: unknown field"), "{stderr}");
    assert!(stderr.contains("one of mocap,"), "{stderr}");
    assert!(!stderr.contains("mocapp.mocapp"), "{stderr}");
    // The run reads the latency: 60 ms of motion-capture delay is a different run from none.
    let runs: Vec<String> = [scenario_text("cart-33kg"), std::fs::read_to_string(&f).unwrap()]
        .iter()
        .enumerate()
        .map(|(i, text)| {
            let text = text.replace("mocapp", "mocap");
            let s = dir.join(format!("run-{i}.toml"));
            std::fs::write(&s, text).unwrap();
            let out_dir = dir.join(format!("out-{i}"));
            let args = [
                "run",
                s.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
                "--duration-s",
                "3",
            ];
            let _ = uam(&args);
            std::fs::read_to_string(out_dir.join("log.csv")).unwrap()
        })
        .collect();
    assert_ne!(runs[0], runs[1], "[sensors.mocap] latency_s had no effect");
}

#[test]
fn sweep_paths_in_the_shorthand_get_a_note_and_shipped_sweeps_use_one_spelling() {
    let dir = scratch("sweep-path");
    let text = std::fs::read_to_string(repo().join("scenarios/sweeps/theorem1.toml"))
        .unwrap()
        .replace(
            "\"../cart-33kg.toml\"",
            &format!("{:?}", repo().join("scenarios/cart-33kg.toml").display().to_string()),
        )
        .replace("controller_config.dob.eps_u_s", "controller.dob.eps_u_s");
    let f = dir.join("w.toml");
    std::fs::write(&f, text).unwrap();
    let (code, _, stderr) = check(&f);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("note: ") && stderr.contains("controller_config.dob.eps_u_s"),
        "{stderr}"
    );
    for e in std::fs::read_dir(repo().join("scenarios/sweeps")).unwrap().flatten() {
        let t = std::fs::read_to_string(e.path()).unwrap();
        assert!(!t.contains("\"controller.dob"), "{}", e.path().display());
    }
}

#[test]
fn help_texts_have_no_rust_formatting_and_name_every_command() {
    let top = String::from_utf8_lossy(&uam(&["--help"]).stdout).into_owned();
    let first = top.lines().next().unwrap();
    for c in
        ["run", "reproduce", "compare", "sweep", "tune", "check", "dynamics", "fly", "sitl", "view"]
    {
        assert!(first.contains(c), "{c} missing from {first:?}");
    }
    for c in
        ["run", "reproduce", "compare", "sweep", "tune", "check", "dynamics", "fly", "sitl", "view"]
    {
        let help = String::from_utf8_lossy(&uam(&[c, "--help"]).stdout).into_owned();
        for bad in ["\\[", "\\]", "Some(", "None)"] {
            assert!(!help.contains(bad), "uam {c} --help shows {bad:?}:\n{help}");
        }
    }
}
