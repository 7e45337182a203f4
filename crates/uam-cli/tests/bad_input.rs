//! Bad input: every case ends with exit code 2, an `error:` line naming the file, the field and what
//! is allowed, and never a panic (table-driven).

mod common;
use common::*;

/// (case, scenario edit (from, to), expected field, expected part of the allowed text)
const CASES: &[(&str, &str, &str, &str, &str)] = &[
    ("negative mass", "mass_kg = 42.0", "mass_kg = -5.0", "structure.mass_kg", "(0, 1000] kg"),
    ("unknown kind", "kind = \"cart\"", "kind = \"boat\"", "structure.kind", "wall, cart, door"),
    (
        "unknown controller",
        "controller = \"dob\"",
        "controller = \"lqr\"",
        "controller",
        // (every variant, "pd, pid, dob-f, dob-paper, dob", built from `Variant::ALL`)
        uam_control::Variant::NAMES,
    ),
    ("unknown top-level field", "seed = 42", "seed = 42\ncolour = \"red\"", "colour", "robot"),
    (
        "unknown structure field",
        "mass_kg = 42.0",
        "mass_kg = 42.0\nwheels = 4",
        "structure.wheels",
        "position_m",
    ),
    ("wrong type", "duration_s = 10.0", "duration_s = \"long\"", "duration_s", ""),
    ("zero duration", "duration_s = 10.0", "duration_s = 0.0", "duration_s", "(0, 3600] s"),
    (
        "physics step below a microsecond",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[timing]\nphysics_dt_s = 1e-9\nposition_period_s = 0.01\nattitude_period_s = 0.004",
        "timing.physics_dt_s",
        "[0.000001, 0.01] s",
    ),
    (
        "missing robot file",
        "s500-2dof.toml\"",
        "no-such-robot.toml\"",
        "robot",
        "relative to the scenario file",
    ),
    (
        "period not a multiple of the step",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[timing]\nattitude_period_s = 0.0045",
        "timing.attitude_period_s",
        "whole multiple",
    ),
    (
        "unknown controller_config field",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[controller_config.dob]\nepsilon = 0.1",
        "controller_config.dob.epsilon",
        "eps_u_s",
    ),
    (
        "invalid controller value",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[controller_config.dob]\na0 = 3.0",
        "controller_config.dob.a0/a1^2",
        "Lemma 3",
    ),
    (
        "unknown sensor field",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[sensors.gyro]\nrate = 5.0",
        "sensors.gyro.rate",
        "rate_hz",
    ),
    (
        "sensor out of range",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[sensors.mocap_vehicle]\nrate_hz = 1.0",
        "sensors.mocap_vehicle.rate_hz",
        "[10, 1000] Hz",
    ),
    (
        "vehicle starts behind the face",
        "position_m = [0.0, 0.0, 1.0]",
        "position_m = [0.5, 0.0, 1.0]",
        "initial.position_m",
        "in front of the face",
    ),
    // Non-finite numbers: `check` and `run` reject them alike (one validation).
    (
        "nan initial position",
        "position_m = [0.0, 0.0, 1.0]",
        "position_m = [nan, 0.0, 1.0]",
        "initial.position_m",
        "finite",
    ),
    (
        "inf cart position",
        "position_m = [1.0, 0.0]",
        "position_m = [inf, 0.0]",
        "structure",
        "finite",
    ),
    (
        "nan structure friction",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[structure.physics]\nmu_static = nan",
        "structure.physics.mu_static",
        "finite",
    ),
    (
        "misspelled structure physics",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[structure.physics]\nmu_statc = 0.1",
        "structure.physics.mu_statc",
        "mu_static",
    ),
    (
        "inf contact stiffness",
        "position_m = [1.0, 0.0]",
        "position_m = [1.0, 0.0]\n[contact]\nstiffness_n_per_m = inf",
        "contact.stiffness_n_per_m",
        "finite",
    ),
];

