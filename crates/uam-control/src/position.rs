//! Outer position loops designed on the nominal models (7) (docs/CONTROLLER.md, "Outer loops"):
//! - horizontal PD: `Phi_0 = G_u_bar^-1 (q_u,r_ddot + K_p (q_u,r - q_u) + K_d (q_u,r_dot - q_u_dot))`,
//!   so that the nominal closed loop is `q_u'' = q_u,r'' + K_p e + K_d e'`;
//! - altitude PD: `T_0 = (g + z_r_ddot + k_p e_z + k_d e_z_dot) / (c(phi_x) c(phi_y) / m_c)`;
//! - the `pid` baseline: a PX4-style cascade, position P -> velocity setpoint (speed-limited) ->
//!   velocity PID with integral action (clamped) -> acceleration command.
//!
//! The reference is a setpoint: its rate and acceleration feed-forward are zero.

use crate::error::{ParamError, non_negative, non_negative3, positive, positive3, within};
use crate::math::{GRAVITY_M_S2, psi_times, psi_times_sc};

/// Minimum thrust projection `c(phi_x) c(phi_y)` used to divide by (Lemma 2: tilt below 60 deg
/// keeps `T_0 < 2 T_bar`); keeps `T_0` finite at any measured attitude.
pub const MIN_THRUST_PROJECTION: f64 = 0.5;

/// PD gains of one loop (the scenario's `[controller_config.horizontal]` and `.altitude`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct PdGains {
    /// Proportional gain [1/s^2].
    pub kp_per_s2: f64,
    /// Derivative gain [1/s].
    pub kd_per_s: f64,
}

impl PdGains {
    /// Checks both gains are finite and > 0; errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive("kp_per_s2", self.kp_per_s2)?;
            positive("kd_per_s", self.kd_per_s)?;
            Ok(())
        })
    }
}

/// `Phi_0` for position error `q_r - q` \[m\] and velocity `v` [m/s] (reference at rest), measured yaw.
/// `g_bar_m_s2 = T_bar / m_c`. Returns `(Phi_0, commanded acceleration [m/s^2])`.
pub fn horizontal_pd(
    gains: &PdGains,
    g_bar_m_s2: f64,
    q_r: [f64; 2],
    q: [f64; 2],
    v: [f64; 2],
    yaw_rad: f64,
) -> ([f64; 2], [f64; 2]) {
    let a = horizontal_pd_acceleration(gains, q_r, q, v);
    (phi_from_acceleration(g_bar_m_s2, a, yaw_rad), a)
}

/// The nominal closed-loop acceleration of the horizontal PD, `K_p (q_r - q) - K_d v` [m/s^2].
#[inline]
pub fn horizontal_pd_acceleration(
    gains: &PdGains,
    q_r: [f64; 2],
    q: [f64; 2],
    v: [f64; 2],
) -> [f64; 2] {
    [
        gains.kp_per_s2 * (q_r[0] - q[0]) - gains.kd_per_s * v[0],
        gains.kp_per_s2 * (q_r[1] - q[1]) - gains.kd_per_s * v[1],
    ]
}

/// `Phi = G_u_bar^-1 a = (m_c / T_bar) Psi(yaw) a`.
#[inline]
pub fn phi_from_acceleration(g_bar_m_s2: f64, a_m_s2: [f64; 2], yaw_rad: f64) -> [f64; 2] {
    let p = psi_times(yaw_rad, &a_m_s2);
    [p[0] / g_bar_m_s2, p[1] / g_bar_m_s2]
}

/// [`phi_from_acceleration`] with `sin(yaw)`, `cos(yaw)` precomputed.
#[inline]
pub fn phi_from_acceleration_sc(
    g_bar_m_s2: f64,
    a_m_s2: [f64; 2],
    sin_yaw: f64,
    cos_yaw: f64,
) -> [f64; 2] {
    let p = psi_times_sc(sin_yaw, cos_yaw, &a_m_s2);
    [p[0] / g_bar_m_s2, p[1] / g_bar_m_s2]
}

/// Thrust \[N\] giving vertical acceleration `a_z` [m/s^2] on the nominal model: `m_c (g + a_z) / (c c)`,
/// with the projection kept at least [`MIN_THRUST_PROJECTION`].
#[inline]
pub fn thrust_for_vertical_acceleration(
    mass_kg: f64,
    a_z_m_s2: f64,
    thrust_projection: f64,
) -> f64 {
    mass_kg * (GRAVITY_M_S2 + a_z_m_s2) / thrust_projection.max(MIN_THRUST_PROJECTION)
}

