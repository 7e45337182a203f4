//! The fully-actuated disturbance observer, paper eq. (22), for `i = z, phi_x, phi_y, phi_z`:
//! ```text
//! q_i^f' = A_f q_i^f + B_f q_f,i
//! p_i^f' = A_f p_i^f + B_f tau_2,i
//! u_f,i  = p_i1^f - Lambda_i ((q_i2^f)' - F_f_bar,i)     (F_f_bar not filtered, as in the paper)
//! tau_2  = Lambda G_f_bar tau_0 + Pi_f(u_f)
//! tau    = tau_0 + (Lambda G_f_bar)^-1 Pi_f(u_f)
//! ```
//! with `Lambda = diag(sqrt(m_c), sqrt(J_m), sqrt(J_m), sqrt(J_m))`, `J_m` the smallest entry of `J_B`,
//! and the corrected nominal model (6):
//! `F_f_bar = [-g; -Q^-1 Q_dot phi_dot - Q^-1 J_B^-1 (omega_B x J_B omega_B)]`,
//! `G_f_bar = blockdiag(c(phi_x) c(phi_y) / m_c, Q^-1 J_B^-1)`.
//!
//! The altitude channel runs at the position-loop rate ([`AltitudeDob`]), the three attitude channels
//! at the attitude-loop rate ([`AttitudeDob`]), as on the paper's hardware. Each uses
//! [`FullyActuatedChannel`]. The command filters are fed the command actually applied (after the thrust
//! clamp or the rotor allocation), identical to (22) when nothing saturates.

use crate::math::{
    EulerTrig, Mat3, Vec3, cross3, euler_rate_matrix_dot_trig, euler_rate_matrix_inv_trig,
    euler_rate_matrix_trig, mat3_mul_vec, wrap_angle,
};
use crate::q_filter::{QFilter, QFilterParams};
use crate::saturation::SmoothSaturation;

/// Read-only parameters of one channel of (22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullyActuatedChannelParams {
    /// Q-filter `Q_f` at the channel's loop period (`eps_f`).
    pub filter: QFilterParams,
    /// `Pi_f` in the `Lambda`-scaled units of `u_f`.
    pub saturation: SmoothSaturation,
    /// `Lambda_i`.
    pub lambda: f64,
}

/// One channel's output on one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelCorrection {
    /// `u_f,i` (Lambda-scaled acceleration units).
    pub u: f64,
    /// `Pi_f(u_f,i)`.
    pub pi_u: f64,
    /// Whether `Pi_f` is outside its linear range.
    pub saturated: bool,
}

/// State of one channel of (22).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FullyActuatedChannel {
    q: QFilter,
    p: QFilter,
    initialized: bool,
}

impl FullyActuatedChannel {
    /// A channel that initializes itself at its first measurement.
    pub const fn new() -> Self {
        Self { q: QFilter::new(), p: QFilter::new(), initialized: false }
    }

    /// Filters the measured coordinate `q_meas` and returns `u_f` given the nominal drift `f_bar`
    /// and the nominal value `tau2_rest` of `Lambda G_f_bar tau_0` at rest (used only to initialize
    /// the command filter consistently).
    pub fn update(
        &mut self,
        p: &FullyActuatedChannelParams,
        q_meas: f64,
        f_bar: f64,
        tau2_rest: f64,
    ) -> ChannelCorrection {
        if !self.initialized {
            self.q = QFilter::at_rest(q_meas);
            self.p = QFilter::at_rest(tau2_rest);
            self.initialized = true;
        }
        self.q.step_interpolated(&p.filter, q_meas);
        let acc = p.filter.second_derivative(&self.q.state(), q_meas);
        let u = self.p.output() - p.lambda * (acc - f_bar);
        ChannelCorrection { u, pi_u: p.saturation.apply(u), saturated: p.saturation.is_active(u) }
    }

    /// As [`FullyActuatedChannel::update`], with the coordinate's measured RATE `rate_meas` (the
    /// gyro's Euler rate) in place of the coordinate: the filter is fed the rate and the
    /// acceleration is its filtered derivative `s Q[q_dot]` (= `s^2 Q[q]` for a consistent rate),
    /// one derivative of a low-noise rate instead of two of an angle that jumps by the motion
    /// capture's noise at every frame.
    pub fn update_rate(
        &mut self,
        p: &FullyActuatedChannelParams,
        rate_meas: f64,
        f_bar: f64,
        tau2_rest: f64,
    ) -> ChannelCorrection {
        if !self.initialized {
            self.q = QFilter::at_rest(rate_meas);
            self.p = QFilter::at_rest(tau2_rest);
            self.initialized = true;
        }
        self.q.step_interpolated(&p.filter, rate_meas);
        let acc = self.q.rate();
        let u = self.p.output() - p.lambda * (acc - f_bar);
        ChannelCorrection { u, pi_u: p.saturation.apply(u), saturated: p.saturation.is_active(u) }
    }

