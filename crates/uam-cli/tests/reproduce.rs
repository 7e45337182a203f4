//! `uam reproduce` end to end: the 42 observations of `report.md` by name, each passing; README.md's
//! numbers for them asserted from each experiment's summary.json at the strength the README states
//! them (the table [`STATED`], with its margins); and the exit code: a copy of the scenarios with
//! the doors' controller set to `dob-f`, and a copy whose 33 kg cart run ends just before the cart
//! has moved 0.3 m (one threshold just missed), each make `uam reproduce` exit 1 with report.md
//! still written. The shipped runs happen once per test binary.

mod common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const EXPERIMENTS: [&str; 5] = ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"];

/// Every observation of report.md, `(experiment, the paper's words)`, in the report's order.
const OBSERVATIONS: [(&str, &str); 42] = [
    ("wall", "run completes"),
    ("wall", "tilt and tilt reference stay under 50 deg"),
    ("wall", "arm joints track theta_1 = -phi_x, theta_2 = -phi_y"),
    ("wall", "the end-effector stays in contact while pushing"),
    ("wall", "contact held stably against an immovable face"),
    ("cart-33kg", "run completes"),
    ("cart-33kg", "tilt and tilt reference stay under 50 deg"),
    ("cart-33kg", "arm joints track theta_1 = -phi_x, theta_2 = -phi_y"),
    ("cart-33kg", "the end-effector stays in contact while pushing"),
    ("cart-33kg", "pitch over 30 deg while pushing"),
    ("cart-33kg", "pitch reference 0 -> 20 deg in about 2 s"),
    ("cart-33kg", "the cart moves (run about 10 s)"),
    ("cart-33kg", "penetrating reference goes beyond the surface"),
    ("cart-33kg", "penetration starts to fall (about 4 s) while the pitch reference keeps rising"),
    ("cart-42kg", "run completes"),
    ("cart-42kg", "tilt and tilt reference stay under 50 deg"),
    ("cart-42kg", "arm joints track theta_1 = -phi_x, theta_2 = -phi_y"),
    ("cart-42kg", "the end-effector stays in contact while pushing"),
    ("cart-42kg", "pitch over 30 deg while pushing"),
    ("cart-42kg", "pitch reference 0 -> 20 deg in about 2 s"),
    ("cart-42kg", "the cart moves (run about 10 s)"),
    ("cart-42kg", "penetrating reference goes beyond the surface"),
    ("cart-42kg", "penetration starts to fall (about 4 s) while the pitch reference keeps rising"),
    ("door-95cm", "run completes"),
    ("door-95cm", "tilt and tilt reference stay under 50 deg"),
    ("door-95cm", "arm joints track theta_1 = -phi_x, theta_2 = -phi_y"),
    ("door-95cm", "the end-effector stays in contact while pushing"),
    ("door-95cm", "door opens (run about 30 s)"),
    ("door-95cm", "pitch reference 0 -> 20 deg takes over 5 s"),
    ("door-85cm", "run completes"),
    ("door-85cm", "tilt and tilt reference stay under 50 deg"),
    ("door-85cm", "arm joints track theta_1 = -phi_x, theta_2 = -phi_y"),
    ("door-85cm", "the end-effector stays in contact while pushing"),
    ("door-85cm", "door opens (run about 30 s)"),
    ("door-85cm", "pitch reference 0 -> 20 deg takes over 5 s"),
    ("cart-42kg vs cart-33kg", "slightly higher peak pitch and pitch reference for 42 kg"),
    ("door-95cm vs carts", "slower 0 -> 20 deg pitch-reference rise on the door than on the carts"),
    (
        "door-95cm vs carts",
        "only a little penetrating reference on the door (forward update deferred until yaw matches)",
    ),
    ("door-85cm vs carts", "slower 0 -> 20 deg pitch-reference rise on the door than on the carts"),
    (
        "door-85cm vs carts",
        "only a little penetrating reference on the door (forward update deferred until yaw matches)",
    ),
    ("door-85cm vs door-95cm", "the 85 cm door needs more force than the 95 cm one"),
    ("door-85cm", "a second pitch-reference build-up (about 25-30 s in the paper)"),
];

/// What README.md ("Where the reproduction stands") states of `uam reproduce`'s runs, per
/// experiment and summary.json key: the range asserted, `[lo, hi]`, and the README's words. A
/// stated number is asserted with the margin written beside it; a bound exactly as stated. When the
/// controller's defaults change, update the numbers here and in README.md together.
struct Stated {
    id: &'static str,
    key: &'static str,
    lo: f64,
    hi: f64,
    readme: &'static str,
}

