//! `uam dynamics`: JSON output that agrees with the library, and bad input (robot files, q, v)
//! answered with `error: <file>: <field>: ...` and exit code 2, never a panic.

use std::process::Command;

const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/test-3dof-skewed.urdf");

fn uam(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uam")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn prints_mass_matrix_bias_and_gravity() {
    let q = "0.1,0.2,1.0,0.0,0.0,0.38941834230865,0.921060994002885,0.3,-0.2";
    let v = "0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8";
    let (code, out, err) = uam(&["dynamics", ROBOT, "--q", q, "--v", v]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let m = j["mass_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 8);
    assert!(m.iter().all(|r| r.as_array().unwrap().len() == 8));
    assert_eq!(j["bias"].as_array().unwrap().len(), 8);
    // The base's mass block is the total mass; gravity's joint entries are static torques.
    assert!((m[0][0].as_f64().unwrap() - 2.51).abs() < 1e-12);
    let g: Vec<f64> =
        j["gravity"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((g[2] - 2.51 * 9.81).abs() < 1e-9, "{g:?}");
    // A URDF works too (nv = 9).
    let q = "0,0,0,0,0,0,1,0.1,0.2,0.3";
    let v = "0,0,0,0,0,0,0,0,0";
    let (code, out, err) = uam(&["dynamics", URDF, "--q", q, "--v", v]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["nv"], 9);
    // With v = 0 the bias is the gravity vector.
    assert_eq!(j["bias"], j["gravity"]);
}

/// A bare URDF declares no armature, so it gets 0 on every joint (as Pinocchio and MuJoCo read
/// it), and the JSON says so; a robot TOML reports its servos' armature. The joint block of the
/// bare URDF's mass matrix is the TOML-wrapped one's minus exactly the declared armature.
#[test]
fn bare_urdf_has_zero_armature_and_json_reports_it() {
    let q = "0,0,0,0,0,0,1,0.1,0.2,0.3";
    let v = "0,0,0,0,0,0,0,0,0";
    let (code, out, err) = uam(&["dynamics", URDF, "--q", q, "--v", v]);
    assert_eq!(code, 0, "{err}");
    let bare: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(bare["armature_kg_m2"], serde_json::json!([0.0, 0.0, 0.0]));
    let (code, out, err) =
        uam(&["dynamics", ROBOT, "--q", "0,0,0,0,0,0,1,0,0", "--v", "0,0,0,0,0,0,0,0"]);
    assert_eq!(code, 0, "{err}");
    let toml: serde_json::Value = serde_json::from_str(&out).unwrap();
    let arm: Vec<f64> =
        toml["armature_kg_m2"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(arm.len(), 2);
    assert!(arm.iter().all(|a| *a > 0.0), "{arm:?}");
    // The same URDF under a robot TOML with servos of armature 0.005: only the joint diagonal moves.
    let dir = std::env::temp_dir().join(format!("uam-cli-armature-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let servo = "[[servos]]\nposition_gain_per_s = 50.0\nvelocity_gain_n_m_s_per_rad = 0.85\ntorque_limit_n_m = 4.1\nspeed_limit_rad_s = 4.8\narmature_kg_m2 = 0.005\n";
    let text = format!(
        "name = \"wrapped\"\nurdf = \"{URDF}\"\nrotors = []\nend_effector = {{ link = 3, offset_m = [0.0, 0.0, 0.0], pad_radius_m = 0.0 }}\n{}",
        servo.repeat(3)
    );
    let wrapped = dir.join("wrapped.toml");
    std::fs::write(&wrapped, text).unwrap();
    let (code, out, err) = uam(&["dynamics", wrapped.to_str().unwrap(), "--q", q, "--v", v]);
    assert_eq!(code, 0, "a TOML wrapping the URDF should load: {err}");
    {
        let w: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(w["armature_kg_m2"], serde_json::json!([0.005, 0.005, 0.005]));
        for r in 0..9 {
            for c in 0..9 {
                let (a, b) = (
                    w["mass_matrix"][r][c].as_f64().unwrap(),
                    bare["mass_matrix"][r][c].as_f64().unwrap(),
                );
                let want = if r == c && r >= 6 { 0.005 } else { 0.0 };
                assert!((a - b - want).abs() < 1e-15, "M[{r}][{c}]: {a} vs {b}");
            }
        }
    }
}

/// A bad-input case: name, file name, contents (None: missing file), q, v, expected fragments.
type BadCase<'a> = (&'a str, &'a str, Option<String>, &'a str, &'a str, Vec<&'a str>);

#[test]
fn bad_input_exits_2_naming_file_and_field() {
    let dir = std::env::temp_dir().join(format!("uam-cli-dynamics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let default = std::fs::read_to_string(ROBOT).unwrap();
    let q9 = "0,0,0,0,0,0,1,0,0";
    let v8 = "0,0,0,0,0,0,0,0";
    // (case, file name, contents or None for a missing file, q, v, expected fragments)
    let cases: Vec<BadCase> = vec![
        (
            "negative mass",
            "neg.toml",
            Some(default.replacen("mass_kg = 2.3", "mass_kg = -1.0", 1)),
            q9,
            v8,
            vec!["neg.toml", "base.mass_kg"],
        ),
        (
            "NaN mass",
            "nan.toml",
            Some(default.replacen("mass_kg = 0.12", "mass_kg = nan", 1)),
            q9,
            v8,
            vec!["nan.toml", "joints[1].link.mass_kg"],
        ),
        (
            "not positive definite",
            "pd.toml",
            Some(default.replacen("zz = 0.050", "zz = -0.05", 1)),
            q9,
            v8,
            vec!["base.inertia_kg_m2", "positive definite"],
        ),
        (
            "triangle inequality",
            "tri.toml",
            Some(default.replacen("zz = 0.050", "zz = 0.070", 1)),
            q9,
            v8,
            vec!["base.inertia_kg_m2", "triangle"],
        ),
        (
            "unknown field",
            "unk.toml",
            Some(default.replacen("pad_radius_m = 0.03", "pad_radius_m = 0.03\ncolour = 1", 1)),
            q9,
            v8,
            vec!["end_effector", "unknown field `colour`"],
        ),
        (
            "missing field",
            "mis.toml",
            Some(default.replacen("pad_radius_m = 0.03", "", 1)),
            q9,
            v8,
            vec!["end_effector", "missing field `pad_radius_m`"],
        ),
        (
            "zero axis",
            "axis.toml",
            Some(default.replacen("axis = [1.0, 0.0, 0.0]", "axis = [0.0, 0.0, 0.0]", 1)),
            q9,
            v8,
            vec!["joints[0].axis", "zero length"],
        ),
        ("missing URDF", "absent.urdf", None, q9, v8, vec!["absent.urdf", "not found"]),
        (
            "wrong q length",
            "ok.toml",
            Some(default.clone()),
            "0,0,0,0,0,0,1",
            v8,
            vec!["--q", "exactly 9"],
        ),
        (
            "non-numeric v",
            "ok2.toml",
            Some(default.clone()),
            q9,
            "0,0,x,0,0,0,0,0",
            vec!["--v", "`x`"],
        ),
        (
            "non-unit quaternion",
            "ok3.toml",
            Some(default.clone()),
            "0,0,0,0,0,0,2,0,0",
            v8,
            vec!["--q", "quaternion"],
        ),
    ];
    for (name, file, contents, q, v, want) in cases {
        let path = dir.join(file);
        match contents {
            Some(c) => std::fs::write(&path, c).unwrap(),
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
        let (code, out, err) = uam(&["dynamics", path.to_str().unwrap(), "--q", q, "--v", v]);
        assert_eq!(code, 2, "{name}: exit code {code}, stderr {err}");
        assert!(out.is_empty(), "{name}: stdout {out}");
        assert!(err.starts_with("error: "), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        for w in want {
            assert!(err.contains(w), "{name}: `{err}` lacks `{w}`");
        }
    }
}
