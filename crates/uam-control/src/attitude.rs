//! The attitude loop: a cascaded P-PID (PX4 style) turned into the nominal torque through the
//! nominal model (6) (docs/CONTROLLER.md, "Outer loops").
//!
//! 1. Attitude P on a quaternion error, well defined for any error up to 180 deg:
//!    `q_e = q^-1 q_r` (shortest rotation, `w >= 0`), rate setpoint `omega_sp = 2 K_p vec(q_e)` [rad/s]
//!    in B, clamped per axis.
//! 2. Rate PID: `alpha = K_w (omega_sp - omega) + K_i int (omega_sp - omega) - K_d omega_dot`
//!    (derivative on the measured rate, integral clamped).
//! 3. Nominal torque: on the Euler channels `tau_0 = G_f_bar^-1 (v - F_f_bar)` with
//!    `v = Q^-1 (alpha - Q_dot phi_dot)` the Euler acceleration that gives the body acceleration
//!    `alpha`. Substituting (6) this is exactly `tau_0 = J_B alpha + omega x J_B omega`, which is
//!    what is computed (no `Q^-1`, so no Euler singularity); a test checks the identity.

#![allow(non_snake_case)] // frame-annotated names (docs/ARCHITECTURE.md, "Conventions in code")

use crate::error::{ParamError, non_negative, non_negative3, positive3, within};
use crate::math::{Quat, Vec3, cross3, quat_conj, quat_mul};

/// Gains of the attitude P-PID, per body axis `[x, y, z]` (the scenario's
/// `[controller_config.attitude]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct AttitudeGains {
    /// Attitude P gain [1/s].
    pub kp_per_s: Vec3,
    /// Rate P gain [1/s].
    pub rate_kp_per_s: Vec3,
    /// Rate I gain [1/s^2].
    pub rate_ki_per_s2: Vec3,
    /// Rate D gain [-].
    pub rate_kd: Vec3,
    /// Bound on each rate-integral term [rad/s^2].
    pub rate_integral_limit_rad_s2: f64,
    /// Per-axis bound on the rate setpoint [rad/s].
    pub max_rate_rad_s: Vec3,
}

impl Default for AttitudeGains {
    fn default() -> Self {
        Self {
            kp_per_s: [6.0, 6.0, 3.0],
            rate_kp_per_s: [20.0, 20.0, 8.0],
            rate_ki_per_s2: [5.0, 5.0, 2.0],
            rate_kd: [0.0; 3],
            rate_integral_limit_rad_s2: 10.0,
            max_rate_rad_s: [4.0, 4.0, 2.0],
        }
    }
}

impl AttitudeGains {
    /// Checks the P gains and rate bounds are > 0, the I and D gains and the integral bound
    /// >= 0, all finite; errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive3("kp_per_s", &self.kp_per_s)?;
            positive3("rate_kp_per_s", &self.rate_kp_per_s)?;
            non_negative3("rate_ki_per_s2", &self.rate_ki_per_s2)?;
            non_negative3("rate_kd", &self.rate_kd)?;
            non_negative("rate_integral_limit_rad_s2", self.rate_integral_limit_rad_s2)?;
            positive3("max_rate_rad_s", &self.max_rate_rad_s)?;
            Ok(())
        })
    }
}

/// State of the attitude loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeLoop {
    integral_rad_s2: Vec3,
    omega_prev_rad_s: Option<Vec3>,
}

/// Outputs of one attitude-loop tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeLoopOutput {
    /// Rate setpoint [rad/s] in B.
    pub omega_sp_B_rad_s: Vec3,
    /// Commanded body angular acceleration [rad/s^2].
    pub alpha_B_rad_s2: Vec3,
}

/// Rate setpoint `2 K_p vec(q_e)` for attitude `q` and reference `q_r`, `q_e = q^* q_r`, shortest way.
pub fn rate_setpoint(kp_per_s: &Vec3, max_rate_rad_s: &Vec3, q: &Quat, q_r: &Quat) -> Vec3 {
    let mut e = quat_mul(&quat_conj(q), q_r);
    if e[0] < 0.0 {
        e = [-e[0], -e[1], -e[2], -e[3]];
    }
    let n = libm::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]);
    let inv = if n > 0.0 && n.is_finite() { 1.0 / n } else { 0.0 };
    core::array::from_fn(|i| {
        (2.0 * kp_per_s[i] * e[i + 1] * inv).clamp(-max_rate_rad_s[i], max_rate_rad_s[i])
    })
}

/// `tau_0 = J_B alpha + omega x J_B omega` [N m] (the nominal model (6) inverted).
pub fn torque_from_angular_acceleration(j_b: &Vec3, omega_b: &Vec3, alpha: &Vec3) -> Vec3 {
    let jw = [j_b[0] * omega_b[0], j_b[1] * omega_b[1], j_b[2] * omega_b[2]];
    let g = cross3(omega_b, &jw);
    [j_b[0] * alpha[0] + g[0], j_b[1] * alpha[1] + g[1], j_b[2] * alpha[2] + g[2]]
}

impl AttitudeLoop {
    /// Zero integrals.
    pub const fn new() -> Self {
        Self { integral_rad_s2: [0.0; 3], omega_prev_rad_s: None }
    }

    /// The rate-integral terms [rad/s^2].
    pub fn integral_rad_s2(&self) -> Vec3 {
        self.integral_rad_s2
    }

    /// One tick of period `dt_s` for attitude `q`, reference `q_r`, measured body rate `omega_b`.
    pub fn update(
        &mut self,
        g: &AttitudeGains,
        dt_s: f64,
        q: &Quat,
        q_r: &Quat,
        omega_b: &Vec3,
    ) -> AttitudeLoopOutput {
        let w_sp = rate_setpoint(&g.kp_per_s, &g.max_rate_rad_s, q, q_r);
        let w_prev = self.omega_prev_rad_s.unwrap_or(*omega_b);
        let lim = g.rate_integral_limit_rad_s2;
        let mut alpha = [0.0; 3];
        for i in 0..3 {
            let e = w_sp[i] - omega_b[i];
            self.integral_rad_s2[i] =
                (self.integral_rad_s2[i] + g.rate_ki_per_s2[i] * e * dt_s).clamp(-lim, lim);
            let w_dot = (omega_b[i] - w_prev[i]) / dt_s;
            alpha[i] = g.rate_kp_per_s[i] * e + self.integral_rad_s2[i] - g.rate_kd[i] * w_dot;
        }
        self.omega_prev_rad_s = Some(*omega_b);
        AttitudeLoopOutput { omega_sp_B_rad_s: w_sp, alpha_B_rad_s2: alpha }
    }
}