const fn within(
    id: &'static str,
    key: &'static str,
    lo: f64,
    hi: f64,
    readme: &'static str,
) -> Stated {
    Stated { id, key, lo, hi, readme }
}

const INF: f64 = f64::INFINITY;

const STATED: &[Stated] = &[
    // The wall holds contact.
    within("wall", "contact_fraction", 0.9, 1.0, "the wall holds contact (over 90 % of the time)"),
    within("wall", "pe_x_std_late_m", 0.0, 0.01, "the wall holds contact (x spread under 1 cm)"),
    // Both carts pushed over 0.3 m, peak pitch over 30 and under 50 deg, the pitch reference
    // (the paper: the pitch reference reaches 20 deg about 2 s after contact; report.md checks it).
    within("cart-33kg", "structure_displacement_m", 0.3, INF, "both carts are pushed over 0.3 m"),
    within("cart-42kg", "structure_displacement_m", 0.3, INF, "both carts are pushed over 0.3 m"),
    within("cart-33kg", "time_to_move_0p3m_s", 0.0, 10.0, "over 0.3 m (within the 10 s run)"),
    within("cart-42kg", "time_to_move_0p3m_s", 0.0, 10.0, "over 0.3 m (within the 10 s run)"),
    within("cart-33kg", "peak_pitch_deg", 30.0, 50.0, "a peak pitch over 30 deg and under 50 deg"),
    within("cart-42kg", "peak_pitch_deg", 30.0, 50.0, "a peak pitch over 30 deg and under 50 deg"),
    within("door-95cm", "time_to_open_15deg_s", 0.0, 30.0, "both doors open (over 15 deg in 30 s)"),
    within("door-85cm", "time_to_open_15deg_s", 0.0, 30.0, "both doors open (over 15 deg in 30 s)"),
    within("door-95cm", "contact_fraction", 0.9, 1.0, "with the pad in contact"),
    within("door-85cm", "contact_fraction", 0.9, 1.0, "with the pad in contact"),
    // The yaw test of line 2a never defers in these runs.
    within("door-95cm", "forward_deferred_fraction", 0.0, 0.0, "forward_deferred_fraction 0"),
    within("door-85cm", "forward_deferred_fraction", 0.0, 0.0, "forward_deferred_fraction 0"),
    // The 85 cm door building up its pitch reference again and again.
    within(
        "door-85cm",
        "pitch_ref_buildups",
        3.0,
        INF,
        "building up its pitch reference again and again",
    ),
    // The arm tracks -roll, -pitch within 1.7 deg everywhere.
    within(
        "wall",
        "arm_tracking_max_deg",
        0.0,
        1.7,
        "the arm tracks -roll, -pitch within 1.7 deg everywhere",
    ),
    within(
        "cart-33kg",
        "arm_tracking_max_deg",
        0.0,
        1.7,
        "the arm tracks -roll, -pitch within 1.7 deg everywhere",
    ),
    within(
        "cart-42kg",
        "arm_tracking_max_deg",
        0.0,
        1.7,
        "the arm tracks -roll, -pitch within 1.7 deg everywhere",
    ),
    within(
        "door-95cm",
        "arm_tracking_max_deg",
        0.0,
        1.7,
        "the arm tracks -roll, -pitch within 1.7 deg everywhere",
    ),
    within(
        "door-85cm",
        "arm_tracking_max_deg",
        0.0,
        1.7,
        "the arm tracks -roll, -pitch within 1.7 deg everywhere",
    ),
];

/// `uam reproduce --scenarios DIR --out OUT [extra]`; returns the process output.
fn reproduce(scenarios: Option<&Path>, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["reproduce", "--out", out.to_str().unwrap()];
    if let Some(d) = scenarios {
        args.extend(["--scenarios", d.to_str().unwrap()]);
    }
    args.extend(extra);
    uam(&args)
}

/// Runs `uam reproduce` on the shipped scenarios once; returns its output folder.
fn reproduced() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("reproduce");
        let out = reproduce(None, &dir, &[]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("42 of 42 observations pass"), "{stdout}");
        dir
    })
}

fn s(id: &str) -> Value {
    summary(&reproduced().join(id))
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} is {:?} in {}", v[key], v["scenario"]))
}

/// report.md's rows: `(experiment, paper, criterion, measured, result)`.
fn report_rows(dir: &Path) -> Vec<[String; 5]> {
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    report
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| experiment"))
        .map(|l| {
            let cells: Vec<String> = l
                .replace("\\|", "\u{0}")
                .split('|')
                .map(|c| c.trim().replace('\u{0}', "|"))
                .collect();
            assert_eq!(cells.len(), 7, "{l}");
            [1, 2, 3, 4, 5].map(|i| cells[i].clone())
        })
        .collect()
}

