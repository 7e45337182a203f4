//! The underactuated (horizontal) disturbance observer, paper eq. (8), per channel `i = x, y`:
//! ```text
//! q_i^u' = A_u q_i^u + B_u q_u,i        (filters the measured CoM position)
//! p_i^u' = A_u p_i^u + B_u Phi_2,i       (filters the nominal acceleration command)
//! u_u,i  = p_i1^u - (q_i2^u)'            (filtered commanded minus filtered actual acceleration)
//! Phi_2  = G_u_bar Phi_0 + Pi_u(u_u)     (acceleration units)
//! Phi_r  = Phi_0 + G_u_bar^-1 Pi_u(u_u)  (what goes to the attitude loop)
//! ```
//! with `G_u_bar = (T_bar / m_c) Psi(yaw)` and `Psi^-1 = Psi`. For the plant `q_u'' = G_u Phi + d`,
//! `u_u -> -Q[d']` where `d'` lumps `d` and the thrust error `(G_u - G_u_bar) Phi`: the estimate of
//! the disturbance (acceleration) is `-u_u`.
//!
//! The position filter uses the first-order hold (the position is a sampled continuous signal), the
//! command filter the zero-order hold (the command is held). The command filter is fed the command
//! actually applied after the tilt limit, `Phi_2 = G_u_bar Phi_applied` (equal to eq. (8) whenever the
//! tilt limit is inactive), which keeps the observer consistent and free of wind-up when it is.

use crate::math::{asin_clamped, norm2, psi_times_sc, sqrt};
use crate::q_filter::{QFilter, QFilterParams};
use crate::saturation::SmoothSaturation;

/// Read-only parameters of the horizontal DOB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HorizontalDobParams {
    /// Q-filter `Q_u` at the position-loop period (`eps_u`).
    pub filter: QFilterParams,
    /// `Pi_u` [m/s^2].
    pub saturation: SmoothSaturation,
    /// `T_bar / m_c` [m/s^2] (= g with the nominal thrust `T_bar = m_c g`).
    pub g_bar_m_s2: f64,
}

/// The DOB's contribution on one tick, before the tilt limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HorizontalDobCorrection {
    /// `u_u` [m/s^2] (x, y in W): minus the estimated disturbance acceleration.
    pub u_u_m_s2: [f64; 2],
    /// `Pi_u(u_u)` [m/s^2].
    pub pi_u_m_s2: [f64; 2],
    /// Whether `Pi_u` is outside its linear range, per channel.
    pub saturated: [bool; 2],
    /// `Phi_r = Phi_0 + G_u_bar^-1 Pi_u(u_u)` (dimensionless).
    pub phi_r: [f64; 2],
}

/// State of the horizontal DOB (two channels, two filters each).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HorizontalDob {
    q: [QFilter; 2],
    p: [QFilter; 2],
    initialized: bool,
}

impl HorizontalDob {
    /// A DOB that initializes itself at its first measurement.
    pub const fn new() -> Self {
        Self { q: [QFilter::new(); 2], p: [QFilter::new(); 2], initialized: false }
    }

    /// Forgets everything (re-initializes at the next measurement).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// One tick: filters the measured CoM position `q_u_m` \[m\], and returns `Phi_r` for the
    /// outer-loop command `phi_0` and the measured yaw (its sine and cosine, shared with the other
    /// blocks of the tick). Call [`HorizontalDob::commit`] afterwards with the command actually
    /// applied.
    pub fn update(
        &mut self,
        p: &HorizontalDobParams,
        q_u_m: [f64; 2],
        phi_0: [f64; 2],
        sin_yaw: f64,
        cos_yaw: f64,
    ) -> HorizontalDobCorrection {
        if !self.initialized {
            // Consistent start: position filter at rest at the first measurement, zero command.
            self.q = [QFilter::at_rest(q_u_m[0]), QFilter::at_rest(q_u_m[1])];
            self.p = [QFilter::at_rest(0.0); 2];
            self.initialized = true;
        }
        let mut u = [0.0; 2];
        let mut pi = [0.0; 2];
        let mut sat = [false; 2];
        for i in 0..2 {
            self.q[i].step_interpolated(&p.filter, q_u_m[i]);
            let acc = p.filter.second_derivative(&self.q[i].state(), q_u_m[i]);
            u[i] = self.p[i].output() - acc;
            pi[i] = p.saturation.apply(u[i]);
            sat[i] = p.saturation.is_active(u[i]);
        }
        let corr = psi_times_sc(sin_yaw, cos_yaw, &pi);
        let inv_g = 1.0 / p.g_bar_m_s2;
        HorizontalDobCorrection {
            u_u_m_s2: u,
            pi_u_m_s2: pi,
            saturated: sat,
            phi_r: [phi_0[0] + inv_g * corr[0], phi_0[1] + inv_g * corr[1]],
        }
    }

