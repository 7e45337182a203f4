//! Configuration (what a scenario file holds), the vehicle's nominal model (what the flight software
//! knows), the controller variant, and their validation into read-only [`ControllerParams`].
//!
//! Files are an edge: angles in the configuration are in degrees (`_deg`), converted once here.

use core::fmt;
use core::str::FromStr;

use crate::allocation::Mixer;
use crate::attitude::AttitudeGains;
use crate::dob_fully_actuated::{AltitudeDobParams, AttitudeDobParams, FullyActuatedChannelParams};
use crate::dob_horizontal::HorizontalDobParams;
use crate::error::{ParamError, non_negative, positive, positive3, within};
use crate::math::{GRAVITY_M_S2, sqrt};
use crate::nominal_dynamics::{DELAY_SAMPLES, RotorLagParams};
use crate::position::{CascadedPidGains, PdGains};
use crate::push_reference::{EnvelopeParams, ReferenceParams, StructureKind};
use crate::q_filter::QFilterParams;
use crate::saturation::SmoothSaturation;

/// The controller variants compared in the project (docs/CONTROLLER.md, "Controller variants").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub enum Variant {
    /// Outer loops only, no DOB anywhere.
    #[cfg_attr(feature = "serde", serde(rename = "pd"))]
    Pd,
    /// PX4-style cascaded position/velocity PID with integral action, no DOB.
    #[cfg_attr(feature = "serde", serde(rename = "pid"))]
    Pid,
    /// DOB on the fully-actuated subsystem only (altitude and attitude), PD horizontally.
    #[cfg_attr(feature = "serde", serde(rename = "dob-f"))]
    DobF,
    /// The paper's design as printed: DOB on both subsystems, each DOB's nominal model without the
    /// rotors' lag and without the motion capture's delay, the horizontal DOB fed the commanded tilt.
    #[cfg_attr(feature = "serde", serde(rename = "dob-paper"))]
    DobPaper,
    /// The recommended controller: DOB on both subsystems, with the nominal models of
    /// docs/ROBUSTNESS.md (the robot file's rotor lag in the fully-actuated DOB, the nominal
    /// position delay in the position-rate DOBs, the horizontal DOB fed the measured tilt).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "dob"))]
    Dob,
}

impl Variant {
    /// All variants, in the order of the comparison.
    pub const ALL: [Variant; 5] =
        [Variant::Pd, Variant::Pid, Variant::DobF, Variant::DobPaper, Variant::Dob];

    /// The name used on the command line and in files: `"pd"`, `"pid"`, `"dob-f"`, `"dob-paper"`,
    /// `"dob"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Variant::Pd => "pd",
            Variant::Pid => "pid",
            Variant::DobF => "dob-f",
            Variant::DobPaper => "dob-paper",
            Variant::Dob => "dob",
        }
    }

    /// Every name of [`Variant::ALL`] in its order, comma-separated
    /// (`"pd, pid, dob-f, dob-paper, dob"`): the
    /// allowed names in every error message and help text of the workspace, built at compile time
    /// from [`Variant::ALL`] and [`Variant::as_str`] (a new variant needs no edit here).
    pub const NAMES: &'static str = match core::str::from_utf8(&NAMES_BYTES) {
        Ok(s) => s,
        Err(_) => panic!("variant names are ASCII"),
    };

    /// Whether the fully-actuated DOB (altitude and attitude) runs.
    pub const fn has_fully_actuated_dob(self) -> bool {
        matches!(self, Variant::DobF | Variant::DobPaper | Variant::Dob)
    }

    /// Whether the horizontal DOB runs.
    pub const fn has_horizontal_dob(self) -> bool {
        matches!(self, Variant::DobPaper | Variant::Dob)
    }

    /// Whether the DOBs use the robust nominal models of docs/ROBUSTNESS.md (rotor lag, position
    /// delay, measured tilt); the printed design (`dob-paper`) does not.
    pub const fn has_robust_nominal(self) -> bool {
        matches!(self, Variant::DobF | Variant::Dob)
    }
}

/// Separator of [`Variant::NAMES`].
const NAMES_SEP: &[u8] = b", ";

/// Length of [`Variant::NAMES`] in bytes.
const NAMES_LEN: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < Variant::ALL.len() {
        if i > 0 {
            n += NAMES_SEP.len();
        }
        n += Variant::ALL[i].as_str().len();
        i += 1;
    }
    n
};

/// The bytes of [`Variant::NAMES`] (no heap: a fixed array filled at compile time).
const NAMES_BYTES: [u8; NAMES_LEN] = {
    const fn copy(out: &mut [u8; NAMES_LEN], at: usize, part: &[u8]) -> usize {
        let mut j = 0;
        while j < part.len() {
            out[at + j] = part[j];
            j += 1;
        }
        at + part.len()
    }
    let mut out = [0u8; NAMES_LEN];
    let mut at = 0;
    let mut i = 0;
    while i < Variant::ALL.len() {
        if i > 0 {
            at = copy(&mut out, at, NAMES_SEP);
        }
        at = copy(&mut out, at, Variant::ALL[i].as_str().as_bytes());
        i += 1;
    }
    out
};

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown variant name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownVariant;

impl fmt::Display for UnknownVariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown controller variant; allowed: {}", Variant::NAMES)
    }
}

impl core::error::Error for UnknownVariant {}

impl FromStr for Variant {
    type Err = UnknownVariant;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Variant::ALL.into_iter().find(|v| v.as_str() == s).ok_or(UnknownVariant)
    }
}

/// Linear range and bound of a saturation `Pi`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct SaturationConfig {
    /// Linear range `L` (identity for `|u| <= L`), in the units of the channel.
    pub linear: f64,
    /// Bound `U > L`.
    pub bound: f64,
}

