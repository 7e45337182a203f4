//! `uam reproduce` end to end: the paper's observations (docs/EXPERIMENTS.md) asserted from each
//! experiment's summary.json, with the `dob` controller. The five runs happen once per test binary.
//!
//! Every observation of `report.md` is asserted here too (none is `#[ignore]`d).

mod common;
use common::*;
use serde_json::Value;
use std::path::PathBuf;
use std::sync::OnceLock;

const EXPERIMENTS: [&str; 5] = ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"];

/// Runs `uam reproduce` once; returns its output folder.
fn reproduced() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("reproduce");
        let out = uam(&["reproduce", "--out", dir.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains("observations pass"),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

fn s(id: &str) -> Value {
    summary(&reproduced().join(id))
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} is {:?} in {}", v[key], v["scenario"]))
}

#[test]
fn every_experiment_writes_its_files_and_the_report_lists_every_observation() {
    let dir = reproduced();
    for id in EXPERIMENTS {
        for file in ["log.csv", "summary.json", "figure.png", "figure.svg"] {
            assert!(dir.join(id).join(file).is_file(), "{id}/{file}");
        }
        let v = s(id);
        assert_eq!(v["controller"], "dob");
        assert_eq!(v["scenario"], id);
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for id in EXPERIMENTS {
        assert!(report.contains(&format!("| {id} |")), "{id} missing from report.md");
    }
    assert!(report.matches("| PASS |").count() + report.matches("| FAIL |").count() > 35);
}

#[test]
fn carts_and_doors_complete() {
    for id in ["cart-33kg", "cart-42kg", "door-95cm", "door-85cm"] {
        assert_eq!(s(id)["outcome"], "completed", "{id}");
    }
}

#[test]
fn wall_completes_and_holds_contact() {
    let v = s("wall");
    assert_eq!(v["outcome"], "completed");
    assert!(f(&v, "contact_fraction") > 0.9);
    assert!(f(&v, "pe_x_std_late_m") < 0.01);
}

#[test]
fn carts_peak_pitch_between_30_and_50_deg() {
    for id in ["cart-33kg", "cart-42kg"] {
        let p = f(&s(id), "peak_pitch_deg");
        assert!(p > 30.0 && p < 50.0, "{id}: peak pitch {p} deg");
    }
}

#[test]
fn carts_move_over_0p3_m_within_10_s() {
    for id in ["cart-33kg", "cart-42kg"] {
        let t = f(&s(id), "time_to_move_0p3m_s");
        assert!(t <= 10.0, "{id}: 0.3 m at {t} s");
    }
}

#[test]
fn carts_pitch_reference_reaches_20_deg_1_to_3_s_after_contact() {
    for id in ["cart-33kg", "cart-42kg"] {
        let t = f(&s(id), "time_to_pitch_ref_20deg_s");
        assert!((1.0..=3.0).contains(&t), "{id}: {t} s");
    }
}

#[test]
fn cart_42_kg_peak_pitch_above_33_kg() {
    let (a, b) = (f(&s("cart-42kg"), "peak_pitch_deg"), f(&s("cart-33kg"), "peak_pitch_deg"));
    assert!(a > b, "42 kg {a} deg vs 33 kg {b} deg");
    let (a, b) =
        (f(&s("cart-42kg"), "peak_pitch_ref_deg"), f(&s("cart-33kg"), "peak_pitch_ref_deg"));
    assert!(a > b, "references: 42 kg {a} deg vs 33 kg {b} deg");
}

#[test]
fn doors_open_over_15_deg_within_30_s() {
    for id in ["door-95cm", "door-85cm"] {
        let t = f(&s(id), "time_to_open_15deg_s");
        assert!(t <= 30.0, "{id}: 15 deg at {t} s");
    }
}

/// A calibration check, not a prediction: the door variant's forward rate
/// (`reference.r_fwd_door_m_s`) was set from the paper's "over 5 s" (docs/EXPERIMENTS.md, "Calibration
/// versus prediction"), so this asserts that the calibration still gives what it was set for.
#[test]
fn calibration_check_doors_pitch_reference_rises_slower_than_the_carts() {
    let cart = f(&s("cart-33kg"), "time_to_pitch_ref_20deg_s")
        .max(f(&s("cart-42kg"), "time_to_pitch_ref_20deg_s"));
    for id in ["door-95cm", "door-85cm"] {
        let t = f(&s(id), "time_to_pitch_ref_20deg_s");
        assert!(t > cart && t > 5.0, "{id}: {t} s vs carts' {cart} s");
    }
}

#[test]
fn door_85_cm_needs_a_larger_push_than_95_cm() {
    let (a, b) = (
        f(&s("door-85cm"), "mean_push_force_moving_n"),
        f(&s("door-95cm"), "mean_push_force_moving_n"),
    );
    assert!(a > b, "85 cm {a} N vs 95 cm {b} N");
}

#[test]
fn tilt_and_tilt_reference_under_50_deg_on_carts_and_doors() {
    for id in ["cart-33kg", "cart-42kg", "door-95cm", "door-85cm"] {
        let v = s(id);
        assert!(f(&v, "max_tilt_deg") < 50.0, "{id}: tilt {}", v["max_tilt_deg"]);
        assert!(f(&v, "max_tilt_ref_deg") < 50.0, "{id}: reference {}", v["max_tilt_ref_deg"]);
    }
}

#[test]
fn arm_joints_track_minus_roll_and_minus_pitch_on_the_carts() {
    for id in ["cart-33kg", "cart-42kg"] {
        let v = s(id);
        assert!(f(&v, "arm_tracking_rms_deg") < 2.0, "{id}: RMS {}", v["arm_tracking_rms_deg"]);
        assert!(f(&v, "arm_tracking_max_deg") < 6.0, "{id}: max {}", v["arm_tracking_max_deg"]);
    }
}

#[test]
fn wall_tilt_under_50_deg() {
    let v = s("wall");
    assert!(f(&v, "max_tilt_deg") < 50.0, "tilt {}", v["max_tilt_deg"]);
    assert!(f(&v, "max_tilt_ref_deg") < 50.0);
}

#[test]
fn arm_joints_track_minus_roll_and_minus_pitch_on_the_wall_and_doors() {
    for id in ["wall", "door-95cm", "door-85cm"] {
        let v = s(id);
        assert!(f(&v, "arm_tracking_rms_deg") < 2.0, "{id}: RMS {}", v["arm_tracking_rms_deg"]);
        assert!(f(&v, "arm_tracking_max_deg") < 6.0, "{id}: max {}", v["arm_tracking_max_deg"]);
    }
}

#[test]
fn contact_kept_while_pushing_the_doors() {
    for id in ["door-95cm", "door-85cm"] {
        let c = f(&s(id), "contact_fraction");
        assert!(c > 0.9, "{id}: contact fraction {c}");
    }
}

#[test]
fn contact_kept_while_pushing_the_carts() {
    for id in ["cart-33kg", "cart-42kg"] {
        let c = f(&s(id), "contact_fraction");
        assert!(c > 0.9, "{id}: contact fraction {c}");
    }
}

#[test]
fn doors_have_only_a_little_penetrating_reference() {
    let cart = f(&s("cart-33kg"), "max_delta_m").min(f(&s("cart-42kg"), "max_delta_m"));
    for id in ["door-95cm", "door-85cm"] {
        let d = f(&s(id), "max_delta_m");
        assert!(d < 0.5 * cart, "{id}: {d} m vs carts' {cart} m");
    }
}
