//! The horizontal DOB (8) in closed loop with the nominal outer loop on the toy plant
//! `q'' = G_u Phi + d` (ideal attitude, wrong thrust), against the nominal closed loop (7).

use uam_control::dob_horizontal::{HorizontalDob, HorizontalDobParams};
use uam_control::math::{GRAVITY_M_S2, psi_times};
use uam_control::position::{PdGains, horizontal_pd};
use uam_control::q_filter::QFilterParams;
use uam_control::saturation::SmoothSaturation;
use uam_control::velocity_estimator::VelocityEstimator;

const H: f64 = 0.01; // position-loop period [s]
const SUBSTEPS: usize = 10; // plant RK4 steps per control period
const T_END: f64 = 12.0;
const YAW: f64 = 0.6;
const GAINS: PdGains = PdGains { kp_per_s2: 4.0, kd_per_s: 4.0 };

/// A disturbance acceleration [m/s^2] in W as a function of time.
type Dist = fn(f64) -> [f64; 2];

fn constant(_t: f64) -> [f64; 2] {
    [1.5, -1.0]
}
fn slowly_varying(t: f64) -> [f64; 2] {
    [1.5 + 0.5 * (0.5 * t).sin(), -1.0 + 0.3 * (0.3 * t).cos()]
}

struct Run {
    q: Vec<[f64; 2]>,
    /// Final `|d_hat - d_lumped|` [m/s^2].
    final_estimate_error: f64,
}

/// Integrates `q'' = (t_ratio g) Psi Phi + d(t)` with `Phi` held over each control period.
fn simulate(eps_u: Option<f64>, thrust_ratio: f64, d: Dist) -> Run {
    let g_bar = GRAVITY_M_S2; // T_bar / m_c
    let vel_filter = QFilterParams::new(1.0, 2.0, 0.02, H).unwrap();
    let dob_p = eps_u.map(|eps| HorizontalDobParams {
        filter: QFilterParams::new(1.0, 2.0, eps, H).unwrap(),
        saturation: SmoothSaturation::new(9.0, 12.0).unwrap(),
        g_bar_m_s2: g_bar,
    });
    let mut dob = HorizontalDob::new();
    let mut vel = VelocityEstimator::<2>::new();
    let (mut q, mut v) = ([0.0f64; 2], [0.0f64; 2]);
    let q_r = [1.0, -0.5];
    let mut out = Vec::new();
    let mut est_err = f64::NAN;
    let n = (T_END / H) as usize;
    for k in 0..n {
        let t = k as f64 * H;
        out.push(q);
        let (v_hat, _) = vel.update(&vel_filter, &q);
        let (phi_0, _) = horizontal_pd(&GAINS, g_bar, q_r, q, v_hat, YAW);
        let phi = match &dob_p {
            Some(p) => {
                let c = dob.update(p, q, phi_0, YAW.sin(), YAW.cos());
                dob.commit(p, c.phi_r, YAW);
                // Lumped disturbance: d + (G_u - G_u_bar) Phi.
                let a = psi_times(YAW, &c.phi_r);
                let dd = d(t);
                let lumped = [
                    dd[0] + (thrust_ratio - 1.0) * g_bar * a[0],
                    dd[1] + (thrust_ratio - 1.0) * g_bar * a[1],
                ];
                est_err = ((-c.u_u_m_s2[0] - lumped[0]).powi(2)
                    + (-c.u_u_m_s2[1] - lumped[1]).powi(2))
                .sqrt();
                c.phi_r
            }
            None => phi_0,
        };
        let acc_u = psi_times(YAW, &phi);
        let g = thrust_ratio * g_bar;
        let f = |t: f64, _q: [f64; 2], v: [f64; 2]| {
            let dd = if eps_u.is_some() || thrust_ratio != 1.0 { d(t) } else { [0.0, 0.0] };
            (v, [g * acc_u[0] + dd[0], g * acc_u[1] + dd[1]])
        };
        let dt = H / SUBSTEPS as f64;
        for s in 0..SUBSTEPS {
            let t0 = t + s as f64 * dt;
            let add = |a: [f64; 2], b: [f64; 2], c: f64| [a[0] + c * b[0], a[1] + c * b[1]];
            let (k1q, k1v) = f(t0, q, v);
            let (k2q, k2v) = f(t0 + dt / 2.0, add(q, k1q, dt / 2.0), add(v, k1v, dt / 2.0));
            let (k3q, k3v) = f(t0 + dt / 2.0, add(q, k2q, dt / 2.0), add(v, k2v, dt / 2.0));
            let (k4q, k4v) = f(t0 + dt, add(q, k3q, dt), add(v, k3v, dt));
            for i in 0..2 {
                q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
                v[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
    }
    Run { q: out, final_estimate_error: est_err }
}

fn sup_deviation(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// GIVEN a constant or slowly varying disturbance and a thrust 25 % low or 30 % high, WHEN the DOB runs
/// with eps_u = 0.4, 0.2, 0.1, 0.05 s at 100 Hz, THEN the estimate converges to the lumped disturbance
/// and sup_t |q - q_nominal| falls monotonically with eps_u (Theorem 1), far below the no-DOB deviation.
#[test]
fn theorem_1_recovery_improves_as_eps_shrinks() {
    // Nominal closed loop (7): same discrete outer loop, nominal plant, no disturbance, no DOB.
    let nominal = simulate(None, 1.0, constant);
    for (name, d) in [("constant", constant as Dist), ("slowly varying", slowly_varying as Dist)] {
        for thrust_ratio in [0.75, 1.3] {
            let without = sup_deviation(&simulate(None, thrust_ratio, d).q, &nominal.q);
            println!("{name} d, T/T_bar = {thrust_ratio}: no DOB sup|q - q_nom| = {without:.4} m");
            let mut prev = f64::INFINITY;
            for eps in [0.4, 0.2, 0.1, 0.05] {
                let run = simulate(Some(eps), thrust_ratio, d);
                let dev = sup_deviation(&run.q, &nominal.q);
                println!(
                    "  eps_u = {eps:4} s: sup|q - q_nom| = {dev:.5} m, final |d_hat - d| = {:.2e} m/s^2",
                    run.final_estimate_error
                );
                assert!(dev < prev, "deviation must fall with eps: {dev} after {prev}");
                assert!(dev < 0.5 * without, "DOB must beat no DOB: {dev} vs {without}");
                // A slowly varying d is tracked with the Q-filter's lag: about 2 eps |d_dot|
                // (|d_dot| <= 0.3 m/s^3 here), with a 50 % margin.
                let tol = if name == "constant" { 1e-6 } else { 1.5 * 2.0 * eps * 0.3 };
                assert!(
                    run.final_estimate_error < tol,
                    "estimate error {}",
                    run.final_estimate_error
                );
                prev = dev;
            }
        }
    }
}