    /// Advances the command filter with the applied `tau_2,i = Lambda_i (G_f_bar tau)_i`.
    pub fn commit(&mut self, p: &FullyActuatedChannelParams, tau2_applied: f64) {
        self.p.step_held(&p.filter, tau2_applied);
    }
}

/// The altitude channel of (22) (`q_f,1` = CoM height, `F_f_bar,1 = -g`, `G_f_bar,1 = c c / m_c`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AltitudeDob {
    channel: FullyActuatedChannel,
}

/// Parameters of [`AltitudeDob`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltitudeDobParams {
    /// The channel (`Lambda_1 = sqrt(m_c)`).
    pub channel: FullyActuatedChannelParams,
    /// Total mass `m_c` \[kg\].
    pub mass_kg: f64,
    /// Gravity [m/s^2].
    pub gravity_m_s2: f64,
}

impl AltitudeDob {
    /// Initializes at its first measurement.
    pub const fn new() -> Self {
        Self { channel: FullyActuatedChannel::new() }
    }

    /// `u_f,1` from the measured height `z_m` \[m\]; `thrust_projection = c(phi_x) c(phi_y)` (> 0).
    /// Returns the correction and the thrust increment `(Lambda_1 G_f_bar,1)^-1 Pi(u)` \[N\].
    pub fn update(
        &mut self,
        p: &AltitudeDobParams,
        z_m: f64,
        thrust_projection: f64,
    ) -> (ChannelCorrection, f64) {
        // At rest the command is the hover thrust: Lambda G T_bar = sqrt(m) c c / m * m g ~ sqrt(m) g.
        let lg = p.channel.lambda * thrust_projection / p.mass_kg;
        let c = self.channel.update(
            &p.channel,
            z_m,
            -p.gravity_m_s2,
            p.channel.lambda * p.gravity_m_s2,
        );
        (c, c.pi_u / lg)
    }

    /// Advances the command filter with the collective thrust actually applied over the last period
    /// \[N\] (the allocation's achieved collective, after the thrust clamp and the air-mode) and
    /// that period's thrust projection.
    pub fn commit(&mut self, p: &AltitudeDobParams, thrust_n: f64, thrust_projection: f64) {
        let lg = p.channel.lambda * thrust_projection / p.mass_kg;
        self.channel.commit(&p.channel, lg * thrust_n);
    }
}

/// The nominal Euler-angle model (6): drift `F_f_bar` (rows 2-4) and the pieces of `G_f_bar`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalAttitudeModel {
    /// `phi_dot = Q^-1 omega_B` [rad/s].
    pub euler_rate_rad_s: Vec3,
    /// `F_f_bar` rows 2-4 [rad/s^2].
    pub f_bar_rad_s2: Vec3,
    /// `Q(phi)`.
    pub q: Mat3,
    /// `Q(phi)^-1` (guarded near pitch = +-90 deg).
    pub q_inv: Mat3,
}

impl NominalAttitudeModel {
    /// Evaluates the model at Euler angles `e_rad` and body rates `omega_b` with inertia diagonal `j_b`.
    pub fn new(j_b: &Vec3, e_rad: &Vec3, omega_b: &Vec3) -> Self {
        Self::from_trig(j_b, &EulerTrig::new(e_rad), omega_b)
    }

    /// As [`NominalAttitudeModel::new`] from precomputed sines and cosines of the Euler angles.
    pub fn from_trig(j_b: &Vec3, t: &EulerTrig, omega_b: &Vec3) -> Self {
        let q = euler_rate_matrix_trig(t);
        let q_inv = euler_rate_matrix_inv_trig(t);
        let e_dot = mat3_mul_vec(&q_inv, omega_b);
        let q_dot = euler_rate_matrix_dot_trig(t, &e_dot);
        let jw = [j_b[0] * omega_b[0], j_b[1] * omega_b[1], j_b[2] * omega_b[2]];
        let gyro = cross3(omega_b, &jw);
        let qd_ed = mat3_mul_vec(&q_dot, &e_dot);
        let a =
            [qd_ed[0] + gyro[0] / j_b[0], qd_ed[1] + gyro[1] / j_b[1], qd_ed[2] + gyro[2] / j_b[2]];
        let qa = mat3_mul_vec(&q_inv, &a);
        Self { euler_rate_rad_s: e_dot, f_bar_rad_s2: [-qa[0], -qa[1], -qa[2]], q, q_inv }
    }

