//! The exactly discretized Q-filter against the continuous closed form at the sample instants.

use uam_control::q_filter::{QFilter, QFilterParams};

const RATIOS: [f64; 9] = [0.01, 0.02, 0.05, 0.1, 0.3, 1.0, 2.0, 5.0, 10.0];

/// GIVEN Q = 1/(eps s + 1)^2 (a0 = 1, a1 = 2), WHEN a unit step is held (ZOH) or a ramp is fed
/// (first-order hold), THEN x1 and x2 equal the closed forms at every sample, for h/eps in [0.01, 10].
#[test]
fn critically_damped_step_and_ramp_match_closed_form() {
    let eps = 0.1;
    for r in RATIOS {
        let h = r * eps;
        let p = QFilterParams::new(1.0, 2.0, eps, h).unwrap();
        let mut zoh = QFilter::new();
        let mut foh_step = QFilter::with_state([0.0, 0.0], 1.0);
        let mut ramp = QFilter::new();
        let n = (20.0 / r).ceil() as usize; // 20 time constants
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            let t = k as f64 * h;
            zoh.step_held(&p, 1.0);
            foh_step.step_interpolated(&p, 1.0);
            ramp.step_interpolated(&p, t);
            let ex = (-t / eps).exp();
            let step = [1.0 - (1.0 + t / eps) * ex, t / (eps * eps) * ex];
            let ramp_cf = [t - 2.0 * eps + (t + 2.0 * eps) * ex, 1.0 - (1.0 + t / eps) * ex];
            for i in 0..2 {
                worst = worst
                    .max((zoh.state()[i] - step[i]).abs() * if i == 1 { eps } else { 1.0 })
                    .max((foh_step.state()[i] - step[i]).abs() * if i == 1 { eps } else { 1.0 })
                    .max((ramp.state()[i] - ramp_cf[i]).abs());
            }
            // The exact second derivative of x1: s^2 Q w for the step is (1 - t/eps) e^{-t/eps} / eps^2.
            let acc = p.second_derivative(&zoh.state(), 1.0);
            assert!(
                (acc - (1.0 - t / eps) * ex / (eps * eps)).abs() * eps * eps < 1e-9,
                "h/eps {r}"
            );
        }
        assert!(worst < 1e-9, "h/eps = {r}: worst error {worst:e}");
    }
}

/// GIVEN an under- and an over-damped Q-filter, WHEN a unit step is held, THEN x1 equals the closed
/// form from the poles at every sample, for h/eps in [0.01, 10].
#[test]
fn under_and_over_damped_steps_match_closed_form() {
    let eps = 0.05;
    for (a0, a1) in [(1.0, 1.5), (1.0, 3.0), (2.0, 2.2)] {
        // Poles of eps^2 s^2 + a1 eps s + a0.
        let disc: f64 = a1 * a1 - 4.0 * a0;
        for r in RATIOS {
            let h = r * eps;
            let p = QFilterParams::new(a0, a1, eps, h).unwrap();
            let mut f = QFilter::new();
            for k in 1..=((20.0 / r).ceil() as usize) {
                let t = k as f64 * h;
                f.step_held(&p, 1.0);
                let cf = if disc < 0.0 {
                    let sigma = -a1 / (2.0 * eps);
                    let w = (-disc).sqrt() / (2.0 * eps);
                    1.0 - (sigma * t).exp() * ((w * t).cos() - sigma / w * (w * t).sin())
                } else {
                    let r1 = (-a1 + disc.sqrt()) / (2.0 * eps);
                    let r2 = (-a1 - disc.sqrt()) / (2.0 * eps);
                    1.0 + (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r1 - r2)
                };
                assert!((f.output() - cf).abs() < 1e-9, "a0 {a0} a1 {a1} h/eps {r} t {t}");
            }
        }
    }
}

/// GIVEN any h/eps from 0.01 to 10 (and beyond), THEN the transition matrix has spectral radius < 1
/// and an alternating input gives a bounded response (stability where forward Euler diverges).
#[test]
fn stable_for_every_ratio() {
    for r in [0.01, 0.1, 1.0, 2.0, 4.0, 10.0, 100.0] {
        let p = QFilterParams::new(1.0, 2.0, 0.1, 0.1 * r).unwrap();
        let a = p.transition();
        let tr = a[0][0] + a[1][1];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        // Eigenvalues of a real 2x2: |lambda| < 1 iff |det| < 1 and |tr| < 1 + det.
        assert!(det.abs() < 1.0 && tr.abs() < 1.0 + det, "h/eps {r}: tr {tr} det {det}");
        let mut f = QFilter::new();
        for k in 0..10_000 {
            f.step_held(&p, if k % 2 == 0 { 1.0 } else { -1.0 });
            assert!(f.output().abs() <= 1.0 + 1e-12 && f.rate().is_finite());
        }
    }
}

/// GIVEN a0/a1^2 >= 1/2 or non-positive values, THEN construction fails naming the parameter.
#[test]
fn rejects_bad_coefficients() {
    let e = QFilterParams::new(1.0, 1.0, 0.1, 0.01).unwrap_err();
    assert_eq!(e.path(), "q_filter.a0/a1^2");
    assert_eq!(QFilterParams::new(1.0, 2.0, 0.0, 0.01).unwrap_err().path(), "q_filter.eps_s");
    assert_eq!(QFilterParams::new(1.0, 2.0, 0.1, -1.0).unwrap_err().path(), "q_filter.period_s");
}