fn assert_clean_error(
    out: &std::process::Output,
    file: &str,
    field: &str,
    allowed: &str,
    case: &str,
) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{case}: exit code; stderr: {stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{case}: panic: {stderr}"
    );
    let line = stderr
        .lines()
        .find(|l| l.contains(&format!(": {field}:")))
        .unwrap_or_else(|| panic!("{case}: no line naming field {field}: {stderr}"));
    assert!(line.starts_with("error: "), "{case}: {line}");
    assert!(line.contains(file), "{case}: file {file} not named: {line}");
    assert!(line.contains(allowed), "{case}: allowed {allowed:?} missing: {line}");
}

#[test]
fn bad_scenarios_name_file_field_and_allowed_with_exit_code_2() {
    let dir = scratch("bad");
    let good = scenario_text("cart-42kg");
    for (case, from, to, field, allowed) in CASES {
        assert!(good.contains(from), "{case}: the template lacks {from}");
        let path = dir.join(format!("{}.toml", case.replace(' ', "-")));
        std::fs::write(&path, good.replacen(from, to, 1)).unwrap();
        let p = path.to_str().unwrap();
        for args in [vec!["check", p], vec!["run", p, "--out", dir.join("out").to_str().unwrap()]] {
            let out = uam(&args);
            assert_clean_error(&out, p, field, allowed, &format!("{case} ({})", args[0]));
        }
    }
}

