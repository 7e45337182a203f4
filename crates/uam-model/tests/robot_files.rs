//! Bad robot files: each gives an error naming the file and the field (table-driven), never a panic.

use std::path::PathBuf;

use uam_model::RobotParams;

const DEFAULT: &str = include_str!("../../../robots/s500-2dof.toml");

fn tmp_dir(tag: &str) -> PathBuf {
    let d =
        std::env::temp_dir().join(format!("uam-model-robot-files-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Replaces exactly one occurrence of `from` (so a typo in the table fails loudly).
fn edit(from: &str, to: &str) -> String {
    assert_eq!(DEFAULT.matches(from).count(), 1, "`{from}` must occur once in the default robot");
    DEFAULT.replacen(from, to, 1)
}

/// The default robot with its last `[[servos]]` table removed.
fn drop_last_servo(text: &str) -> String {
    let a = text.rfind("[[servos]]").unwrap();
    let b = text.rfind("# End-effector").unwrap();
    format!("{}{}", &text[..a], &text[b..])
}

const GOOD_URDF: &str = r#"<robot name="r"><link name="b"><inertial><mass value="1.0"/>
<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<joint name="j" type="revolute"><parent link="b"/><child link="c"/><axis xyz="AXIS"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<link name="c"><inertial><mass value="MASS"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link></robot>"#;

#[test]
fn bad_robot_files_name_the_file_and_the_field() {
    let seven_joints = {
        let j = "[[joints]]\nname = \"j\"\norigin_xyz_m = [0.0, 0.0, 0.0]\naxis = [1.0, 0.0, 0.0]\nlink = { mass_kg = 0.1, com_m = [0.0, 0.0, 0.0], inertia_kg_m2 = { xx = 1e-4, yy = 1e-4, zz = 1e-4 } }\n";
        let s = "[[servos]]\nposition_gain_per_s = 30.0\nvelocity_gain_n_m_s_per_rad = 0.2\ntorque_limit_n_m = 4.1\nspeed_limit_rad_s = 4.8\n";
        let head = &DEFAULT[..DEFAULT.find("[[joints]]").unwrap()];
        let rotors =
            &DEFAULT[DEFAULT.find("[[rotors]]").unwrap()..DEFAULT.find("[[servos]]").unwrap()];
        format!(
            "{head}{}{rotors}{}[end_effector]\nlink = 1\noffset_m = [0.0, 0.0, 0.0]\npad_radius_m = 0.0\n",
            j.repeat(7),
            s.repeat(7)
        )
    };
    // (case, file contents, file extension, expected fragments of the message)
    let cases: Vec<(&str, String, &str, Vec<&str>)> = vec![
        ("negative mass", edit("mass_kg = 2.3", "mass_kg = -2.3"), "toml", vec!["base.mass_kg", "positive"]),
        ("NaN mass", edit("mass_kg = 0.09", "mass_kg = nan"), "toml", vec!["joints[0].link.mass_kg"]),
        ("inertia not positive definite", edit("xx = 0.030", "xx = -0.030"), "toml", vec!["base.inertia_kg_m2", "positive definite"]),
        ("inertia breaks triangle inequality", edit("xx = 1.0e-5, yy = 9.0e-4, zz = 9.0e-4", "xx = 1.0e-5, yy = 9.0e-4, zz = 2.0e-3"), "toml", vec!["joints[1].link.inertia_kg_m2", "triangle"]),
        ("unknown field", edit("mass_kg = 2.3", "mass_kg = 2.3\nmasss_kg = 1.0"), "toml", vec!["base", "unknown field \"masss_kg\""]),
        ("missing field", edit("time_constant_s = 0.03\n\n[[rotors]]\nposition_m = [-0.169706, 0.169706, 0.0]", "\n[[rotors]]\nposition_m = [-0.169706, 0.169706, 0.0]"), "toml", vec!["rotors[0]", "missing field \"time_constant_s\""]),
        ("zero-length axis", edit("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 0.0, 0.0]"), "toml", vec!["joints[1].axis", "zero length"]),
        ("missing URDF named by the TOML", "name = \"x\"\nurdf = \"no-such.urdf\"\nrotors = []\n[end_effector]\nlink = 0\noffset_m = [0.0, 0.0, 0.0]\npad_radius_m = 0.0\n".to_string(), "toml", vec!["urdf", "no-such.urdf", "not found"]),
        ("too many joints", seven_joints, "toml", vec!["joints", "at most 6"]),
        ("servo count", drop_last_servo(DEFAULT), "toml", vec!["servos", "1 servos for 2 joints"]),
        ("thrust limits", edit("position_m = [-0.169706, -0.169706, 0.0]\nspin = \"cw\"\nthrust_coefficient_n_s2_per_rad2 = 2.0e-5\ndrag_to_thrust_m = 0.016\nthrust_min_n = 0.0", "position_m = [-0.169706, -0.169706, 0.0]\nspin = \"cw\"\nthrust_coefficient_n_s2_per_rad2 = 2.0e-5\ndrag_to_thrust_m = 0.016\nthrust_min_n = 30.0"), "toml", vec!["rotors[3].thrust_max_n", "not above thrust_min_n"]),
        ("end-effector link", edit("link = 2", "link = 5"), "toml", vec!["end_effector.link", "0 (base) to 2"]),
        ("URDF negative mass", GOOD_URDF.replace("AXIS", "0 1 0").replace("MASS", "-0.5"), "urdf", vec!["link `c`.inertial.mass"]),
        ("URDF zero axis", GOOD_URDF.replace("AXIS", "0 0 0").replace("MASS", "0.5"), "urdf", vec!["joint `j`.axis.xyz", "zero length"]),
        ("URDF not XML", "<robot".to_string(), "urdf", vec!["cannot parse URDF"]),
        // A joint whose parent is not a link: the subtree below it would be dropped silently.
        ("URDF joint parent unknown", GOOD_URDF.replace("AXIS", "0 1 0").replace("MASS", "0.5").replace(r#"<parent link="b"/>"#, r#"<parent link="nan"/>"#), "urdf", vec!["joint `j`.parent", "link `nan` not found", "one of the links: b, c"]),
        ("URDF NaN in a joint origin", GOOD_URDF.replace("AXIS", "0 1 0").replace("MASS", "0.5").replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1 0"/><origin xyz="0.1 nan 0" rpy="0 0 0"/>"#), "urdf", vec!["joint `j`.origin.xyz", "not finite"]),
        ("URDF duplicate link", GOOD_URDF.replace("AXIS", "0 1 0").replace("MASS", "0.5").replace(r#"<link name="c">"#, r#"<link name="b">"#), "urdf", vec!["link `b`", "a second link of that name"]),
        ("URDF link child of two joints", GOOD_URDF.replace("AXIS", "0 1 0").replace("MASS", "0.5").replace("</robot>", r#"<joint name="k" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#), "urdf", vec!["joint `k`.child", "already the child of another joint"]),
    ];
    let dir = tmp_dir("table");
    for (k, (name, text, ext, want)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{k}.{ext}"));
        std::fs::write(&path, text).unwrap();
        let err = RobotParams::from_file(&path).expect_err(name).to_string();
        assert!(
            err.starts_with(&path.display().to_string()),
            "{name}: `{err}` does not start with the file"
        );
        for w in want {
            assert!(err.contains(w), "{name}: `{err}` lacks `{w}`");
        }
    }
    // A URDF file that does not exist.
    let missing = dir.join("absent.urdf");
    let err = RobotParams::from_file(&missing).unwrap_err().to_string();
    assert!(err.contains("absent.urdf") && err.contains("not found"), "{err}");
    // The good URDF loads, with the default servo and no rotors.
    let path = dir.join("good.urdf");
    std::fs::write(&path, GOOD_URDF.replace("AXIS", "0 2 0").replace("MASS", "0.5")).unwrap();
    let r = RobotParams::from_file(&path).unwrap();
    assert_eq!((r.n_joints(), r.rotors().len(), r.servos().len()), (1, 0, 1));
    assert_eq!(r.joints()[0].axis, nalgebra::Vector3::new(0.0, 1.0, 0.0));
}

#[test]
fn toml_naming_a_urdf_loads_the_body_tree_from_it() {
    let dir = tmp_dir("urdf-ref");
    std::fs::write(dir.join("arm.urdf"), GOOD_URDF.replace("AXIS", "1 0 0").replace("MASS", "0.5"))
        .unwrap();
    let body_start = DEFAULT.find("[base]").unwrap();
    let rotors = DEFAULT.find("[[rotors]]").unwrap();
    let text = drop_last_servo(&format!(
        "name = \"via-urdf\"\nurdf = \"arm.urdf\"\n{}",
        &DEFAULT[rotors..]
    ))
    .replace("link = 2", "link = 1");
    assert!(body_start < rotors);
    let path = dir.join("robot.toml");
    std::fs::write(&path, text).unwrap();
    let r = RobotParams::from_file(&path).unwrap();
    assert_eq!((r.name(), r.n_joints(), r.rotors().len()), ("via-urdf", 1, 4));
    assert!((r.total_mass_kg() - 1.5).abs() < 1e-12);
}