impl SaturationConfig {
    /// The saturation, with `0 < linear < bound`, finite; errors name `path.linear` or `path.bound`.
    pub fn to_saturation(&self, path: &'static str) -> Result<SmoothSaturation, ParamError> {
        SmoothSaturation::named("linear", "bound", self.linear, self.bound)
            .map_err(|e| e.within(path))
    }
}

/// The disturbance observers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct DobConfig {
    /// Q-filter coefficient `a0` (> 0).
    pub a0: f64,
    /// Q-filter coefficient `a1` (> 0), with `a0 / a1^2 < 1/2`.
    pub a1: f64,
    /// Horizontal Q-filter time constant `eps_u` \[s\] (position loop).
    pub eps_u_s: f64,
    /// Altitude Q-filter time constant \[s\] (the `z` channel of (22), position loop).
    pub eps_z_s: f64,
    /// Attitude Q-filter time constant `eps_f` \[s\] (attitude loop).
    pub eps_f_s: f64,
    /// `Pi_u` [m/s^2]; the bound must exceed the acceleration needed to push the heaviest structure.
    pub saturation_u_m_s2: SaturationConfig,
    /// `Pi_f` of the altitude channel, in acceleration units [m/s^2] (scaled by `Lambda_1 = sqrt(m_c)`).
    pub saturation_z_m_s2: SaturationConfig,
    /// `Pi_f` of the attitude channels, in Euler-acceleration units [rad/s^2] (scaled by `sqrt(J_m)`).
    pub saturation_attitude_rad_s2: SaturationConfig,
    /// The fully-actuated DOB's nominal model includes the rotors' first-order lag (the robot file's
    /// `time_constant_s`): its command filters are fed the torque and collective thrust the rotors
    /// deliver after that lag, not the commanded ones (docs/ROBUSTNESS.md). Without it the DOB spends
    /// its bandwidth cancelling the lag and loses stability once the true lag is 50 ms or more.
    pub model_rotor_lag: bool,
    /// The horizontal DOB's command filter is fed the measured tilt `Phi` (from the gyro-propagated
    /// attitude) instead of the commanded one: its nominal model then contains the attitude loop's
    /// response, so the DOB estimates the disturbance without trying to cancel the attitude and
    /// rotor lag (docs/ROBUSTNESS.md).
    pub horizontal_measured_tilt: bool,
    /// Nominal age of the motion-capture position at a position tick \[s\]: the system's latency
    /// plus half its frame period (the calibration: 7 ms + 4 ms at 120 Hz). The position-rate DOBs
    /// (horizontal, altitude) compare the position with their command inputs this much older, so
    /// both sides of the observer refer to the same instant (as PX4's EKF2 fuses a delayed
    /// measurement at its delayed time horizon, `EKF2_EV_DELAY`). In `[0, 0.1]`, at most
    /// 15 position periods ([`crate::nominal_dynamics::DELAY_SAMPLES`] - 1).
    pub position_delay_s: f64,
    /// The attitude DOB takes the angular acceleration as the filtered derivative of the gyro's
    /// Euler rate, not as the filtered second derivative of the Euler angles: the angles come from
    /// motion-capture frames, each jumping by the capture's noise (up to 5 mrad), which `s^2 Q`
    /// amplifies by `1 / eps_f^2` (about 5 rad/s^2 of noise, a quarter of a newton metre of yaw
    /// torque against the rotors' 0.6 N m of drag authority); the gyro's rate needs one derivative
    /// (docs/ROBUSTNESS.md).
    pub attitude_rate_from_gyro: bool,
    /// The push's yaw-moment cap \[N m\] (0: off): while pushing, the horizontal command's push
    /// along the face's normal is capped at this moment over the lever arm times the sine of the
    /// heading error ([`crate::dob_horizontal::push_moment_cap`]). The rotors' drag holds about
    /// 0.6 N m of yaw torque, about half of it while the allocation spends rotor range on the push's
    /// tilt and the contact's pitching moment, and the horizontal DOB unwinds a push only at its
    /// own rate (seconds on a light vehicle): a high-friction door that slips turns its face
    /// 10-15 deg in a second, and the push the DOB still holds then turns the vehicle away from the
    /// face faster than the drag brings it back (`robustness-door`'s `heading_lost`). The
    /// default 0.4 N m sits above the envelope's 0.3 N m back-off, which acts first, and above the
    /// nominal doors' largest moment (0.15-0.21 N m), so the nominal pushes never meet it.
    pub push_moment_limit_n_m: f64,
}

impl Default for DobConfig {
    fn default() -> Self {
        Self {
            a0: 1.0,
            a1: 2.0,
            eps_u_s: 0.2,
            eps_z_s: 0.05,
            eps_f_s: 0.03,
            saturation_u_m_s2: SaturationConfig { linear: 9.0, bound: 12.0 },
            saturation_z_m_s2: SaturationConfig { linear: 4.0, bound: 6.0 },
            saturation_attitude_rad_s2: SaturationConfig { linear: 40.0, bound: 60.0 },
            model_rotor_lag: true,
            horizontal_measured_tilt: true,
            position_delay_s: 0.011,
            attitude_rate_from_gyro: true,
            push_moment_limit_n_m: 0.4,
        }
    }
}

impl DobConfig {
    /// Checks the Q-filter coefficients (`a0, a1 > 0`, `a0 / a1^2 < 1/2`), the time constants
    /// (> 0) and the saturations; errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive("a0", self.a0)?;
            positive("a1", self.a1)?;
            if !(self.a0 / (self.a1 * self.a1) < 0.5) {
                return Err(ParamError::new(
                    "a0/a1^2",
                    self.a0 / (self.a1 * self.a1),
                    "must be < 1/2 (Lemma 3, circle criterion)",
                ));
            }
            positive("eps_u_s", self.eps_u_s)?;
            positive("eps_z_s", self.eps_z_s)?;
            positive("eps_f_s", self.eps_f_s)?;
            self.saturation_u_m_s2.to_saturation("saturation_u_m_s2")?;
            self.saturation_z_m_s2.to_saturation("saturation_z_m_s2")?;
            self.saturation_attitude_rad_s2.to_saturation("saturation_attitude_rad_s2")?;
            let d = non_negative("position_delay_s", self.position_delay_s)?;
            if d > 0.1 {
                return Err(ParamError::new("position_delay_s", d, "must be in [0, 0.1] s"));
            }
            non_negative("push_moment_limit_n_m", self.push_moment_limit_n_m)?;
            Ok(())
        })
    }
}

