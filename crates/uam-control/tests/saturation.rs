//! The C^1 saturation Pi: identity inside, bounded, C^1, slope <= 1 (property tests).

use proptest::prelude::*;
use uam_control::saturation::SmoothSaturation;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn identity_inside_bounded_monotone_slope_at_most_one(
        l in 1e-3f64..100.0, w in 1e-3f64..100.0, u in -1e4f64..1e4, du in 1e-6f64..1.0,
    ) {
        let s = SmoothSaturation::new(l, l + w).unwrap();
        let y = s.apply(u);
        if u.abs() <= l { prop_assert_eq!(y, u); }
        prop_assert!(y.abs() <= l + w);
        prop_assert!(y.abs() <= u.abs());
        prop_assert_eq!(y.signum(), u.signum());
        // Slope in (0, 1]: monotone and 1-Lipschitz.
        // Compare against the increment the input actually got (u + du is rounded), allowing the
        // rounding of the two outputs (a few ulps of |y|).
        let u2 = u + du;
        let du_eff = u2 - u;
        let y2 = s.apply(u2);
        prop_assert!(y2 >= y);
        prop_assert!(y2 - y <= du_eff * (1.0 + 1e-12) + 4.0 * f64::EPSILON * y.abs().max(y2.abs()));
        let sl = s.slope(u);
        prop_assert!(sl > 0.0 || u.abs() > l + 18.0 * w);
        prop_assert!(sl <= 1.0);
    }

    #[test]
    fn derivative_matches_slope_and_is_continuous(l in 0.1f64..10.0, w in 0.1f64..10.0, x in -30.0f64..30.0) {
        let s = SmoothSaturation::new(l, l + w).unwrap();
        let h = 1e-6 * (l + w);
        let fd = (s.apply(x + h) - s.apply(x - h)) / (2.0 * h);
        if (x.abs() - l).abs() > 2.0 * h {
            prop_assert!((fd - s.slope(x)).abs() < 1e-5, "fd {} slope {}", fd, s.slope(x));
        }
    }
}

/// C^1 at the junction: value and slope continuous at |u| = L; the limit is the bound U.
#[test]
fn c1_at_the_junction_and_bounded_at_infinity() {
    let s = SmoothSaturation::new(2.0, 3.0).unwrap();
    for sign in [-1.0, 1.0] {
        let (a, b) = (sign * (2.0 - 1e-9), sign * (2.0 + 1e-9));
        assert!((s.apply(a) - s.apply(b)).abs() < 3e-9);
        assert!((s.slope(a) - s.slope(b)).abs() < 1e-8);
        assert_eq!(s.apply(sign * f64::INFINITY), sign * 3.0);
    }
    assert_eq!(s.apply(f64::NAN), 0.0);
    assert!(SmoothSaturation::new(3.0, 2.0).is_err());
    assert!(SmoothSaturation::new(0.0, 2.0).is_err());
}
