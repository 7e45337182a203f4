//! The Theorem-1 check: the deviation `sup_t |q_u(t) - q_u_bar(t)|` of the actual closed loop from
//! the nominal closed loop (7) driven by the same reference history.
//!
//! With the horizontal PD of docs/CONTROLLER.md (the reference is a setpoint, no feed-forward), the nominal
//! closed loop is `q_u_bar'' = G_u_bar Phi_0 = K_p (q_u,r - q_u_bar) - K_d q_u_bar'`. It is simulated
//! at the position-loop ticks of the run with the command held between ticks (zero-order hold, the
//! double integrator integrated exactly), from the run's initial CoM at rest, so the comparison
//! shares the outer loop, its sampling and the reference; what is left is what the DOB has to
//! remove: the contact force, attitude lag, model error, noise and delay.

/// One position-loop tick of a run: time, the CoM reference `q_u,r` and the actual CoM `q_u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Time \[s\].
    pub t_s: f64,
    /// Horizontal CoM reference `q_u,r` \[m\].
    pub q_ref_m: [f64; 2],
    /// Actual horizontal CoM `q_u` \[m\].
    pub q_m: [f64; 2],
}

/// The nominal closed loop sampled at the ticks (same length as `ticks`), starting at the first
/// tick's CoM at rest. `kp` [1/s^2], `kd` [1/s].
pub fn nominal_trajectory(ticks: &[Tick], kp: f64, kd: f64) -> Vec<[f64; 2]> {
    let Some(first) = ticks.first() else { return Vec::new() };
    let mut q = first.q_m;
    let mut v = [0.0; 2];
    let mut out = Vec::with_capacity(ticks.len());
    for (k, tick) in ticks.iter().enumerate() {
        out.push(q);
        let Some(next) = ticks.get(k + 1) else { break };
        let h = next.t_s - tick.t_s;
        for i in 0..2 {
            let a = kp * (tick.q_ref_m[i] - q[i]) - kd * v[i];
            q[i] += v[i] * h + 0.5 * a * h * h;
            v[i] += a * h;
        }
    }
    out
}

/// `sup_k |q_u(t_k) - q_u_bar(t_k)|` over the ticks with `t >= from_s` \[m\] (0 for no ticks).
pub fn deviation(ticks: &[Tick], kp: f64, kd: f64, from_s: f64) -> f64 {
    nominal_trajectory(ticks, kp, kd)
        .iter()
        .zip(ticks)
        .filter(|(_, t)| t.t_s >= from_s)
        .map(|(n, t)| (t.q_m[0] - n[0]).hypot(t.q_m[1] - n[1]))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks_of(h: f64, t_end: f64, actual: impl Fn(f64) -> [f64; 2]) -> Vec<Tick> {
        let n = (t_end / h).round() as usize;
        (0..=n)
            .map(|k| {
                let t = k as f64 * h;
                Tick { t_s: t, q_ref_m: [1.0, -0.5], q_m: actual(t) }
            })
            .collect()
    }

    /// A plant that IS the nominal loop (same ZOH) deviates by rounding only.
    #[test]
    fn nominal_plant_has_zero_deviation() {
        let mut ticks = ticks_of(0.01, 5.0, |_| [0.0; 2]);
        let nominal = nominal_trajectory(&ticks, 4.0, 4.0);
        for (t, n) in ticks.iter_mut().zip(&nominal) {
            t.q_m = *n;
        }
        assert!(deviation(&ticks, 4.0, 4.0, 0.0) < 1e-12);
    }

    /// Against the continuous critically damped response `1 - (1 + w t) e^(-w t)` (kp = w^2,
    /// kd = 2 w), the sampled nominal loop deviates by O(h): halving h halves the deviation.
    #[test]
    fn sampled_nominal_converges_to_continuous_loop_at_first_order() {
        let w = 2.0;
        let cont = |t: f64| {
            let s = 1.0 - (1.0 + w * t) * (-w * t).exp();
            [s, -0.5 * s]
        };
        let d: Vec<f64> = [0.02, 0.01, 0.005]
            .iter()
            .map(|&h| deviation(&ticks_of(h, 6.0, cont), w * w, 2.0 * w, 0.0))
            .collect();
        assert!(d[0] > 1e-3 && d[0] < 0.05, "{d:?}");
        for k in 0..2 {
            let ratio = d[k] / d[k + 1];
            assert!((1.8..2.2).contains(&ratio), "{d:?}");
        }
        // The final value is the reference.
        let tr = nominal_trajectory(&ticks_of(0.01, 20.0, cont), w * w, 2.0 * w);
        let last = tr.last().unwrap();
        assert!((last[0] - 1.0).abs() < 1e-6 && (last[1] + 0.5).abs() < 1e-6);
    }

    /// A constant offset of the actual CoM shows up as the deviation (after the start).
    #[test]
    fn blocked_plant_deviates_by_the_reference_distance() {
        let ticks = ticks_of(0.01, 30.0, |_| [0.0, 0.0]);
        let d = deviation(&ticks, 4.0, 4.0, 0.0);
        assert!((d - 1.25f64.sqrt()).abs() < 1e-6, "{d}");
        assert_eq!(deviation(&[], 4.0, 4.0, 0.0), 0.0);
    }
}