/// Limits and input guards.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct LimitsConfig {
    /// Largest tilt of the attitude reference \[deg\], in `(0, 60]` (Lemma 2).
    pub tilt_limit_deg: f64,
    /// Smallest collective thrust as a fraction of `T_bar = m_c g`, in `(0, 1)`.
    pub thrust_min_ratio: f64,
    /// Largest collective thrust as a fraction of `T_bar`, in `(1, 2]` (Lemma 2: `T < 2 T_bar`).
    pub thrust_max_ratio: f64,
    /// Positions beyond this magnitude \[m\] are clamped at the input (flagged).
    pub max_position_m: f64,
    /// Gyro readings beyond this magnitude [rad/s] are clamped at the input (flagged).
    pub max_body_rate_rad_s: f64,
}

impl Default for LimitsConfig {
    fn default() -> Self {
        Self {
            tilt_limit_deg: 50.0,
            thrust_min_ratio: 0.1,
            thrust_max_ratio: 1.9,
            max_position_m: 1.0e4,
            max_body_rate_rad_s: 50.0,
        }
    }
}

impl LimitsConfig {
    /// Checks the tilt limit is in `(0, 60]` deg, the thrust ratios in `(0, 1)` and `(1, 2]`, the
    /// input guards > 0; errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            let tilt = positive("tilt_limit_deg", self.tilt_limit_deg)?;
            if tilt > 60.0 {
                return Err(ParamError::new(
                    "tilt_limit_deg",
                    tilt,
                    "must be in (0, 60] (Lemma 2: 0 < T < 2 T_bar)",
                ));
            }
            let tmin = positive("thrust_min_ratio", self.thrust_min_ratio)?;
            if tmin >= 1.0 {
                return Err(ParamError::new("thrust_min_ratio", tmin, "must be in (0, 1)"));
            }
            let tmax = positive("thrust_max_ratio", self.thrust_max_ratio)?;
            if !(tmax > 1.0 && tmax <= 2.0) {
                return Err(ParamError::new(
                    "thrust_max_ratio",
                    tmax,
                    "must be in (1, 2] (Lemma 2: T < 2 T_bar)",
                ));
            }
            positive("max_position_m", self.max_position_m)?;
            positive("max_body_rate_rad_s", self.max_body_rate_rad_s)?;
            Ok(())
        })
    }
}

/// The end-effector reference generator (Algorithm 1) and the approach phase.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct ReferenceConfig {
    /// `cart` or `door`.
    pub structure: StructureKind,
    /// Forward-update rate `r_fwd` [m/s].
    pub r_fwd_m_s: f64,
    /// Backward-update rate `r_back` [m/s].
    pub r_back_m_s: f64,
    /// `kappa` [m^2/s]: `delta <= kappa / |p_s_dot|` while the structure moves.
    pub kappa_m2_s: f64,
    /// Rest threshold on the structure speed `v_rest` [m/s].
    pub v_rest_m_s: f64,
    /// Largest penetration `delta_max` \[m\].
    pub delta_max_m: f64,
    /// Door: yaw tolerance before the forward update \[deg\].
    pub yaw_tol_deg: f64,
    /// Door: forward-update rate of the door variant [m/s]. See
    /// [`ReferenceParams::r_fwd_door_m_s`]. The paper gives no value; the default 0.015 m/s (an
    /// eighth of the cart's 0.12 m/s) is the one number inferred from its door runs: with it the
    /// blocked build-up of the pitch reference from 0 to 20 deg takes over 5 s as in the paper
    /// (measured values: docs/EXPERIMENTS.md, "Measured values"), the cart's rate about 2 s.
    pub r_fwd_door_m_s: f64,
    /// Whether `p_s_hat` follows the surface while the structure moves.
    pub follow_surface_while_moving: bool,
    /// Line 8: turn the measured end-effector-to-CoM offset to the yaw reference (`true`) or use
    /// it as measured (`false`). See [`ReferenceParams::offset_at_yaw_reference`].
    pub offset_at_yaw_reference: bool,
    /// Approach speed of the end-effector reference [m/s].
    pub approach_speed_m_s: f64,
    /// Contact is declared when the end-effector is this close to the surface \[m\].
    pub contact_tolerance_m: f64,
    /// Time constant of the structure-velocity filter \[s\] (line 6 and the logs).
    pub structure_speed_filter_eps_s: f64,
    /// Time constant of the rest test's own structure-velocity filter \[s\] (line 1: at rest while
    /// its speed is at most `v_rest_m_s`). See [`ReferenceParams::rest_filter`]: its default 0.2 s
    /// keeps the speed the motion capture's noise alone shows at a third of `v_rest_m_s`.
    pub rest_speed_filter_eps_s: f64,
    /// The safety envelope of the push (`[reference.envelope]`).
    pub envelope: EnvelopeConfig,
}

