//! `uam compare` end to end: every variant on the same scenario and seed, a table with one row per
//! controller in the requested order, the overlay figure, and a clear error for a bad list.

use std::path::Path;
use std::process::Command;

#[test]
fn compare_writes_one_row_per_controller_and_refuses_unknown_names() {
    let d = std::env::temp_dir().join(format!("uam-compare-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let robot = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots/s500-2dof.toml")
        .canonicalize()
        .unwrap();
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cart-42kg.toml"),
    )
    .unwrap();
    let src = src
        .replace("duration_s = 10.0", "duration_s = 2.0")
        .replace("\"../robots/s500-2dof.toml\"", &format!("\"{}\"", robot.display()));
    let scen = d.join("short.toml");
    std::fs::write(&scen, src).unwrap();
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_uam"))
        .args([
            "compare",
            scen.to_str().unwrap(),
            "--controllers",
            "dob,pd,pid",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[0].starts_with("controller,outcome,success,tracking_rms_m"), "{}", lines[0]);
    let names: Vec<&str> = lines[1..].iter().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(names, ["dob", "pd", "pid"]);
    // Same seed for all: each run's summary says so.
    for c in ["dob", "pd", "pid"] {
        let s = std::fs::read_to_string(out.join(c).join("summary.json")).unwrap();
        assert!(s.contains("\"seed\": 42"), "{s}");
        assert!(s.contains(&format!("\"controller\": \"{c}\"")), "{s}");
    }
    assert!(std::fs::read_to_string(out.join("compare.md")).unwrap().contains("| dob |"));
    assert!(out.join("overlay.png").is_file() && out.join("overlay.svg").is_file());
    let bad = Command::new(env!("CARGO_BIN_EXE_uam"))
        .args(["compare", scen.to_str().unwrap(), "--controllers", "pd,lqr"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.starts_with("error: --controllers") && err.contains(uam_control::Variant::NAMES),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
