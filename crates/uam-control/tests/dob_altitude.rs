//! The altitude channel of the fully-actuated DOB (22) on the toy plant `m_true z'' = c T - m_true g + f`
//! (mass 20 % above nominal, constant force, 25 deg of fixed tilt), against the nominal closed loop.

use uam_control::dob_fully_actuated::{AltitudeDob, AltitudeDobParams, FullyActuatedChannelParams};
use uam_control::math::GRAVITY_M_S2;
use uam_control::position::{PdGains, altitude_pd};
use uam_control::q_filter::QFilterParams;
use uam_control::saturation::SmoothSaturation;
use uam_control::velocity_estimator::VelocityEstimator;

const H: f64 = 0.01;
const M_NOM: f64 = 2.7;

fn run(eps: Option<f64>, m_true: f64, force_n: f64) -> (Vec<f64>, f64) {
    let gains = PdGains { kp_per_s2: 16.0, kd_per_s: 8.0 };
    let lambda = M_NOM.sqrt();
    let p = eps.map(|eps| AltitudeDobParams {
        channel: FullyActuatedChannelParams {
            filter: QFilterParams::new(1.0, 2.0, eps, H).unwrap(),
            saturation: SmoothSaturation::new(4.0 * lambda, 6.0 * lambda).unwrap(),
            lambda,
        },
        mass_kg: M_NOM,
        gravity_m_s2: GRAVITY_M_S2,
    });
    let vf = QFilterParams::new(1.0, 2.0, 0.02, H).unwrap();
    let mut est = VelocityEstimator::<1>::new();
    let mut dob = AltitudeDob::new();
    let cc = 25f64.to_radians().cos();
    let (mut z, mut v) = (1.0f64, 0.0f64);
    let mut traj = Vec::new();
    let mut d_hat = 0.0;
    for _ in 0..800 {
        traj.push(z);
        let (vz, _) = est.update(&vf, &[z]);
        let mut t = altitude_pd(&gains, M_NOM, 1.5, z, vz[0], cc);
        if let Some(p) = &p {
            let (c, dt) = dob.update(p, z, cc);
            t += dt;
            d_hat = -c.u / lambda;
            dob.commit(p, t, cc);
        }
        for _ in 0..10 {
            let a = (cc * t + force_n) / m_true - GRAVITY_M_S2;
            v += 0.001 * a;
            z += 0.001 * v;
        }
    }
    (traj, d_hat)
}

/// GIVEN a 20 % heavier vehicle and a -4 N force, WHEN the altitude DOB runs with eps = 0.2 ... 0.025 s,
/// THEN sup_t |z - z_nominal| falls monotonically, and the estimate converges to the lumped
/// disturbance (in acceleration units of the nominal model).
#[test]
fn altitude_dob_recovers_nominal_response() {
    let (m_true, f) = (1.2 * M_NOM, -4.0);
    let (nominal, _) = run(None, M_NOM, 0.0);
    let sup = |a: &[f64]| a.iter().zip(&nominal).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let without = sup(&run(None, m_true, f).0);
    println!("no DOB: sup|z - z_nom| = {without:.4} m");
    let mut prev = f64::INFINITY;
    for eps in [0.2, 0.1, 0.05, 0.025] {
        let (traj, d_hat) = run(Some(eps), m_true, f);
        let dev = sup(&traj);
        // At rest: c T = m_true g - f, nominal model z'' = c T / m - g, so the lumped disturbance is
        // z'' - (c T / m - g) = -((m_true g - f) / m - g).
        let d_true = -((m_true * GRAVITY_M_S2 - f) / M_NOM - GRAVITY_M_S2);
        println!(
            "eps_z = {eps:5} s: sup|z - z_nom| = {dev:.5} m, d_hat {d_hat:.5} vs {d_true:.5} m/s^2"
        );
        assert!(dev < prev && dev < without);
        assert!((d_hat - d_true).abs() < 1e-6, "{d_hat} vs {d_true}");
        assert!((traj.last().unwrap() - 1.5).abs() < 1e-6);
        prev = dev;
    }
    assert!(prev < 0.2 * without);
}
