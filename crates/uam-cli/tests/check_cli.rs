//! `uam check` tells a scenario, a robot and a sweep file apart by content, accepts every shipped
//! file, and rejects a bad one with exit code 2 and an error naming the file and the field.

mod common;
use common::{repo, scratch, uam};

#[test]
fn every_shipped_file_checks_ok_as_its_kind() {
    let mut files: Vec<(String, &str)> = vec![("robots/s500-2dof.toml".into(), "robot")];
    for dir in ["scenarios", "scenarios/sweeps"] {
        let kind = if dir.ends_with("sweeps") { "sweep" } else { "scenario" };
        let mut names: Vec<_> = std::fs::read_dir(repo().join(dir))
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        names.sort();
        for p in names {
            files.push((p.strip_prefix(repo()).unwrap().display().to_string(), kind));
        }
    }
    assert!(files.len() >= 1 + 5 + 3, "{files:?}");
    for (f, kind) in files {
        let out = uam(&["check", &f]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{f}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains(&format!("ok ({kind}")), "{f}: {stdout}");
    }
}

#[test]
fn a_sweep_with_a_path_that_names_nothing_is_rejected_with_the_field() {
    let dir = scratch("check-sweep");
    let scenario = repo().join("scenarios/cart-33kg.toml");
    let text = format!(
        "name = \"bad\"\nscenario = {:?}\nseed = 1\nsamples = 2\ncontrollers = [\"dob\"]\n\n\
         [[param]]\npath = \"structure.no_such_field\"\nkind = \"uniform\"\nlow = 1.0\nhigh = 2.0\n",
        scenario.display().to_string()
    );
    let f = dir.join("bad-sweep.toml");
    std::fs::write(&f, text).unwrap();
    let out = uam(&["check", f.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(stderr.contains("bad-sweep.toml") && stderr.contains("no_such_field"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `uam check` warns (exit 0, `warning:` on stderr) when a servo's velocity loop `k_v / I` is
/// too fast for the runs' integrator (Heun's RK2, real stability limit 2) at the physics step: a
/// robot whose servos have almost no armature on light links, and a scenario using it; the
/// shipped robot and scenarios get no warning.
#[test]
fn check_warns_when_a_servo_is_too_stiff_for_the_physics_step() {
    let dir = scratch("stiff");
    let robot = std::fs::read_to_string(repo().join("robots/s500-2dof.toml")).unwrap();
    assert_eq!(robot.matches("armature_kg_m2 = 0.005").count(), 2);
    let stiff = dir.join("stiff.toml");
    std::fs::write(&stiff, robot.replace("armature_kg_m2 = 0.005", "armature_kg_m2 = 1e-6"))
        .unwrap();
    let scn_text = std::fs::read_to_string(repo().join("scenarios/cart-42kg.toml")).unwrap();
    let scn = dir.join("s.toml");
    std::fs::write(
        &scn,
        scn_text.replace("\"../robots/s500-2dof.toml\"", &format!("{:?}", stiff.to_str().unwrap())),
    )
    .unwrap();
    for f in [stiff.to_str().unwrap(), scn.to_str().unwrap()] {
        let out = uam(&["check", f]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{f}: {stderr}");
        let warn: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
        assert!(!warn.is_empty(), "{f}: no warning: {stderr}");
        assert!(
            warn.iter().all(|l| l.contains(f) && l.contains("> 2 (") && l.contains("heun2")),
            "{stderr}"
        );
        assert!(warn.iter().any(|l| l.contains("servos[0]")), "{stderr}");
    }
    for f in ["robots/s500-2dof.toml", "scenarios/cart-42kg.toml", "scenarios/door-95cm.toml"] {
        let out = uam(&["check", f]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{f}: {stderr}");
        assert!(!stderr.contains("warning"), "{f}: {stderr}");
    }
}

/// A robot file spelled with the old unit names (`speed_limit_radps`, `torque_limit_nm`,
/// `velocity_gain_nm_s_per_rad`, `thrust_coefficient_n_per_radps2`) still checks ok (exit 0) and
/// gives the same robot, with one `note:` per old field naming its path and the new name; the
/// shipped robot (new names) gets none. A scenario naming the old-spelled robot notes it too.
#[test]
fn check_notes_deprecated_field_names_and_still_reads_them() {
    let dir = scratch("renamed");
    let robot = std::fs::read_to_string(repo().join("robots/s500-2dof.toml")).unwrap();
    let mut old = robot.clone();
    for (new_name, old_name) in [
        ("speed_limit_rad_s", "speed_limit_radps"),
        ("torque_limit_n_m", "torque_limit_nm"),
        ("velocity_gain_n_m_s_per_rad", "velocity_gain_nm_s_per_rad"),
        ("thrust_coefficient_n_s2_per_rad2", "thrust_coefficient_n_per_radps2"),
    ] {
        assert!(robot.contains(new_name), "{new_name}");
        old = old.replace(new_name, old_name);
    }
    let f = dir.join("old-names.toml");
    std::fs::write(&f, &old).unwrap();
    let out = uam(&["check", f.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    for note in [
        "servos[0].speed_limit_radps: deprecated name, read as `speed_limit_rad_s`",
        "servos[1].torque_limit_nm: deprecated name, read as `torque_limit_n_m`",
        "servos[0].velocity_gain_nm_s_per_rad: deprecated name",
        "rotors[3].thrust_coefficient_n_per_radps2: deprecated name, read as \
         `thrust_coefficient_n_s2_per_rad2`",
    ] {
        assert!(stderr.contains(note), "{note}: {stderr}");
    }
    assert!(stderr.lines().all(|l| l.starts_with("note: ")), "{stderr}");
    let new_out = uam(&["check", "robots/s500-2dof.toml"]);
    assert!(new_out.stderr.is_empty(), "{}", String::from_utf8_lossy(&new_out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok (robot"));
    let old_robot = uam_model::RobotParams::from_file(&f).unwrap();
    let new_robot =
        uam_model::RobotParams::from_file(repo().join("robots/s500-2dof.toml")).unwrap();
    assert_eq!(format!("{:?}", old_robot.servos()), format!("{:?}", new_robot.servos()));
    assert_eq!(format!("{:?}", old_robot.rotors()), format!("{:?}", new_robot.rotors()));

    let robot_path = repo().join("robots/s500-2dof.toml").display().to_string();
    let scenario = common::scenario_text("cart-33kg").replace(&robot_path, f.to_str().unwrap());
    let sf = dir.join("old-robot-scenario.toml");
    std::fs::write(&sf, scenario).unwrap();
    let out = uam(&["check", sf.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("old-names.toml: servos[0].speed_limit_radps"), "{stderr}");
}