    /// The recommended DOB's step (docs/ROBUSTNESS.md): as [`HorizontalDob::update`], but the
    /// command filter is first advanced with the nominal acceleration of the MEASURED tilt,
    /// `a_meas = G_u_bar Phi_meas` [m/s^2] in W (first-order hold: a sampled continuous signal),
    /// taken at the instant the position refers to, so that `u_u = Q[a_meas] - Q[s^2 q_u] = -Q[d]`
    /// for the plant `q_u'' = G_u_bar Phi + d` whatever the attitude loop's response. No
    /// [`HorizontalDob::commit`] follows.
    pub fn update_measured(
        &mut self,
        p: &HorizontalDobParams,
        q_u_m: [f64; 2],
        a_meas_m_s2: [f64; 2],
        phi_0: [f64; 2],
        sin_yaw: f64,
        cos_yaw: f64,
    ) -> HorizontalDobCorrection {
        if !self.initialized {
            self.q = [QFilter::at_rest(q_u_m[0]), QFilter::at_rest(q_u_m[1])];
            self.p = [QFilter::at_rest(a_meas_m_s2[0]), QFilter::at_rest(a_meas_m_s2[1])];
            self.initialized = true;
        }
        for i in 0..2 {
            self.p[i].step_interpolated(&p.filter, a_meas_m_s2[i]);
        }
        self.update(p, q_u_m, phi_0, sin_yaw, cos_yaw)
    }

    /// Advances the command filters with the applied `Phi` (after the tilt limit): `Phi_2 = G_u_bar Phi`.
    pub fn commit(&mut self, p: &HorizontalDobParams, phi_applied: [f64; 2], yaw_rad: f64) {
        let (s, c) = libm::sincos(yaw_rad);
        self.commit_sc(p, phi_applied, s, c);
    }

    /// [`HorizontalDob::commit`] with `sin(yaw)`, `cos(yaw)` precomputed.
    pub fn commit_sc(
        &mut self,
        p: &HorizontalDobParams,
        phi_applied: [f64; 2],
        sin_yaw: f64,
        cos_yaw: f64,
    ) {
        self.commit_accel(p, nominal_acceleration(p, phi_applied, sin_yaw, cos_yaw));
    }

    /// Advances the command filters with a nominal acceleration `Phi_2` [m/s^2] in W held over the
    /// coming period (the applied command, possibly delayed to the position's instant).
    pub fn commit_accel(&mut self, p: &HorizontalDobParams, a_m_s2: [f64; 2]) {
        for i in 0..2 {
            self.p[i].step_held(&p.filter, a_m_s2[i]);
        }
    }
}

/// The nominal horizontal acceleration `G_u_bar Phi = (T_bar / m_c) Psi(yaw) Phi` [m/s^2] in W.
pub fn nominal_acceleration(
    p: &HorizontalDobParams,
    phi: [f64; 2],
    sin_yaw: f64,
    cos_yaw: f64,
) -> [f64; 2] {
    let a = psi_times_sc(sin_yaw, cos_yaw, &phi);
    [p.g_bar_m_s2 * a[0], p.g_bar_m_s2 * a[1]]
}

