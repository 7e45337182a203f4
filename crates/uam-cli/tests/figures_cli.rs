//! The run figure shows what the paper is about: a contact panel (true contact force, the DOB's
//! estimate, the penetration delta) with its legend entries in every run's `figure.svg`, and the
//! door angle on a door's figure (the displacement on a cart's).

mod common;
use common::{scratch, uam};

fn figure_svg(scenario: &str, dir: &std::path::Path) -> String {
    let out = uam(&["run", &format!("scenarios/{scenario}.toml"), "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::read_to_string(dir.join("figure.svg")).unwrap()
}

const CONTACT_LEGEND: [&str; 3] =
    ["true contact force |f_c,xy| [N]", "DOB estimate m_c |d_u_hat| [N]", "penetration delta [cm]"];

#[test]
fn door_figure_has_the_contact_panel_and_the_door_angle() {
    let dir = scratch("fig-door");
    let svg = figure_svg("door-85cm", &dir);
    for entry in CONTACT_LEGEND {
        assert!(svg.contains(entry), "figure.svg lacks the legend entry {entry:?}");
    }
    assert!(svg.contains("contact force [N]"), "contact panel axis title missing");
    assert!(svg.contains("door angle [deg]"), "door figure without the door angle");
    assert!(svg.contains("time [s]"));
    // The time axis ends at 30 s and its last tick is written whole ("30", not "30.0" clipped).
    assert!(svg.contains("\n30\n</text>"), "last time tick missing");
}

#[test]
fn cart_figure_has_the_contact_panel_and_the_displacement() {
    let dir = scratch("fig-cart");
    let svg = figure_svg("cart-33kg", &dir);
    for entry in CONTACT_LEGEND {
        assert!(svg.contains(entry), "figure.svg lacks the legend entry {entry:?}");
    }
    assert!(svg.contains("structure displacement [m]"));
    assert!(!svg.contains("door angle"), "a cart figure shows no door angle");
}