    /// `G_f_bar tau = Q^-1 J_B^-1 tau` [rad/s^2] (Euler-angle acceleration due to a body torque).
    pub fn g_times(&self, j_b: &Vec3, tau_b_n_m: &Vec3) -> Vec3 {
        mat3_mul_vec(
            &self.q_inv,
            &[tau_b_n_m[0] / j_b[0], tau_b_n_m[1] / j_b[1], tau_b_n_m[2] / j_b[2]],
        )
    }

    /// `G_f_bar^-1 v = J_B Q v` [N m].
    pub fn g_inv_times(&self, j_b: &Vec3, v: &Vec3) -> Vec3 {
        let qv = mat3_mul_vec(&self.q, v);
        [j_b[0] * qv[0], j_b[1] * qv[1], j_b[2] * qv[2]]
    }
}

/// Parameters of [`AttitudeDob`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeDobParams {
    /// The three Euler channels (`Lambda = sqrt(J_m)`), at the attitude-loop period.
    pub channel: FullyActuatedChannelParams,
    /// Nominal inertia diagonal `J_B` [kg m^2].
    pub inertia_kg_m2: Vec3,
    /// The channels differentiate the gyro's Euler rate once instead of the Euler angles twice
    /// ([`FullyActuatedChannel::update_rate`]; `dob.attitude_rate_from_gyro`).
    pub rate_from_gyro: bool,
}

/// The output of [`AttitudeDob::update`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeDobCorrection {
    /// Per Euler channel (roll, pitch, yaw).
    pub channels: [ChannelCorrection; 3],
    /// `(Lambda G_f_bar)^-1 Pi_f(u_f) = J_B Q Pi_f(u_f) / sqrt(J_m)` [N m], to add to `tau_0`.
    pub torque_correction_n_m: Vec3,
}

/// The three attitude channels of (22). The Euler angles are unwrapped internally (roll and yaw wrap
/// at +-pi) so the filters never see a 2 pi jump.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeDob {
    channels: [FullyActuatedChannel; 3],
    unwrapped_rad: Vec3,
    initialized: bool,
}

impl AttitudeDob {
    /// Initializes at its first measurement.
    pub const fn new() -> Self {
        Self {
            channels: [FullyActuatedChannel::new(); 3],
            unwrapped_rad: [0.0; 3],
            initialized: false,
        }
    }

    /// `u_f` for the measured Euler angles, with the nominal model evaluated at the measurement.
    pub fn update(
        &mut self,
        p: &AttitudeDobParams,
        e_rad: &Vec3,
        model: &NominalAttitudeModel,
    ) -> AttitudeDobCorrection {
        if self.initialized {
            for i in 0..3 {
                self.unwrapped_rad[i] += wrap_angle(e_rad[i] - self.unwrapped_rad[i]);
            }
        } else {
            self.unwrapped_rad = *e_rad;
            self.initialized = true;
        }
        let q_meas = self.unwrapped_rad;
        let mut out = AttitudeDobCorrection::default();
        let mut pi = [0.0; 3];
        for i in 0..3 {
            let f = model.f_bar_rad_s2[i];
            out.channels[i] = if p.rate_from_gyro {
                self.channels[i].update_rate(&p.channel, model.euler_rate_rad_s[i], f, 0.0)
            } else {
                self.channels[i].update(&p.channel, q_meas[i], f, 0.0)
            };
            pi[i] = out.channels[i].pi_u;
        }
        let t = model.g_inv_times(&p.inertia_kg_m2, &pi);
        let inv_l = 1.0 / p.channel.lambda;
        out.torque_correction_n_m = [t[0] * inv_l, t[1] * inv_l, t[2] * inv_l];
        out
    }

    /// Advances the command filters with the applied body torque `tau_B` [N m]:
    /// `tau_2 = Lambda G_f_bar tau_B`.
    pub fn commit(
        &mut self,
        p: &AttitudeDobParams,
        model: &NominalAttitudeModel,
        tau_b_n_m: &Vec3,
    ) {
        let g = model.g_times(&p.inertia_kg_m2, tau_b_n_m);
        for i in 0..3 {
            self.channels[i].commit(&p.channel, p.channel.lambda * g[i]);
        }
    }
}