/// The safety envelope of the push ([`crate::push_reference`], E1/E2; docs/HEADING.md). Defaults
/// and their physical reasons:
/// - `tilt_margin_deg = 2`: the forward update stops 2 deg below the tilt limit. Against a face that
///   does not give way the horizontal DOB integrates the position error, so a penetration that keeps
///   growing only winds the demand further past the limit (delta ran to `delta_max` on the wall);
///   2 deg is twice the demand's noise. The push keeps rising to the limit through the DOB's own
///   integration, so a structure that breaks away below the limit still moves (the 42 kg cart at a
///   38 deg demand).
/// - `tilt_backoff_above_limit_deg = 4`: the push backs off once the measured tilt exceeds the tilt
///   limit by 4 deg: the contact's pitching moment makes the tilt overshoot a reference held at the
///   limit by about 5 deg (wall, 40 deg limit), so the push is pared down to what keeps it within
///   4 deg; with the calibration's 40 deg limit that is 44 deg, 6 deg under the paper's 50 deg.
/// - `heading_hold_deg = 3` / `heading_backoff_deg = 10`: the push through a pad 0.45 m ahead of
///   the CoM is a negative yaw spring of `0.45 F` N m/rad, and the rotors' drag torque is about
///   0.6 N m: at a 25 N push the drag torque balances it only up to about 3 deg, so the push stops
///   growing there (the door's line 2a, for every structure); beyond 10 deg with the structure at
///   rest the push must fall for the heading to come back (docs/HEADING.md). While the structure
///   moves the heading test does not back off: a turning door face makes the yaw reference run
///   ahead (errors of 6-7 deg measured on the doors) and lines 5-6 already shrink the penetration.
/// - `yaw_moment_backoff_n_m = 0.3`: what the heading can bear is a moment, not an angle: the push
///   `F` at the pad `L` ahead of the CoM turns a heading error `psi` further with `L F sin(psi)`,
///   and the rotors' drag holds at most about 0.6 N m, about half of it while the allocation spends
///   rotor range on the push's tilt and the contact's pitching moment (`yaw_torque_kept` 0.3-0.5
///   measured). So the push backs off, at rest and while the structure moves, once
///   `L F_hat |sin(psi)|` exceeds 0.3 N m. The doors' stick-slip needs it: a high-friction door
///   that slips turns its face 10-15 deg in a second with the push still at its kinetic friction
///   (the pad follows the face), the heading falls 7 deg behind at 9 N (0.5 N m) and, once the door
///   sticks again, runs away before the 10 deg angle test acts (`robustness-door`'s
///   `heading_lost`; docs/ROBUSTNESS.md). The nominal doors' largest moment is 0.15-0.21 N m.
/// - `yaw_moment_backoff_max_m = 0.3`: the horizontal DOB holds the push as a disturbance, and a
///   reference `d` behind the pad unwinds it only at about `m_c K_p d / eps_u` (4.4 N/s for a 2.2 kg
///   vehicle at the 0.1 m of `backoff_max_m`: a door that sticks again after a slip keeps 5 N for a
///   second, past what the light vehicle's drag torque holds). So this back-off alone may take the
///   reference 0.3 m out (13 N/s), and once the moment is back inside the budget the reference
///   returns at once to the pad, or to the face if the pad left it, and the contact is kept.
/// - `yaw_authority_min = 0` (off), `yaw_authority_tau_s = 0.2`: optionally, with the structure at
///   rest, back off once the allocation keeps less than this fraction of the yaw torque, low-passed
///   over 0.2 s. A persistent cut preceded the heading losses on the wall at the 1/16 ms step, but
///   at 0.9 the doors back off in their ordinary yaw catch-up and no door run completed over
///   30 seeds (docs/HEADING.md), so it is off.
/// - `hold_force_at_tilt_limit = false`: optionally, while the tilt limit cuts the demand, put the
///   reference at the pad (the force holds instead of the DOB winding past the limit). Off: with
///   it the 42 kg cart, whose break-away needs the demand at the limit, moved in 1 of 30 seeds.
/// - `push_budget_below_limit_deg = 4`, `push_hold_fraction = 0.95`, `push_budget_dwell_s = 0.3`,
///   `push_release_m = 0.02`: the push budget. Against a face that does not give way the
///   horizontal DOB integrates the push up to the tilt limit, where the contact's pitching moment
///   (the pad's friction at the 0.45 m lever) takes the rear rotors to their lower thrust bound and
///   the allocation cuts the yaw torque that holds the heading against the push's negative yaw
///   stiffness (docs/HEADING.md). The force estimate `F_hat` (the larger of the horizontal DOB's
///   estimate and the applied horizontal command, along the face's normal) is compared with the
///   budget, the force held at a tilt 4 deg under the limit (36 deg at the calibration's 40 deg).
///   The DOB's nominal model `G_u_bar = (T_bar / m_c) Psi` is linear in `Phi` at the hover thrust,
///   so both read a force held at tilt `phi` as `T_bar sin(phi)`, not the true `m_c g tan(phi)`:
///   the budget is `T_bar sin(tilt_limit - 4 deg)` in those units (14.5 N for the 2.51 kg vehicle;
///   a true force of 17.9 N). Above 95 % of it (about a 34 deg tilt, above the 42 kg cart's
///   32.4 deg break-away) the forward update holds. Once the estimate has stayed over the budget
///   with the structure at rest for 0.3 s (the DOB's `eps_u` 0.2 s plus the structure-speed
///   filter's 0.1 s: a structure that gave way at the budget shows a speed above `v_rest` by then)
///   the penetration is capped at the pad and the cap lowered at `r_backoff_m_s`, down to
///   `-backoff_max_m`; below the hold threshold it rises again at the forward rate. Algorithm 1's
///   delta is kept under the cap: once the face moved 2 cm (above the motion capture's noise, under
///   the 5 cm the summary calls moved) the structure gave way, the cap goes and the push goes on as
///   the paper's. Measured (docs/HEADING.md): the unmovable structures held at 16-17 N with the
///   tilt under 43 deg; with a 0.6 s dwell the overweight cart lost its heading on 1 of 10 seeds,
///   without a dwell the 42 kg cart's break-away peak was cut and its pitch fell under the 33 kg's.
/// - `r_backoff_m_s = 0.2`: the backward-update rate `r_back`.
/// - `backoff_max_m = 0.1`: the reference goes at most 10 cm in front of the surface, so the pad
///   stays close (well within 0.3 m) while the force winds down.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct EnvelopeConfig {
    /// Whether the envelope acts (`false`: the paper's Algorithm 1 alone).
    pub enabled: bool,
    /// E1: forward update only while the demanded tilt is below `tilt_limit_deg - this` \[deg\].
    pub tilt_margin_deg: f64,
    /// E2: back off while the measured tilt exceeds `tilt_limit_deg + this` \[deg\].
    pub tilt_backoff_above_limit_deg: f64,
    /// E1: forward update only while the heading error is below this \[deg\].
    pub heading_hold_deg: f64,
    /// E2: back off while the heading error exceeds this \[deg\].
    pub heading_backoff_deg: f64,
    /// E2: back off, at rest or moving, while the push's yaw moment `L F_hat |sin(heading error)|`
    /// exceeds this \[N m\].
    pub yaw_moment_backoff_n_m: f64,
    /// E2: how far in front of the surface the yaw-moment back-off alone may take the reference
    /// \[m\] (at least `backoff_max_m`).
    pub yaw_moment_backoff_max_m: f64,
    /// E2: fraction of the commanded yaw torque the allocation must keep (low-passed) \[1\].
    pub yaw_authority_min: f64,
    /// Time constant of that low-pass filter \[s\].
    pub yaw_authority_tau_s: f64,
    /// E1: reference at the pad while the tilt limit cuts the demand.
    pub hold_force_at_tilt_limit: bool,
    /// E2: the push budget is the DOB's reading of the force held at a tilt this far below
    /// `limits.tilt_limit_deg`, `T_bar sin(tilt_limit - this)`; back off while the estimate exceeds
    /// it \[deg\].
    pub push_budget_below_limit_deg: f64,
    /// E1: the forward update holds while the force estimate exceeds this fraction of the budget \[1\].
    pub push_hold_fraction: f64,
    /// E2: the budget's cap on the penetration is released once the face moved this far from
    /// where the cap was set \[m\].
    pub push_release_m: f64,
    /// E2: the cap is set once the estimate stayed over the budget, at rest, this long \[s\].
    pub push_budget_dwell_s: f64,
    /// E2: back-off rate of the reference [m/s].
    pub r_backoff_m_s: f64,
    /// E2: largest distance of the reference in front of the surface \[m\].
    pub backoff_max_m: f64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            tilt_margin_deg: 2.0,
            tilt_backoff_above_limit_deg: 4.0,
            heading_hold_deg: 3.0,
            heading_backoff_deg: 10.0,
            yaw_moment_backoff_n_m: 0.3,
            yaw_moment_backoff_max_m: 0.3,
            yaw_authority_min: 0.0,
            yaw_authority_tau_s: 0.2,
            hold_force_at_tilt_limit: false,
            push_budget_below_limit_deg: 4.0,
            push_hold_fraction: 0.95,
            push_release_m: 0.02,
            push_budget_dwell_s: 0.3,
            r_backoff_m_s: 0.2,
            backoff_max_m: 0.1,
        }
    }
}