/// The push's yaw-moment cap (docs/HEADING.md): how much to take off the horizontal command so the
/// push it asks for along the face's inward normal `n` stays within what the heading can bear.
///
/// The face's reaction `F` at the pad, a lever `L` ahead of the CoM, turns a heading error `psi`
/// further with `L F |sin psi|` (the push is a negative yaw spring), and the rotors' drag torque
/// holds only a fraction of a newton metre. So the commanded push force `m_c a . n` is capped at
/// `M / (L |sin psi|)` (`|sin psi|` at most 1 beyond 90 deg, as in
/// [`crate::push_reference::push_yaw_moment_n_m`]): with the heading on the face the cap is far above any push, and as the
/// heading error grows the push falls at once, rather than at the rate the horizontal DOB's
/// integration unwinds a reference moved back (the envelope's yaw-moment back-off). The estimate
/// itself is untouched, so the push returns as the heading does.
///
/// `a_w_m_s2`: the whole horizontal command as a world acceleration (the PD's and the DOB's);
/// returns the world acceleration to subtract from it (zero, or along `-n`). `limit_n_m` not
/// finite or not positive, or a heading error that is not finite: no cap.
pub fn push_moment_cap(
    a_w_m_s2: [f64; 2],
    n: [f64; 2],
    mass_kg: f64,
    lever_m: f64,
    heading_error_rad: f64,
    limit_n_m: f64,
) -> [f64; 2] {
    // The moment of a unit push: the arm.
    let arm_m = crate::push_reference::push_yaw_moment_n_m(lever_m, 1.0, heading_error_rad);
    if !(limit_n_m.is_finite()
        && limit_n_m > 0.0
        && heading_error_rad.is_finite()
        && arm_m > 0.0
        && mass_kg > 0.0)
    {
        return [0.0, 0.0];
    }
    let a_max = limit_n_m / (arm_m * mass_kg);
    let a_n = a_w_m_s2[0] * n[0] + a_w_m_s2[1] * n[1];
    let excess = a_n - a_max;
    if excess > 0.0 && excess.is_finite() { [excess * n[0], excess * n[1]] } else { [0.0, 0.0] }
}

/// Roll/pitch references extracted from `Phi_r` with the tilt limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TiltReference {
    /// Roll reference `phi_x,r` \[rad\].
    pub roll_rad: f64,
    /// Pitch reference `phi_y,r` \[rad\].
    pub pitch_rad: f64,
    /// `[sin roll, sin pitch]` of the references.
    pub sin: [f64; 2],
    /// `[cos roll, cos pitch]`.
    pub cos: [f64; 2],
    /// `Phi = [c(phi_x,r) s(phi_y,r); s(phi_x,r)]` of the returned angles (what is applied).
    pub phi_applied: [f64; 2],
    /// Whether the tilt limit (or a non-finite `Phi_r`) changed `Phi_r`.
    pub limited: bool,
}

/// `phi_x,r = asin(Phi_r,2)`, `phi_y,r = asin(Phi_r,1 / c(phi_x,r))` (docs/CONTROLLER.md), with the tilt limit
/// applied on `|Phi| = sin(tilt)` (the horizontal part of the thrust direction): `Phi_r` longer than
/// `sin_tilt_limit` is scaled back keeping its direction, so the push direction is kept and both angles
/// (and the total tilt `acos(c(phi_x) c(phi_y))`) stay within the limit. A non-finite `Phi_r` gives level.
pub fn tilt_reference(phi_r: [f64; 2], sin_tilt_limit: f64) -> TiltReference {
    let s_max = sin_tilt_limit;
    let n = norm2(&phi_r);
    let (phi, limited) = if n > s_max {
        ([phi_r[0] * s_max / n, phi_r[1] * s_max / n], true)
    } else if n.is_finite() {
        (phi_r, false)
    } else {
        ([0.0, 0.0], true)
    };
    // |Phi| <= sin(tilt) keeps both angles within the limit; sines and cosines follow without more
    // trigonometry.
    let s_roll = phi[1].clamp(-s_max, s_max);
    let c_roll = sqrt(1.0 - s_roll * s_roll);
    let s_pitch = (phi[0] / c_roll).clamp(-s_max, s_max);
    let c_pitch = sqrt(1.0 - s_pitch * s_pitch);
    TiltReference {
        roll_rad: asin_clamped(s_roll),
        pitch_rad: asin_clamped(s_pitch),
        sin: [s_roll, s_pitch],
        cos: [c_roll, c_pitch],
        phi_applied: [c_roll * s_pitch, s_roll],
        limited,
    }
}