/// Altitude PD: `T_0` \[N\] for height error `z_r - z` \[m\], vertical velocity `v_z` [m/s].
pub fn altitude_pd(
    gains: &PdGains,
    mass_kg: f64,
    z_r: f64,
    z: f64,
    v_z: f64,
    thrust_projection: f64,
) -> f64 {
    let a = gains.kp_per_s2 * (z_r - z) - gains.kd_per_s * v_z;
    thrust_for_vertical_acceleration(mass_kg, a, thrust_projection)
}

/// Gains of the PX4-style cascaded position/velocity PID (the `pid` baseline), per axis
/// `[x, y, z]` in W (the scenario's `[controller_config.pid]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct CascadedPidGains {
    /// Position P gain [1/s] (velocity setpoint per metre of error).
    pub pos_kp_per_s: [f64; 3],
    /// Velocity P gain [1/s].
    pub vel_kp_per_s: [f64; 3],
    /// Velocity I gain [1/s^2].
    pub vel_ki_per_s2: [f64; 3],
    /// Velocity D gain [-] (on the estimated acceleration, not on the error).
    pub vel_kd: [f64; 3],
    /// Horizontal speed limit of the velocity setpoint [m/s].
    pub max_speed_xy_m_s: f64,
    /// Vertical speed limit of the velocity setpoint [m/s].
    pub max_speed_z_m_s: f64,
    /// Bound on each integral term [m/s^2] (anti-wind-up); must allow pushing the heaviest
    /// structure.
    pub integral_limit_m_s2: f64,
}

impl Default for CascadedPidGains {
    fn default() -> Self {
        Self {
            pos_kp_per_s: [1.0, 1.0, 1.5],
            vel_kp_per_s: [2.5, 2.5, 5.0],
            vel_ki_per_s2: [1.0, 1.0, 2.0],
            vel_kd: [0.0; 3],
            max_speed_xy_m_s: 1.0,
            max_speed_z_m_s: 0.7,
            integral_limit_m_s2: 9.0,
        }
    }
}

impl CascadedPidGains {
    /// Checks the P gains and speed limits are > 0, the I and D gains and the integral bound
    /// >= 0, all finite; errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive3("pos_kp_per_s", &self.pos_kp_per_s)?;
            positive3("vel_kp_per_s", &self.vel_kp_per_s)?;
            non_negative3("vel_ki_per_s2", &self.vel_ki_per_s2)?;
            non_negative3("vel_kd", &self.vel_kd)?;
            positive("max_speed_xy_m_s", self.max_speed_xy_m_s)?;
            positive("max_speed_z_m_s", self.max_speed_z_m_s)?;
            non_negative("integral_limit_m_s2", self.integral_limit_m_s2)?;
            Ok(())
        })
    }
}

/// State of the cascaded PID: the velocity-error integrals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CascadedPid {
    integral_m_s2: [f64; 3],
}

impl CascadedPid {
    /// Zero integrals.
    pub const fn new() -> Self {
        Self { integral_m_s2: [0.0; 3] }
    }

    /// The integral terms [m/s^2].
    pub fn integral_m_s2(&self) -> [f64; 3] {
        self.integral_m_s2
    }

    /// One tick of period `dt_s`: returns the acceleration command [m/s^2] from the position error
    /// `p_r - p` \[m\], velocity `v` [m/s] and acceleration `a` [m/s^2] estimates. Each integral is
    /// clamped to `+-integral_limit_m_s2` (anti-wind-up).
    pub fn update(
        &mut self,
        g: &CascadedPidGains,
        dt_s: f64,
        p_r: [f64; 3],
        p: [f64; 3],
        v: [f64; 3],
        a: [f64; 3],
    ) -> [f64; 3] {
        let mut v_sp = [0.0; 3];
        for i in 0..3 {
            v_sp[i] = g.pos_kp_per_s[i] * (p_r[i] - p[i]);
        }
        let n = libm::hypot(v_sp[0], v_sp[1]);
        if n > g.max_speed_xy_m_s {
            let s = g.max_speed_xy_m_s / n;
            v_sp[0] *= s;
            v_sp[1] *= s;
        }
        v_sp[2] = v_sp[2].clamp(-g.max_speed_z_m_s, g.max_speed_z_m_s);
        let mut out = [0.0; 3];
        for i in 0..3 {
            let e = v_sp[i] - v[i];
            let lim = g.integral_limit_m_s2;
            self.integral_m_s2[i] =
                (self.integral_m_s2[i] + g.vel_ki_per_s2[i] * e * dt_s).clamp(-lim, lim);
            out[i] = g.vel_kp_per_s[i] * e + self.integral_m_s2[i] - g.vel_kd[i] * a[i];
        }
        out
    }
}