impl EnvelopeConfig {
    /// Checks each field on its own (the bounds against `limits.tilt_limit_deg` are checked by
    /// [`ControllerConfig::validate`]); errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive("tilt_margin_deg", self.tilt_margin_deg)?;
            positive("heading_hold_deg", self.heading_hold_deg)?;
            positive("yaw_moment_backoff_n_m", self.yaw_moment_backoff_n_m)?;
            positive("yaw_moment_backoff_max_m", self.yaw_moment_backoff_max_m)?;
            positive("r_backoff_m_s", self.r_backoff_m_s)?;
            non_negative("yaw_authority_tau_s", self.yaw_authority_tau_s)?;
            positive("backoff_max_m", self.backoff_max_m)?;
            positive("push_release_m", self.push_release_m)?;
            non_negative("push_budget_dwell_s", self.push_budget_dwell_s)?;
            Ok(())
        })
    }

    /// Checks the fields that are bounded by the tilt limit `tilt_limit_deg` and by each other;
    /// errors name `path.<field>`.
    fn validate_against_limit(
        &self,
        path: &'static str,
        tilt_limit_deg: f64,
    ) -> Result<(), ParamError> {
        within(path, || {
            if !(self.tilt_margin_deg < tilt_limit_deg) {
                return Err(ParamError::new(
                    "tilt_margin_deg",
                    self.tilt_margin_deg,
                    "below limits.tilt_limit_deg",
                ));
            }
            let backoff_deg = tilt_limit_deg + self.tilt_backoff_above_limit_deg;
            if !(self.tilt_backoff_above_limit_deg > -self.tilt_margin_deg && backoff_deg < 90.0) {
                return Err(ParamError::new(
                    "tilt_backoff_above_limit_deg",
                    self.tilt_backoff_above_limit_deg,
                    "above -tilt_margin_deg, with limits.tilt_limit_deg + it below 90",
                ));
            }
            if !(self.heading_backoff_deg >= self.heading_hold_deg
                && self.heading_backoff_deg < 180.0)
            {
                return Err(ParamError::new(
                    "heading_backoff_deg",
                    self.heading_backoff_deg,
                    "at least heading_hold_deg and below 180",
                ));
            }
            if !(self.push_budget_below_limit_deg >= 0.0
                && self.push_budget_below_limit_deg < tilt_limit_deg)
            {
                return Err(ParamError::new(
                    "push_budget_below_limit_deg",
                    self.push_budget_below_limit_deg,
                    "in [0, limits.tilt_limit_deg)",
                ));
            }
            if !(self.push_hold_fraction > 0.0 && self.push_hold_fraction <= 1.0) {
                return Err(ParamError::new(
                    "push_hold_fraction",
                    self.push_hold_fraction,
                    "in (0, 1]",
                ));
            }
            if !(0.0..=1.0).contains(&self.yaw_authority_min) {
                return Err(ParamError::new(
                    "yaw_authority_min",
                    self.yaw_authority_min,
                    "in [0, 1]",
                ));
            }
            Ok(())
        })
    }
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            structure: StructureKind::Cart,
            r_fwd_m_s: 0.12,
            r_back_m_s: 0.2,
            kappa_m2_s: 0.02,
            v_rest_m_s: 0.01,
            delta_max_m: 0.5,
            yaw_tol_deg: 3.0,
            r_fwd_door_m_s: 0.015,
            follow_surface_while_moving: true,
            offset_at_yaw_reference: true,
            approach_speed_m_s: 0.2,
            contact_tolerance_m: 0.02,
            structure_speed_filter_eps_s: 0.1,
            rest_speed_filter_eps_s: 0.2,
            envelope: EnvelopeConfig::default(),
        }
    }
}