/// A copy of the shipped scenarios in a scratch folder (robot paths made absolute), `edit`ed.
fn scenario_copy(name: &str, edit: impl Fn(&str, String) -> String) -> PathBuf {
    let dir = scratch(name);
    for id in EXPERIMENTS {
        let text = edit(id, scenario_text(id));
        std::fs::write(dir.join(format!("{id}.toml")), text).unwrap();
    }
    dir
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
        assert_eq!(v["outcome"], "completed", "{id}");
    }
}

/// The 42 observations by name, in order, each PASS, and the report's count.
#[test]
fn all_42_observations_by_name_pass() {
    let dir = reproduced();
    let rows = report_rows(dir);
    let names: Vec<(&str, &str)> = rows.iter().map(|r| (r[0].as_str(), r[1].as_str())).collect();
    assert_eq!(names, OBSERVATIONS.to_vec());
    for r in &rows {
        assert_eq!(r[4], "PASS", "{} / {}: {} ({})", r[0], r[1], r[3], r[2]);
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("**42 of 42 observations pass.**"));
}

/// README.md's quoted numbers of the runs (`<!-- n: s['ID']['KEY'] ; .Nf -->VALUE<!-- /n -->`, the
/// markers `scripts/doc_numbers.py` rewrites) equal the runs' summary.json at the precision they are
/// printed with: a stale or mistyped number in README.md fails here, in `cargo test`.
#[test]
fn readme_quoted_numbers_equal_the_runs_at_their_printed_precision() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let mut checked = 0;
    let mut wrong = Vec::new();
    let mut rest = readme.as_str();
    while let Some(i) = rest.find("<!-- n: s['") {
        rest = &rest[i + "<!-- n: s['".len()..];
        let id = &rest[..rest.find('\'').unwrap()];
        let after_id = &rest[id.len() + 4..];
        let key = &after_id[..after_id.find('\'').unwrap()];
        let expr_end = rest.find("-->").unwrap();
        let expr = &rest[..expr_end];
        let scale = if expr.contains("*100") { 100.0 } else { 1.0 };
        let digits: i32 = expr
            .rsplit_once('.')
            .and_then(|(_, d)| d.trim_end_matches([' ', 'f']).parse().ok())
            .expect("format .Nf after ';'");
        let value_str = &rest[expr_end + 3..rest.find("<!-- /n -->").unwrap()];
        let quoted: f64 = value_str.trim().parse().unwrap();
        let measured = f(&s(id), key) * scale;
        if (measured - quoted).abs() > 0.5 * 10f64.powi(-digits) + 1e-9 {
            wrong.push(format!("{id} {key}: README says {quoted}, the run gives {measured}"));
        }
        checked += 1;
    }
    assert!(
        checked >= 5,
        "README.md quotes {checked} marked run numbers; expected the reproduction's"
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// Every bound README.md and report.md state of the runs, as stated ([`STATED`]).
#[test]
fn readme_numbers_hold_at_their_stated_strength() {
    let mut wrong = Vec::new();
    for c in STATED {
        let v = f(&s(c.id), c.key);
        if !(c.lo..=c.hi).contains(&v) {
            wrong.push(format!(
                "{} {} = {v}, stated [{}, {}]: \"{}\"",
                c.id, c.key, c.lo, c.hi, c.readme
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn tilt_and_tilt_reference_under_50_deg_and_arm_rms_under_2_deg_everywhere() {
    for id in EXPERIMENTS {
        let v = s(id);
        assert!(f(&v, "max_tilt_deg") < 50.0, "{id}: tilt {}", v["max_tilt_deg"]);
        assert!(f(&v, "max_tilt_ref_deg") < 50.0, "{id}: reference {}", v["max_tilt_ref_deg"]);
        assert!(f(&v, "arm_tracking_rms_deg") < 2.0, "{id}: RMS {}", v["arm_tracking_rms_deg"]);
        assert!(f(&v, "contact_fraction") > 0.9, "{id}: contact {}", v["contact_fraction"]);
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

/// The carts' peak penetration over 5 cm, peaking 1-8 s after contact and before the pitch
/// reference peaks (the penetration falling while the pitch reference still rises).
#[test]
fn carts_penetration_over_5_cm_peaking_1_to_8_s_after_contact_before_the_pitch_reference() {
    for id in ["cart-33kg", "cart-42kg"] {
        let v = s(id);
        assert!(f(&v, "max_delta_m") > 0.05, "{id}: {}", v["max_delta_m"]);
        let (dp, t0) = (f(&v, "delta_peak_after_contact_s"), f(&v, "first_contact_s"));
        assert!((1.0..=8.0).contains(&dp), "{id}: penetration peak {dp} s after contact");
        let pitch_peak = f(&v, "peak_pitch_ref_t_s");
        assert!(
            t0 + dp < pitch_peak,
            "{id}: penetration peak {} s, pitch reference peak {pitch_peak} s",
            t0 + dp
        );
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
fn door_85_cm_needs_a_larger_push_than_95_cm_and_builds_up_twice_or_more() {
    let (a, b) = (
        f(&s("door-85cm"), "mean_push_force_moving_n"),
        f(&s("door-95cm"), "mean_push_force_moving_n"),
    );
    assert!(a > b, "85 cm {a} N vs 95 cm {b} N");
    let n = f(&s("door-85cm"), "pitch_ref_buildups");
    assert!(n >= 2.0, "{n} build-ups");
}

#[test]
fn doors_have_only_a_little_penetrating_reference() {
    let cart = f(&s("cart-33kg"), "max_delta_m").min(f(&s("cart-42kg"), "max_delta_m"));
    for id in ["door-95cm", "door-85cm"] {
        let d = f(&s(id), "max_delta_m");
        assert!(d < 0.5 * cart, "{id}: {d} m vs carts' {cart} m");
    }
}

/// The doors under `dob-f` (no attitude DOB) do not open: `uam reproduce` says so, writes
/// report.md, and exits 1 naming the failed observations; with `--seeds 2` the pass rates fall below
/// `--min-pass-rate` and it exits 1 too.
#[test]
fn doors_under_dob_f_make_reproduce_exit_1() {
    let dir = scenario_copy("reproduce-dob-f", |id, t| {
        if id.starts_with("door") {
            let n = t.matches("\ncontroller = \"dob\"").count();
            assert_eq!(n, 1, "{id}");
            t.replace("\ncontroller = \"dob\"", "\ncontroller = \"dob-f\"")
        } else {
            t
        }
    });
    let out_dir = dir.join("out");
    let out = reproduce(Some(&dir), &out_dir, &[]);
    let (stdout, stderr) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    let rows = report_rows(&out_dir);
    assert_eq!(rows.len(), 42);
    let failed: Vec<_> = rows.iter().filter(|r| r[4] == "FAIL").collect();
    assert!(failed.len() >= 5, "{} failed", failed.len());
    assert!(failed.iter().all(|r| r[0].starts_with("door")), "only the doors fail: {failed:?}");
    assert!(failed.iter().any(|r| r[0] == "door-95cm" && r[1] == "door opens (run about 30 s)"));
    assert!(stdout.contains(&format!("{} of 42 observations pass", 42 - failed.len())), "{stdout}");
    assert!(stderr.contains("error: door-95cm: \"door opens (run about 30 s)\" fails"), "{stderr}");
    // Over seeds: the rates fall below --min-pass-rate.
    let out = reproduce(Some(&dir), &dir.join("seeds"), &["--seeds", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("door opens (run about 30 s)\" passes on 0/2"), "{stderr}");
    assert!(dir.join("seeds/report.md").is_file());
}

/// One threshold just missed: the 33 kg cart's run cut to end 0.05 s before the cart has moved
/// 0.3 m (read from the shipped run), so it ends at about 0.29 m: that one observation fails and
/// `uam reproduce` exits 1; every other observation still passes.
#[test]
fn one_threshold_just_missed_makes_reproduce_exit_1() {
    let t_move = f(&s("cart-33kg"), "time_to_move_0p3m_s");
    let cut = format!("duration_s = {:.2}", t_move - 0.05);
    let dir = scenario_copy("reproduce-missed", |id, t| {
        if id == "cart-33kg" {
            assert_eq!(t.matches("\nduration_s = 10.0\n").count(), 1);
            t.replace("\nduration_s = 10.0\n", &format!("\n{cut}\n"))
        } else {
            t
        }
    });
    let out_dir = dir.join("out");
    let out = reproduce(Some(&dir), &out_dir, &[]);
    let (stdout, stderr) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{cut}: {stdout}\n{stderr}");
    let failed: Vec<_> = report_rows(&out_dir).into_iter().filter(|r| r[4] == "FAIL").collect();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert_eq!(
        (failed[0][0].as_str(), failed[0][1].as_str()),
        ("cart-33kg", "the cart moves (run about 10 s)")
    );
    let moved = summary(&out_dir.join("cart-33kg"))["structure_displacement_m"].as_f64().unwrap();
    assert!(moved > 0.27 && moved < 0.3, "{moved} m");
    assert!(stdout.contains("41 of 42 observations pass"), "{stdout}");
}
