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
            vec!["end_effector", "unknown field \"colour\""],
        ),
        (
            "missing field",
            "mis.toml",
            Some(default.replacen("pad_radius_m = 0.03", "", 1)),
            q9,
            v8,
            vec!["end_effector", "missing field \"pad_radius_m\""],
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

/// `q (+) h d`: the base moved by `h d[0..3]` in its own frame and turned by `exp(h d[3..6])` in
/// its own frame (first-order equal to Pinocchio's free-flyer integration, which is all a central
/// difference sees to O(h^2)), the joints by `h d[6..]`.
fn step_config(q: &[f64], d: &[f64], h: f64) -> uam_model::ConfigVector {
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};
    let mut out = uam_model::ConfigVector::zeros();
    out.as_mut_slice()[..q.len()].copy_from_slice(q);
    let r = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let p = Vector3::new(q[0], q[1], q[2]) + r * Vector3::new(d[0], d[1], d[2]) * h;
    let r = r * UnitQuaternion::from_scaled_axis(Vector3::new(d[3], d[4], d[5]) * h);
    out.as_mut_slice()[..3].copy_from_slice(p.as_slice());
    let c = r.quaternion().coords; // (x, y, z, w)
    out.as_mut_slice()[3..7].copy_from_slice(c.as_slice());
    for j in 6..d.len() {
        out[j + 1] += h * d[j];
    }
    out
}

/// The whole of `uam dynamics`' output against computations apart from the CRBA and the RNEA
/// behind it, from the robot's energies (body twists and centre of mass, `uam_model::energy`):
/// the mass matrix from the kinetic energy by polarisation (`T(v) = v^T M v / 2` is quadratic, so
/// `M_ij = T(e_i + e_j) - T(e_i) - T(e_j)` exactly), gravity as the gradient of the potential
/// energy (central differences along each velocity coordinate), and the bias through the power
/// balance `v^T (bias - gravity) = v^T C v = v^T Mdot v / 2 = dT/dt` at fixed `v` along the motion,
/// for several velocities. Tolerances: 1e-12 relative for M (round-off), 1e-7 N for gravity and
/// 1e-6 W for the power (the central differences' O(h^2) at h = 1e-5).
#[test]
fn whole_output_agrees_with_energy_based_computations() {
    let robot = uam_model::RobotParams::from_file(ROBOT).unwrap();
    let nv = robot.nv();
    assert_eq!(nv, 8);
    let qs = "0.1,0.2,1.0,0.0,0.0,0.38941834230865,0.921060994002885,0.3,-0.2";
    let q: Vec<f64> = qs.split(',').map(|x| x.parse().unwrap()).collect();
    let mut data = uam_model::Data::new();
    let energy = |qc: &uam_model::ConfigVector, v: &[f64], data: &mut uam_model::Data| {
        let mut vv = uam_model::VelocityVector::zeros();
        vv.as_mut_slice()[..nv].copy_from_slice(v);
        uam_model::update_kinematics(&robot, data, qc, &vv);
        (
            uam_model::kinetic_energy_J(&robot, data),
            uam_model::potential_energy_J(&robot, data, 9.81),
        )
    };
    let q0 = step_config(&q, &vec![0.0; nv], 0.0);
    let velocities = [
        [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
        [-0.7, 0.3, 0.0, 1.1, -0.4, 0.2, -1.5, 0.9],
        [0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, -2.0],
    ];
    for v in velocities {
        let vs = v.map(|x| x.to_string()).join(",");
        let (code, out, err) = uam(&["dynamics", ROBOT, "--q", qs, "--v", &vs]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let get = |k: &str| -> Vec<f64> {
            j[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
        };
        let m: Vec<Vec<f64>> = j["mass_matrix"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
            .collect();
        let (bias, g) = (get("bias"), get("gravity"));
        // M by polarisation of the kinetic energy.
        let e = |i: usize| -> Vec<f64> { (0..nv).map(|k| f64::from(u8::from(k == i))).collect() };
        let t = |v: &[f64], data: &mut uam_model::Data| energy(&q0, v, data).0;
        for r in 0..nv {
            for c in 0..nv {
                let want = if r == c {
                    2.0 * t(&e(r), &mut data)
                } else {
                    let sum: Vec<f64> = (0..nv).map(|k| e(r)[k] + e(c)[k]).collect();
                    t(&sum, &mut data) - t(&e(r), &mut data) - t(&e(c), &mut data)
                };
                assert!(
                    (m[r][c] - want).abs() < 1e-12 * (1.0 + want.abs()),
                    "M[{r}][{c}]: {} vs energy {want}",
                    m[r][c]
                );
            }
        }
        // Gravity: dV/dq along each velocity coordinate.
        let h = 1e-5;
        for (i, gi) in g.iter().enumerate() {
            let (_, vp) = energy(&step_config(&q, &e(i), h), &v, &mut data);
            let (_, vm) = energy(&step_config(&q, &e(i), -h), &v, &mut data);
            let want = (vp - vm) / (2.0 * h);
            assert!((gi - want).abs() < 1e-7, "gravity[{i}]: {gi} vs dV/dq {want}");
        }
        // Bias: the power balance at fixed v along q (+) t v.
        let (tp, _) = energy(&step_config(&q, &v, h), &v, &mut data);
        let (tm, _) = energy(&step_config(&q, &v, -h), &v, &mut data);
        let dt_dt = (tp - tm) / (2.0 * h);
        let power: f64 = (0..nv).map(|k| v[k] * (bias[k] - g[k])).sum();
        assert!((power - dt_dt).abs() < 1e-6, "v^T C v {power} vs dT/dt {dt_dt} (v = {vs})");
    }
}