impl ReferenceConfig {
    /// Checks each rate, bound and time constant is finite and > 0, and the envelope's fields on
    /// their own; errors name `path.<field>` (`path.envelope.<field>`).
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive("r_fwd_m_s", self.r_fwd_m_s)?;
            positive("r_back_m_s", self.r_back_m_s)?;
            positive("kappa_m2_s", self.kappa_m2_s)?;
            positive("v_rest_m_s", self.v_rest_m_s)?;
            positive("delta_max_m", self.delta_max_m)?;
            positive("yaw_tol_deg", self.yaw_tol_deg)?;
            positive("r_fwd_door_m_s", self.r_fwd_door_m_s)?;
            positive("approach_speed_m_s", self.approach_speed_m_s)?;
            positive("contact_tolerance_m", self.contact_tolerance_m)?;
            positive("structure_speed_filter_eps_s", self.structure_speed_filter_eps_s)?;
            positive("rest_speed_filter_eps_s", self.rest_speed_filter_eps_s)?;
            self.envelope.validate("envelope")
        })
    }
}

/// Everything the controller is tuned with (the scenario file's `[controller]` table).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct ControllerConfig {
    /// Period of the position loop (horizontal DOB, altitude DOB, reference generator) \[s\].
    pub position_period_s: f64,
    /// Period of the attitude loop (attitude DOB, P-PID, allocation) \[s\].
    pub attitude_period_s: f64,
    /// Horizontal PD of `Phi_0`.
    pub horizontal: PdGains,
    /// Altitude PD of `T_0`.
    pub altitude: PdGains,
    /// Attitude P-PID.
    pub attitude: AttitudeGains,
    /// The `pid` baseline's cascade.
    pub pid: CascadedPidGains,
    /// Disturbance observers.
    pub dob: DobConfig,
    /// Limits and input guards.
    pub limits: LimitsConfig,
    /// Reference generator.
    pub reference: ReferenceConfig,
    /// Time constant of the CoM velocity filter \[s\].
    pub velocity_filter_eps_s: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            position_period_s: 0.01,
            attitude_period_s: 0.004,
            horizontal: PdGains { kp_per_s2: 4.0, kd_per_s: 4.0 },
            altitude: PdGains { kp_per_s2: 16.0, kd_per_s: 8.0 },
            attitude: AttitudeGains::default(),
            pid: CascadedPidGains::default(),
            dob: DobConfig::default(),
            limits: LimitsConfig::default(),
            reference: ReferenceConfig::default(),
            velocity_filter_eps_s: 0.02,
        }
    }
}

impl ControllerConfig {
    /// Checks every block under its section of the file (`horizontal.kp_per_s2`,
    /// `dob.saturation_u_m_s2.bound`, `reference.envelope.tilt_margin_deg`, ...) and the bounds
    /// between blocks (the envelope against `limits.tilt_limit_deg`).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("position_period_s", self.position_period_s)?;
        positive("attitude_period_s", self.attitude_period_s)?;
        self.horizontal.validate("horizontal")?;
        self.altitude.validate("altitude")?;
        self.attitude.validate("attitude")?;
        self.pid.validate("pid")?;
        self.dob.validate("dob")?;
        self.limits.validate("limits")?;
        self.reference.validate("reference")?;
        within("reference", || {
            self.reference.envelope.validate_against_limit("envelope", self.limits.tilt_limit_deg)
        })?;
        positive("velocity_filter_eps_s", self.velocity_filter_eps_s)?;
        Ok(())
    }
}

/// One rotor as the flight software knows it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct RotorNominal {
    /// Position along x_B \[m\].
    pub x_m: f64,
    /// Position along y_B \[m\].
    pub y_m: f64,
    /// Signed yaw coefficient \[m\]: this rotor's thrust `f` gives `yaw_m f` of torque about z_B.
    pub yaw_m: f64,
    /// Smallest thrust \[N\].
    pub thrust_min_n: f64,
    /// Largest thrust \[N\].
    pub thrust_max_n: f64,
    /// First-order time constant of the rotor's thrust response \[s\] (the robot file's
    /// `time_constant_s`; 0 = instantaneous).
    #[cfg_attr(feature = "serde", serde(default))]
    pub time_constant_s: f64,
}

/// What the flight software knows about the vehicle (the nominal model).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct VehicleNominal {
    /// Total mass of the aerial manipulator `m_c` \[kg\].
    pub mass_kg: f64,
    /// Diagonal of the multirotor's inertia `J_B` [kg m^2].
    pub inertia_kg_m2: [f64; 3],
    /// The four rotors.
    pub rotors: [RotorNominal; 4],
}