#[test]
fn duration_flag_out_of_range_is_bad_input() {
    for d in ["nan", "inf", "0", "-1", "3601"] {
        let out =
            uam(&["run", "scenarios/cart-42kg.toml", "--duration-s", d, "--out", "/tmp/never"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{d}: {stderr}");
        assert!(stderr.starts_with("error: --duration-s: got "), "{d}: {stderr}");
        assert!(stderr.contains("(allowed: a number of seconds in (0, 3600])"), "{d}: {stderr}");
    }
}

#[test]
fn duration_flag_shortens_the_run() {
    let dir = scratch("duration");
    let out = uam(&[
        "run",
        "scenarios/cart-42kg.toml",
        "--duration-s",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let s = common::summary(&dir);
    assert_eq!(s["sim_time_s"].as_f64().unwrap(), 0.5, "{s}");
}

#[test]
fn unknown_controller_flag_is_bad_input() {
    let out =
        uam(&["run", "scenarios/cart-42kg.toml", "--controller", "mpc", "--out", "/tmp/never"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with(&format!(
            "error: --controller: unknown controller \"mpc\" (allowed: {})",
            uam_control::Variant::NAMES
        )),
        "{stderr}"
    );
}

#[test]
fn unreadable_and_unparsable_files_are_bad_input() {
    let dir = scratch("unparsable");
    let missing = dir.join("missing.toml");
    let garbage = dir.join("garbage.toml");
    std::fs::write(&garbage, "this is = = not toml").unwrap();
    let neither = dir.join("neither.toml");
    std::fs::write(&neither, "answer = 42\n").unwrap();
    for (path, field) in [(&missing, "(file)"), (&garbage, "(file)"), (&neither, "(file)")] {
        let p = path.to_str().unwrap();
        let out = uam(&["check", p]);
        assert_clean_error(&out, p, field, "", p);
    }
    let out = uam(&["run", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_robot_file_is_named_by_check_and_by_a_scenario_using_it() {
    let dir = scratch("badrobot");
    let robot = std::fs::read_to_string(repo().join("robots/s500-2dof.toml")).unwrap();
    let bad = dir.join("robot.toml");
    std::fs::write(&bad, robot.replacen("mass_kg = 2.3", "mass_kg = -2.3", 1)).unwrap();
    let out = uam(&["check", bad.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: ")
            && stderr.contains(bad.to_str().unwrap())
            && stderr.contains("mass_kg"),
        "{stderr}"
    );
    let scn = dir.join("s.toml");
    std::fs::write(
        &scn,
        scenario_text("cart-42kg")
            .replace(repo().join("robots/s500-2dof.toml").to_str().unwrap(), bad.to_str().unwrap()),
    )
    .unwrap();
    let out = uam(&["check", scn.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(bad.to_str().unwrap()) && stderr.contains("mass_kg"), "{stderr}");
}

#[test]
fn good_files_check_ok() {
    for f in [
        "scenarios/wall.toml",
        "scenarios/cart-33kg.toml",
        "scenarios/cart-42kg.toml",
        "scenarios/door-95cm.toml",
        "scenarios/door-85cm.toml",
        "robots/s500-2dof.toml",
    ] {
        let out = uam(&["check", f]);
        assert_eq!(out.status.code(), Some(0), "{f}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stdout).contains(": ok ("), "{f}");
    }
}

/// A sweep file with `inf` (or `nan`) among a grid's values or a `set` value is rejected by
/// `uam check` and by `uam sweep`, naming the file and the value's field.
#[test]
fn non_finite_sweep_grid_values_are_rejected_by_check_and_sweep() {
    let dir = scratch("sweepinf");
    let abs = |name: &str| {
        let t = std::fs::read_to_string(repo().join("scenarios/sweeps").join(name)).unwrap();
        let s = repo().join("scenarios");
        t.replace("\"../", &format!("\"{}/", s.display()))
    };
    let smoke = abs("cluster-smoke.toml");
    let nested = abs("theorem1-attitude.toml");
    let cases = [
        (
            "inf",
            smoke.replacen("values = [0.1, 0.3]", "values = [0.1, inf]", 1),
            "grid[0].values[1]",
        ),
        (
            "-inf",
            smoke.replacen("values = [0.1, 0.3]", "values = [-inf, 0.3]", 1),
            "grid[0].values[0]",
        ),
        (
            "nan",
            smoke.replacen("values = [0.1, 0.3]", "values = [0.1, nan]", 1),
            "grid[0].values[1]",
        ),
        (
            "nested inf",
            nested.replacen("[20.0, 20.0, 16.0]]", "[20.0, inf, 16.0]]", 1),
            "grid[1].values[0]",
        ),
    ];
    for (case, text, field) in cases {
        assert!(text.contains("inf") || text.contains("nan"), "{case}: edit not applied");
        let path = dir.join(format!("{}.toml", case.replace(' ', "-")));
        std::fs::write(&path, text).unwrap();
        let p = path.to_str().unwrap();
        let out_dir = dir.join(format!("out-{}", case.replace(' ', "-")));
        for args in [vec!["check", p], vec!["sweep", p, "--out", out_dir.to_str().unwrap()]] {
            let out = uam(&args);
            assert_clean_error(&out, p, field, "finite", &format!("{case} ({})", args[0]));
        }
        assert!(!out_dir.exists(), "{case}: sweep wrote {}", out_dir.display());
    }
}

/// `uam sitl --px4` refuses the `--mavlink`-only flags (it ignored them silently), naming them and
/// what is allowed, with exit code 2.
#[test]
fn sitl_px4_refuses_the_mavlink_only_flags() {
    for extra in [
        &["--signing-key", "/tmp/never.key"][..],
        &["--inner-loop", "px4"][..],
        &["--structure-component", "42"][..],
    ] {
        let mut args = vec!["sitl", "scenarios/cart-42kg.toml", "--px4", "tcpin:127.0.0.1:4560"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", "/tmp/never"]);
        let out = uam(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(
            stderr.contains(
                "--signing-key, --inner-loop and --structure-component apply to --mavlink"
            ) && stderr.contains("allowed with --px4"),
            "{extra:?}: {stderr}"
        );
    }
}

/// `uam sitl --px4 ... --duration-s` stops while no PX4 connects (it waited for ever and wrote
/// nothing), exits 0 and says why in `sitl.json`.
#[test]
fn sitl_px4_duration_stops_without_px4() {
    let dir = scratch("sitl-px4-no-px4");
    // A free port: bound and released by the test.
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let ep = format!("tcpin:127.0.0.1:{port}");
    let t0 = std::time::Instant::now();
    let out = uam(&[
        "sitl",
        "scenarios/cart-42kg.toml",
        "--px4",
        &ep,
        "--duration-s",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(t0.elapsed().as_secs_f64() < 30.0, "stopped: {:?}", t0.elapsed());
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sitl.json")).unwrap()).unwrap();
    assert_eq!(stats["end"], "stopped before PX4 connected: no PX4 within --duration-s", "{stats}");
}
