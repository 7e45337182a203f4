//! Joint servo model (Dynamixel-like): a cascaded position loop and velocity loop with a speed
//! limit and a torque limit:
//! `w_cmd = clamp(k_p (q_ref - q), +-w_max)`, `tau = clamp(k_v (w_cmd - q_dot), +-tau_max)`.
//! At rest the servo holds a load torque `tau` with a position offset `tau / (k_p k_v)`
//! ([`reference_for_holding_torque_rad`]).
// Frame-annotated names (p_WB, w_B, R_WB) follow the project's convention.
#![allow(non_snake_case)]

use uam_model::ServoParams;

/// The servo's joint torque [N m] for a position reference, joint angle and rate.
#[inline]
pub fn servo_torque_n_m(servo: &ServoParams, q_ref_rad: f64, q_rad: f64, q_dot_rad_s: f64) -> f64 {
    let w = (servo.position_gain_per_s * (q_ref_rad - q_rad))
        .clamp(-servo.speed_limit_rad_s, servo.speed_limit_rad_s);
    (servo.velocity_gain_n_m_s_per_rad * (w - q_dot_rad_s))
        .clamp(-servo.torque_limit_n_m, servo.torque_limit_n_m)
}

/// [`servo_torque_n_m`] (the same value) and which of its clamps are active, as the world's mode
/// bits for the joint: bit 0 the speed command above its limit, bit 1 below minus it, bits 2 and
/// 3 the torque likewise (the laws' kinks, `World::mode_of`).
#[inline]
pub fn servo_torque_and_clamps(
    servo: &ServoParams,
    q_ref_rad: f64,
    q_rad: f64,
    q_dot_rad_s: f64,
) -> (f64, u32) {
    let side = |v: f64, lim: f64| u32::from(v > lim) | (u32::from(v < -lim) << 1);
    let w = servo.position_gain_per_s * (q_ref_rad - q_rad);
    let wc = clamp_symmetric(w, servo.speed_limit_rad_s);
    let tau = servo.velocity_gain_n_m_s_per_rad * (wc - q_dot_rad_s);
    let bits = side(w, servo.speed_limit_rad_s) | (side(tau, servo.torque_limit_n_m) << 2);
    (clamp_symmetric(tau, servo.torque_limit_n_m), bits)
}

/// `v.clamp(-lim, lim)` for a validated limit `lim >= 0` (the same value for every `v`, a NaN
/// included) without `f64::clamp`'s check of its bounds, which a validated limit never fails.
#[inline(always)]
fn clamp_symmetric(v: f64, lim: f64) -> f64 {
    // `f64::clamp`'s body without its assertion.
    let mut x = v;
    if x < -lim {
        x = -lim;
    }
    if x > lim {
        x = lim;
    }
    x
}

/// The position reference at which the servo, at rest at `q_rad`, produces `torque_n_m`; `None` if
/// that torque is beyond the torque limit or needs a commanded speed beyond the speed limit.
pub fn reference_for_holding_torque_rad(
    servo: &ServoParams,
    q_rad: f64,
    torque_n_m: f64,
) -> Option<f64> {
    let w = torque_n_m / servo.velocity_gain_n_m_s_per_rad;
    (torque_n_m.abs() < servo.torque_limit_n_m && w.abs() < servo.speed_limit_rad_s)
        .then(|| q_rad + w / servo.position_gain_per_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_region_limits_and_holding_reference() {
        let s = ServoParams::default();
        // Linear region: tau = k_v (k_p e - q_dot).
        let t = servo_torque_n_m(&s, 0.01, 0.0, 0.05);
        assert!(
            (t - s.velocity_gain_n_m_s_per_rad * (s.position_gain_per_s * 0.01 - 0.05)).abs()
                < 1e-15
        );
        // Large error: speed-limited command, then the torque limit.
        let t = servo_torque_n_m(&s, 10.0, 0.0, 0.0);
        assert!((t - s.velocity_gain_n_m_s_per_rad * s.speed_limit_rad_s).abs() < 1e-12);
        let t = servo_torque_n_m(&s, 10.0, 0.0, -100.0);
        assert_eq!(t, s.torque_limit_n_m);
        // A moving joint at the speed limit gets no more push.
        assert!(servo_torque_n_m(&s, 10.0, 0.0, s.speed_limit_rad_s).abs() < 1e-12);
        let r = reference_for_holding_torque_rad(&s, 0.2, 0.3).unwrap();
        assert!((servo_torque_n_m(&s, r, 0.2, 0.0) - 0.3).abs() < 1e-12);
        assert!(reference_for_holding_torque_rad(&s, 0.0, 5.0).is_none());
    }

    /// The torque of the fused function is `servo_torque_n_m`'s, and its bits flag exactly the
    /// clamps that act, over errors and rates inside and beyond both limits.
    #[test]
    fn torque_and_clamps_agree_with_the_torque_and_the_limits() {
        let s = ServoParams::default();
        let (kp, kv) = (s.position_gain_per_s, s.velocity_gain_n_m_s_per_rad);
        for e in [-10.0, -0.5, -0.01, 0.0, 0.003, 0.2, 10.0] {
            for qd in [-100.0, -3.0, -0.05, 0.0, 0.05, 3.0, 100.0] {
                let (t, bits) = servo_torque_and_clamps(&s, 0.3 + e, 0.3, qd);
                assert_eq!(t, servo_torque_n_m(&s, 0.3 + e, 0.3, qd), "{e} {qd}");
                let w = kp * ((0.3 + e) - 0.3);
                let wc = w.clamp(-s.speed_limit_rad_s, s.speed_limit_rad_s);
                let tau = kv * (wc - qd);
                let want = u32::from(w > s.speed_limit_rad_s)
                    | (u32::from(w < -s.speed_limit_rad_s) << 1)
                    | (u32::from(tau > s.torque_limit_n_m) << 2)
                    | (u32::from(tau < -s.torque_limit_n_m) << 3);
                assert_eq!(bits, want, "{e} {qd}");
                assert_eq!(bits & 3 != 0, w.abs() > s.speed_limit_rad_s);
            }
        }
        // Both clamps at once, both signs.
        assert_eq!(servo_torque_and_clamps(&s, 10.0, 0.0, -100.0).1, 0b0101);
        assert_eq!(servo_torque_and_clamps(&s, -10.0, 0.0, 100.0).1, 0b1010);
    }
}