impl VehicleNominal {
    /// Checks the mass and the inertia's diagonal are finite and > 0 (the rotors are checked by
    /// the [`Mixer`]); errors name `path.<field>`.
    pub fn validate(&self, path: &'static str) -> Result<(), ParamError> {
        within(path, || {
            positive("mass_kg", self.mass_kg)?;
            positive3("inertia_kg_m2", &self.inertia_kg_m2)?;
            for r in &self.rotors {
                let t = non_negative("rotors.time_constant_s", r.time_constant_s)?;
                if t > 1.0 {
                    return Err(ParamError::new(
                        "rotors.time_constant_s",
                        t,
                        "must be in [0, 1] s",
                    ));
                }
            }
            Ok(())
        })
    }

    /// The default S500 quad-X with its 2-DoF arm (docs/MODEL.md): 2.7 kg, `J_B = diag(0.03, 0.03, 0.05)`,
    /// rotors at 0.24 m from the centre on the diagonals, 0-20 N each, `k_m/k_f = 0.016 m`, 30 ms
    /// rotor time constant.
    /// Rotors: 0 front-right and 1 back-left spin counter-clockwise (yaw coefficient `-0.016`),
    /// 2 front-left and 3 back-right clockwise (`+0.016`).
    pub fn s500() -> Self {
        let a = 0.24 * core::f64::consts::FRAC_1_SQRT_2;
        let r = |x_m: f64, y_m: f64, yaw_m: f64| RotorNominal {
            x_m,
            y_m,
            yaw_m,
            thrust_min_n: 0.0,
            thrust_max_n: 20.0,
            time_constant_s: 0.03,
        };
        Self {
            mass_kg: 2.7,
            inertia_kg_m2: [0.03, 0.03, 0.05],
            rotors: [r(a, -a, -0.016), r(-a, a, -0.016), r(a, a, 0.016), r(-a, -a, 0.016)],
        }
    }

    /// Nominal hover thrust `T_bar = m_c g` \[N\].
    pub fn hover_thrust_n(&self) -> f64 {
        self.mass_kg * GRAVITY_M_S2
    }
}

impl Default for VehicleNominal {
    fn default() -> Self {
        Self::s500()
    }
}

/// Validated parameters of the whole controller, built only by [`ControllerParams::new`]. The fields
/// are public for reading (logs, reports); treat them as read-only, since changing one after
/// validation bypasses the checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    /// The configuration it was built from.
    pub config: ControllerConfig,
    /// The nominal vehicle.
    pub nominal: VehicleNominal,
    /// The variant.
    pub variant: Variant,
    /// `T_bar = m_c g` \[N\].
    pub hover_thrust_n: f64,
    /// Thrust range `[T_min, T_max]` \[N\].
    pub thrust_range_n: [f64; 2],
    /// Tilt limit \[rad\].
    pub tilt_limit_rad: f64,
    /// `sin(tilt_limit_rad)`: the bound on `|Phi|`.
    pub sin_tilt_limit: f64,
    /// Horizontal DOB (8).
    pub dob_u: HorizontalDobParams,
    /// Altitude channel of (22).
    pub dob_z: AltitudeDobParams,
    /// Attitude channels of (22).
    pub dob_att: AttitudeDobParams,
    /// CoM velocity filter at the position period.
    pub velocity_filter: QFilterParams,
    /// Reference generator.
    pub reference: ReferenceParams,
    /// Mixer.
    pub mixer: Mixer,
    /// The rotors' nominal lag at the attitude period, in the fully-actuated DOB's command filters
    /// ([`RotorLagParams::NONE`] without `dob.model_rotor_lag` or for `dob-paper`).
    pub rotor_lag: RotorLagParams,
    /// `dob.position_delay_s` in position periods (0 for `dob-paper`).
    pub position_delay_periods: f64,
    /// The horizontal DOB is fed the measured tilt (`dob.horizontal_measured_tilt`; not for
    /// `dob-paper`).
    pub horizontal_measured_tilt: bool,
    /// `dob.push_moment_limit_n_m`, [`f64::INFINITY`] when off or for `dob-paper` \[N m\].
    pub push_moment_limit_n_m: f64,
}

