//! Rotor model: thrust `f = k_f w^2` along +z_B, drag (reaction) torque `-+ (k_m/k_f) f` along z_B
//! (ccw rotors push the body along -z_B), and a first-order lag of the rotor speed towards the speed
//! of the commanded (clamped) thrust: `w_dot = (w_cmd - w) / T`, `w_cmd = sqrt(clamp(f_cmd) / k_f)`.
//! Rotor inertia (gyroscopic) effects are neglected.
// Frame-annotated names (p_WB, w_B, R_WB) follow the project's convention.
#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_model::RotorParams;

/// Commanded thrust clamped to the rotor's limits \[N\] (a non-finite command maps to the minimum).
#[inline]
pub fn clamp_thrust_n(rotor: &RotorParams, thrust_cmd_n: f64) -> f64 {
    if thrust_cmd_n.is_nan() {
        return rotor.thrust_min_n;
    }
    thrust_cmd_n.clamp(rotor.thrust_min_n, rotor.thrust_max_n)
}

/// Rotor speed that gives a thrust [rad/s] (after clamping to the limits).
#[inline]
pub fn speed_for_thrust_rad_s(rotor: &RotorParams, thrust_n: f64) -> f64 {
    (clamp_thrust_n(rotor, thrust_n) / rotor.k_f).sqrt()
}

/// Thrust at a rotor speed \[N\].
#[inline]
pub fn thrust_n(rotor: &RotorParams, speed_rad_s: f64) -> f64 {
    rotor.k_f * speed_rad_s * speed_rad_s
}

/// Drag torque on the body along z_B for a thrust [N m].
#[inline]
pub fn drag_torque_n_m(rotor: &RotorParams, thrust_n: f64) -> f64 {
    rotor.spin.drag_sign() * rotor.drag_to_thrust_m * thrust_n
}

/// Rotor-speed derivative [rad/s^2] under a thrust command.
#[inline]
pub fn speed_derivative_rad_s2(rotor: &RotorParams, speed_rad_s: f64, thrust_cmd_n: f64) -> f64 {
    speed_derivative_toward_rad_s2(rotor, speed_rad_s, speed_for_thrust_rad_s(rotor, thrust_cmd_n))
}

/// [`speed_derivative_rad_s2`] toward the commanded speed `cmd_speed_rad_s` already computed
/// ([`speed_for_thrust_rad_s`] of the command): `(w_cmd - w) / T`.
#[inline]
pub fn speed_derivative_toward_rad_s2(
    rotor: &RotorParams,
    speed_rad_s: f64,
    cmd_speed_rad_s: f64,
) -> f64 {
    (cmd_speed_rad_s - speed_rad_s) / rotor.time_constant_s
}

/// Total rotor wrench on the base in B: force \[N\] and torque about B's origin [N m].
#[inline]
pub fn rotor_wrench_B(
    rotors: &[RotorParams],
    speeds_rad_s: &[f64],
) -> (Vector3<f64>, Vector3<f64>) {
    // Each rotor's force is (0, 0, t): its moment `r x (0, 0, t) = (r_y t, -r_x t, 0)` written
    // without the products by zero (the same values as the full cross product).
    let (mut f_z, mut m_x, mut m_y, mut m_z) = (0.0, 0.0, 0.0, 0.0);
    for (r, &w) in rotors.iter().zip(speeds_rad_s) {
        let t = thrust_n(r, w);
        f_z += t;
        m_x += r.position_B_m.y * t;
        m_y -= r.position_B_m.x * t;
        m_z += drag_torque_n_m(r, t);
    }
    (Vector3::new(0.0, 0.0, f_z), Vector3::new(m_x, m_y, m_z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_model::Spin;

    fn rotor(spin: Spin) -> RotorParams {
        RotorParams {
            position_B_m: Vector3::new(0.17, -0.17, 0.0),
            spin,
            k_f: 2e-5,
            drag_to_thrust_m: 0.016,
            thrust_min_n: 0.0,
            thrust_max_n: 20.0,
            time_constant_s: 0.03,
        }
    }

    /// The wrench equals the sum of each rotor's force `(0, 0, t)` and moment
    /// `r x (0, 0, t) + (0, 0, drag)` with the full cross product, value for value, for rotors
    /// off-centre in x, y and z, both spins and unequal speeds.
    #[test]
    fn wrench_equals_the_sum_of_force_and_moment_cross_products() {
        let mut rotors = Vec::new();
        for (k, (x, y, z)) in
            [(0.17, -0.17, 0.02), (-0.2, 0.15, -0.01), (0.1, 0.23, 0.0), (-0.13, -0.21, 0.03)]
                .into_iter()
                .enumerate()
        {
            let spin = if k % 2 == 0 { Spin::Ccw } else { Spin::Cw };
            rotors.push(RotorParams { position_B_m: Vector3::new(x, y, z), ..rotor(spin) });
        }
        let speeds = [610.0, 420.5, 880.25, 0.0];
        let (f, m) = rotor_wrench_B(&rotors, &speeds);
        let (mut f_want, mut m_want) = (Vector3::zeros(), Vector3::zeros());
        for (r, &w) in rotors.iter().zip(&speeds) {
            let fz = Vector3::new(0.0, 0.0, thrust_n(r, w));
            f_want += fz;
            m_want += r.position_B_m.cross(&fz) + Vector3::new(0.0, 0.0, drag_torque_n_m(r, fz.z));
        }
        assert_eq!(f, f_want);
        assert_eq!(m, m_want);
        assert!(m.x.abs() > 1e-3 && m.y.abs() > 1e-3 && m.z.abs() > 1e-4, "{m}");
    }

    #[test]
    fn lag_step_response_is_first_order() {
        // Exact solution of w' = (w_c - w)/T: w(t) = w_c (1 - e^{-t/T}); integrate with RK4.
        let r = rotor(Spin::Ccw);
        let wc = speed_for_thrust_rad_s(&r, 10.0);
        let mut w = 0.0;
        let dt = 1e-3;
        for _ in 0..30 {
            w = crate::integrator::rk4_step(&w, dt, |w| speed_derivative_rad_s2(&r, *w, 10.0));
        }
        let exact = wc * (1.0 - (-1.0_f64).exp());
        assert!((w - exact).abs() < 1e-6 * wc, "{w} vs {exact}");
        assert!((thrust_n(&r, wc) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn limits_and_drag_direction() {
        let r = rotor(Spin::Ccw);
        assert_eq!(clamp_thrust_n(&r, 50.0), 20.0);
        assert_eq!(clamp_thrust_n(&r, -3.0), 0.0);
        assert_eq!(clamp_thrust_n(&r, f64::NAN), 0.0);
        assert!(drag_torque_n_m(&r, 10.0) < 0.0);
        assert!((drag_torque_n_m(&rotor(Spin::Cw), 10.0) - 0.16).abs() < 1e-15);
        // Thrust at (0.17, -0.17) pushes the body's +y... torque x = y f < 0, torque y = -x f < 0.
        let w = speed_for_thrust_rad_s(&r, 10.0);
        let (f, m) = rotor_wrench_B(&[r], &[w]);
        assert!((f.z - 10.0).abs() < 1e-12);
        assert!(
            (m.x + 1.7).abs() < 1e-12 && (m.y + 1.7).abs() < 1e-12 && (m.z + 0.16).abs() < 1e-12
        );
    }
}
