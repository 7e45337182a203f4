//! The push's yaw-moment cap (`dob_horizontal::push_moment_cap`, `dob.push_moment_limit_n_m`): the
//! commanded push along the face's normal is held at `M / (L |sin psi|)`, the tangential command is
//! untouched, a command that does not push is never changed, and the cap is off for `dob-paper`.

use proptest::prelude::*;
use uam_control::dob_horizontal::push_moment_cap;
use uam_control::{ControllerConfig, ControllerParams, Variant, VehicleNominal};

const L: f64 = 0.45;
const M_KG: f64 = 2.0;

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Closed form: 10 m/s^2 along a face normal at 30 deg, 10 deg of heading error, 0.4 N m: the push
/// left is exactly the one whose moment is 0.4 N m, and only the normal component moved.
#[test]
fn the_push_left_has_exactly_the_moment_limit() {
    let (s, c) = 30f64.to_radians().sin_cos();
    let n = [c, s];
    let t = [-s, c];
    let a = [10.0 * n[0] + 2.0 * t[0], 10.0 * n[1] + 2.0 * t[1]];
    for psi_deg in [10.0_f64, -10.0] {
        let cut = push_moment_cap(a, n, M_KG, L, psi_deg.to_radians(), 0.4);
        let left = [a[0] - cut[0], a[1] - cut[1]];
        let moment = L * M_KG * dot(left, n) * psi_deg.to_radians().sin().abs();
        assert!((moment - 0.4).abs() < 1e-12, "{moment}");
        assert!((dot(left, t) - 2.0).abs() < 1e-12, "tangential {}", dot(left, t));
        let a_max = 0.4 / (L * M_KG * 10f64.to_radians().sin());
        assert!((dot(cut, n) - (10.0 - a_max)).abs() < 1e-12);
    }
}

/// On the face's heading, below the limit, pulling away, or with the limit off: nothing is cut.
#[test]
fn nothing_is_cut_inside_the_limit_or_when_off() {
    let n = [1.0, 0.0];
    assert_eq!(push_moment_cap([10.0, 0.0], n, M_KG, L, 0.0, 0.4), [0.0, 0.0]);
    // 1 m/s^2 at 10 deg: 0.45 * 2 * 1 * sin(10 deg) = 0.156 N m < 0.4.
    assert_eq!(push_moment_cap([1.0, 0.5], n, M_KG, L, 0.17, 0.4), [0.0, 0.0]);
    assert_eq!(push_moment_cap([-10.0, 0.0], n, M_KG, L, 0.5, 0.4), [0.0, 0.0]);
    for off in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert_eq!(push_moment_cap([10.0, 0.0], n, M_KG, L, 0.5, off), [0.0, 0.0], "{off}");
    }
    assert_eq!(push_moment_cap([10.0, 0.0], n, M_KG, L, f64::NAN, 0.4), [0.0, 0.0]);
    assert_eq!(push_moment_cap([f64::NAN, 0.0], n, M_KG, L, 0.5, 0.4), [0.0, 0.0]);
}

/// The recommended `dob` caps at the documented 0.4 N m; `dob-paper` (the printed design) and a
/// limit of 0 have no cap; a negative limit is refused naming the field.
#[test]
fn the_cap_is_the_robust_dob_s_and_validated() {
    let p = |c: ControllerConfig, v| ControllerParams::new(c, VehicleNominal::s500(), v);
    let c = ControllerConfig::default();
    assert_eq!(c.dob.push_moment_limit_n_m, 0.4);
    assert_eq!(p(c, Variant::Dob).unwrap().push_moment_limit_n_m, 0.4);
    assert!(p(c, Variant::DobPaper).unwrap().push_moment_limit_n_m.is_infinite());
    let mut off = c;
    off.dob.push_moment_limit_n_m = 0.0;
    assert!(p(off, Variant::Dob).unwrap().push_moment_limit_n_m.is_infinite());
    let mut bad = c;
    bad.dob.push_moment_limit_n_m = -0.1;
    let e = p(bad, Variant::Dob).unwrap_err().to_string();
    assert!(e.contains("push_moment_limit_n_m"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]
    /// For any finite command, face and heading: the cut is finite, along the normal, never adds
    /// push, and what is left has at most the limit's moment (or was under it and is untouched).
    #[test]
    fn the_cut_never_adds_push_and_bounds_the_moment(
        ax in -50.0..50.0_f64, ay in -50.0..50.0_f64, yaw_s in -4.0..4.0_f64,
        psi in -3.2..3.2_f64, limit in 0.01..2.0_f64, lever in 0.0..1.0_f64, m in 0.5..5.0_f64,
    ) {
        let n = [yaw_s.cos(), yaw_s.sin()];
        let a = [ax, ay];
        let cut = push_moment_cap(a, n, m, lever, psi, limit);
        prop_assert!(cut[0].is_finite() && cut[1].is_finite());
        let along = dot(cut, n);
        prop_assert!(along >= 0.0);
        prop_assert!((cut[0] - along * n[0]).abs() < 1e-9 && (cut[1] - along * n[1]).abs() < 1e-9);
        let left = [a[0] - cut[0], a[1] - cut[1]];
        let moment = lever * m * dot(left, n).max(0.0) * psi.sin().abs();
        prop_assert!(moment <= limit * (1.0 + 1e-9) || along == 0.0);
    }
}