impl ControllerParams {
    /// Validates the configuration and the nominal vehicle for a variant.
    pub fn new(
        config: ControllerConfig,
        nominal: VehicleNominal,
        variant: Variant,
    ) -> Result<Self, ParamError> {
        config.validate()?;
        nominal.validate("nominal")?;
        let c = &config;
        let (hp, ha) = (c.position_period_s, c.attitude_period_s);
        let (m, j) = (nominal.mass_kg, nominal.inertia_kg_m2);
        let t_bar = m * GRAVITY_M_S2;
        let d = &c.dob;
        let sat_u = d.saturation_u_m_s2.to_saturation("dob.saturation_u_m_s2")?;
        let sat_z = d.saturation_z_m_s2.to_saturation("dob.saturation_z_m_s2")?;
        let sat_a = d.saturation_attitude_rad_s2.to_saturation("dob.saturation_attitude_rad_s2")?;
        let (l, r) = (&c.limits, &c.reference);
        let (tilt, tmin, tmax) = (l.tilt_limit_deg, l.thrust_min_ratio, l.thrust_max_ratio);
        let ev = &r.envelope;
        // The push budget: the horizontal DOB's reading (linear in Phi at the hover thrust) of the
        // force held at the budget's tilt.
        let push_budget_n =
            t_bar * libm::sin((l.tilt_limit_deg - ev.push_budget_below_limit_deg).to_radians());

        let mixer = Mixer::new(
            core::array::from_fn(|i| nominal.rotors[i].x_m),
            core::array::from_fn(|i| nominal.rotors[i].y_m),
            core::array::from_fn(|i| nominal.rotors[i].yaw_m),
            core::array::from_fn(|i| nominal.rotors[i].thrust_min_n),
            core::array::from_fn(|i| nominal.rotors[i].thrust_max_n),
        )?;
        if !(mixer.max_collective_thrust_n() > t_bar) {
            return Err(ParamError::new(
                "nominal.rotors.thrust_max_n",
                mixer.max_collective_thrust_n(),
                "the rotors together must lift more than m_c g",
            ));
        }

        let robust = variant.has_robust_nominal();
        let tau_n = nominal.rotors.iter().map(|r| r.time_constant_s).sum::<f64>() / 4.0;
        let rotor_lag = if robust && d.model_rotor_lag {
            RotorLagParams::new(tau_n, ha)
        } else {
            RotorLagParams::NONE
        };
        let position_delay_periods = if robust { d.position_delay_s / hp } else { 0.0 };
        if !(position_delay_periods <= (DELAY_SAMPLES - 1) as f64) {
            return Err(ParamError::new(
                "dob.position_delay_s",
                d.position_delay_s,
                "at most 15 position periods (the delay line's length)",
            ));
        }

        let q = |eps: f64, h: f64, name: &'static str| {
            QFilterParams::new(d.a0, d.a1, eps, h)
                .map_err(|e| ParamError::new(name, e.value, e.requirement))
        };
        let lambda_z = sqrt(m);
        let lambda_att = sqrt(j[0].min(j[1]).min(j[2]));
        let vel_filter = QFilterParams::new(1.0, 2.0, c.velocity_filter_eps_s, hp)
            .map_err(|e| ParamError::new("velocity_filter_eps_s", e.value, e.requirement))?;
        let speed_filter = QFilterParams::new(1.0, 2.0, r.structure_speed_filter_eps_s, hp)
            .map_err(|e| {
                ParamError::new("reference.structure_speed_filter_eps_s", e.value, e.requirement)
            })?;
        let rest_filter =
            QFilterParams::new(1.0, 2.0, r.rest_speed_filter_eps_s, hp).map_err(|e| {
                ParamError::new("reference.rest_speed_filter_eps_s", e.value, e.requirement)
            })?;

        Ok(Self {
            config,
            nominal,
            variant,
            hover_thrust_n: t_bar,
            thrust_range_n: [tmin * t_bar, (tmax * t_bar).min(mixer.max_collective_thrust_n())],
            tilt_limit_rad: tilt.to_radians(),
            sin_tilt_limit: libm::sin(tilt.to_radians()),
            dob_u: HorizontalDobParams {
                filter: q(d.eps_u_s, hp, "dob.eps_u_s")?,
                saturation: sat_u,
                g_bar_m_s2: t_bar / m,
            },
            dob_z: AltitudeDobParams {
                channel: FullyActuatedChannelParams {
                    filter: q(d.eps_z_s, hp, "dob.eps_z_s")?,
                    saturation: sat_z.scaled(lambda_z),
                    lambda: lambda_z,
                },
                mass_kg: m,
                gravity_m_s2: GRAVITY_M_S2,
            },
            dob_att: AttitudeDobParams {
                channel: FullyActuatedChannelParams {
                    filter: q(d.eps_f_s, ha, "dob.eps_f_s")?,
                    saturation: sat_a.scaled(lambda_att),
                    lambda: lambda_att,
                },
                inertia_kg_m2: j,
                rate_from_gyro: robust && d.attitude_rate_from_gyro,
            },
            velocity_filter: vel_filter,
            reference: ReferenceParams {
                structure: r.structure,
                r_fwd_m_s: r.r_fwd_m_s,
                r_back_m_s: r.r_back_m_s,
                kappa_m2_s: r.kappa_m2_s,
                v_rest_m_s: r.v_rest_m_s,
                delta_max_m: r.delta_max_m,
                yaw_tol_rad: r.yaw_tol_deg.to_radians(),
                r_fwd_door_m_s: r.r_fwd_door_m_s,
                follow_surface_while_moving: r.follow_surface_while_moving,
                offset_at_yaw_reference: r.offset_at_yaw_reference,
                approach_speed_m_s: r.approach_speed_m_s,
                contact_tolerance_m: r.contact_tolerance_m,
                speed_filter,
                rest_filter,
                period_s: hp,
                envelope: if r.envelope.enabled {
                    EnvelopeParams {
                        enabled: true,
                        tilt_hold_rad: (l.tilt_limit_deg - r.envelope.tilt_margin_deg).to_radians(),
                        tilt_backoff_rad: (l.tilt_limit_deg
                            + r.envelope.tilt_backoff_above_limit_deg)
                            .to_radians(),
                        heading_hold_rad: r.envelope.heading_hold_deg.to_radians(),
                        heading_backoff_rad: r.envelope.heading_backoff_deg.to_radians(),
                        yaw_moment_backoff_n_m: r.envelope.yaw_moment_backoff_n_m,
                        yaw_moment_backoff_max_m: r.envelope.yaw_moment_backoff_max_m,
                        yaw_authority_min: r.envelope.yaw_authority_min,
                        yaw_authority_tau_s: r.envelope.yaw_authority_tau_s,
                        hold_force_at_tilt_limit: r.envelope.hold_force_at_tilt_limit,
                        push_hold_n: r.envelope.push_hold_fraction * push_budget_n,
                        push_budget_n,
                        push_release_m: r.envelope.push_release_m,
                        push_budget_dwell_s: r.envelope.push_budget_dwell_s,
                        r_backoff_m_s: r.envelope.r_backoff_m_s,
                        backoff_max_m: r.envelope.backoff_max_m,
                    }
                } else {
                    EnvelopeParams::OFF
                },
            },
            mixer,
            rotor_lag,
            position_delay_periods,
            horizontal_measured_tilt: robust && d.horizontal_measured_tilt,
            push_moment_limit_n_m: if robust && d.push_moment_limit_n_m > 0.0 {
                d.push_moment_limit_n_m
            } else {
                f64::INFINITY
            },
        })
    }
}
