//! `uam run` end to end: bit-identical logs for the same scenario and seed, the four output files,
//! and a run that loses control ending early with its reason in summary.json and exit code 1.

mod common;
use common::*;

#[test]
fn same_scenario_and_seed_give_a_bit_identical_log() {
    let dir = scratch("determinism");
    let run = |name: &str, seed: &str| {
        let out_dir = dir.join(name);
        let out = uam(&[
            "run",
            "scenarios/cart-33kg.toml",
            "--seed",
            seed,
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        for f in ["log.csv", "summary.json", "figure.png", "figure.svg"] {
            assert!(out_dir.join(f).is_file(), "{f} missing");
        }
        std::fs::read(out_dir.join("log.csv")).unwrap()
    };
    let a = run("a", "7");
    let b = run("b", "7");
    let c = run("c", "8");
    assert!(a.len() > 100_000, "log too short: {} bytes", a.len());
    assert!(a == b, "same seed, different log.csv");
    assert!(a != c, "a different seed must change the sensor noise and so the log");
    // The summaries agree on everything but the wall-clock time.
    let (mut sa, mut sb) = (summary(&dir.join("a")), summary(&dir.join("b")));
    sa["wall_time_s"] = 0.into();
    sb["wall_time_s"] = 0.into();
    assert_eq!(sa, sb);
    assert_eq!(sa["seed"], 7);
}

#[test]
fn a_run_that_loses_control_ends_early_with_its_reason_and_exit_code_1() {
    let dir = scratch("diverge");
    // A horizontal PD with far too much stiffness and almost no damping: the vehicle loses control.
    let text = scenario_text("cart-33kg")
        + "\n[controller_config.horizontal]\nkp_per_s2 = 400.0\nkd_per_s = 1.0\n";
    let path = dir.join("mistuned.toml");
    std::fs::write(&path, text).unwrap();
    let out_dir = dir.join("out");
    let out = uam(&[
        "run",
        path.to_str().unwrap(),
        "--controller",
        "pd",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: ") && stderr.contains("run ended early: tilt"), "{stderr}");
    assert!(!stderr.contains("panicked"));
    let s = summary(&out_dir);
    let outcome = s["outcome"].as_str().unwrap();
    assert!(outcome.starts_with("tilt ") && outcome.contains("over the 70 deg limit"), "{outcome}");
    assert_eq!(s["outcome_detail"]["kind"], "tilt_exceeded");
    assert!(s["sim_time_s"].as_f64().unwrap() < 9.0, "ended early");
    assert_eq!(s["controller"], "pd");
    // The log and figures of the failed run are still written, up to the failure.
    assert!(out_dir.join("log.csv").is_file() && out_dir.join("figure.png").is_file());
}
