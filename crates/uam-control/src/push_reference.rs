//! The end-effector reference generator (Section IV, Algorithm 1 as reconstructed in docs/CONTROLLER.md),
//! with the approach phase before contact. Every reconstructed choice is a field of
//! [`ReferenceParams`].
//!
//! Phases ([`Phase`]):
//! - `Hover`: no surface measured; hold the CoM position and yaw where the vehicle was.
//! - `Approach`: the end-effector reference moves toward the surface point along the inward normal
//!   `n_s = [cos yaw_s, sin yaw_s, 0]` at `approach_speed_m_s`, at the contact height; switches to
//!   `Push` once the measured end-effector is within `contact_tolerance_m` of the surface (along `n_s`).
//! - `Push`, every tick of period `h`:
//! ```text
//! 1: if |p_s_dot| <= v_rest:                         structure at rest (rest_filter)
//! 2:     p_s_hat <- p_s ; n_s <- inward normal of the contact surface
//! 2a:    [door] if |phi_z - phi_s,z| > yaw_tol: skip 3   (defer until orientation matches)
//! 3:     delta <- min(delta + r_fwd h, delta_max)     forward update (door: r_fwd_door)
//! 4: else                                             structure moving
//!        [follow_surface_while_moving] p_s_hat <- p_s ; n_s <- inward normal
//! 5:     delta <- max(0, delta - r_back h)            backward update
//! 6:     delta <- min(delta, kappa / |p_s_dot|)       inverse-proportional to speed
//! 7: p_e,r <- p_s_hat + delta n_s ;  phi_z,r <- phi_s,z
//! 8: q_u,r <- horizontal part of p_e,r - (p_e - p_c)
//! ```
//! Safety envelope (every structure; docs/HEADING.md), applied on top of lines 1-6 while pushing:
//! ```text
//! E1: forward update (line 3) only while the demanded tilt < tilt_limit - tilt_margin,
//!     |phi_z - phi_s,z| < heading_hold, F_hat < push_hold     (else: delta holds)
//!     [hold_force_at_tilt_limit] while the tilt limit cuts the demand: delta <- min(delta, pen)
//! E2: back off if the measured tilt > tilt_backoff, or F_hat > push_budget, or, with the structure at rest,
//!     |phi_z - phi_s,z| > heading_backoff or the yaw torque the allocation kept (low-passed,
//!     yaw_authority_tau) < yaw_authority_min:
//!     delta <- max(min(delta, pen) - r_backoff h, -backoff_max)   (pen: measured penetration)
//! ```
//! Holding stops the growth of the penetration; backing off first puts the reference at the pad
//! (`delta = pen`: the position error, and with it the horizontal DOB's integration, stops) and then
//! moves it out of the surface, so the push force falls. Carts and doors that break away inside the
//! envelope see the paper's Algorithm 1 unchanged.
//!
//! `F_hat` is the push budget's measure of the contact force: the horizontal DOB's estimate of the
//! disturbance along the inward normal, times the nominal mass (`m_c u_u . n_s`; without a
//! horizontal DOB, the applied horizontal command `m_c G_u_bar Phi . n_s`, which equals the contact
//! force whenever the vehicle is at rest against the face). The budget caps the force, and with it
//! the tilt, below the tilt limit: there the allocation still has rotor range for the yaw torque
//! that holds the heading against the push's negative yaw stiffness (docs/HEADING.md).
//!
//! The structure speed `|p_s_dot|` is the horizontal speed estimated from the surface measurements
//! by a [`VelocityEstimator`]. The CoM altitude reference is the contact height `p_s,z` minus the
//! end-effector's current height offset from the CoM, `p_e,z - p_c,z`.

#![allow(non_snake_case)] // frame-annotated names (docs/ARCHITECTURE.md, "Conventions in code")

use crate::math::{Vec3, norm2, wrap_angle};
use crate::q_filter::QFilterParams;
use crate::velocity_estimator::VelocityEstimator;
use core::f64::consts::FRAC_PI_2;

/// The push's yaw moment about the CoM \[N m\] (docs/HEADING.md): the face's force `force_n` at
/// the pad, `lever_m` ahead of the CoM, turns a heading error `psi` further with
/// `lever F |sin psi|`, taken at its largest beyond 90 deg. The envelope's yaw-moment back-off and
/// the robust `dob`'s cap on its push ([`crate::dob_horizontal::push_moment_cap`]) both use it.
#[inline]
pub fn push_yaw_moment_n_m(lever_m: f64, force_n: f64, heading_error_rad: f64) -> f64 {
    lever_m * force_n * libm::sin(libm::fabs(heading_error_rad).min(FRAC_PI_2))
}

/// The kind of structure, which selects the variant of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "lowercase")
)]
pub enum StructureKind {
    /// A rolling cart (or a wall): plain Algorithm 1.
    #[default]
    Cart,
    /// A hinged door: the forward update waits until the yaw matches the surface (line 2a).
    Door,
}

/// Phase of the reference generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// No surface: hold position.
    #[default]
    Hover,
    /// Bringing the end-effector to the surface.
    Approach,
    /// Algorithm 1.
    Push,
}

impl Phase {
    /// A small integer for logs: Hover 0, Approach 1, Push 2.
    pub fn as_index(self) -> u8 {
        match self {
            Phase::Hover => 0,
            Phase::Approach => 1,
            Phase::Push => 2,
        }
    }
}

/// The safety envelope of the push (module docs, E1/E2; docs/HEADING.md for the physics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeParams {
    /// Whether the envelope acts (`false`: the paper's Algorithm 1 alone).
    pub enabled: bool,
    /// E1: the forward update stops once the demanded tilt (the horizontal DOB's `Phi_r` before the
    /// tilt limit) exceeds this \[rad\] (the tilt limit minus a margin).
    pub tilt_hold_rad: f64,
    /// E2: back off while the measured tilt exceeds this \[rad\].
    pub tilt_backoff_rad: f64,
    /// E1: the forward update stops while the heading error exceeds this \[rad\].
    pub heading_hold_rad: f64,
    /// E2: back off while the heading error exceeds this \[rad\].
    pub heading_backoff_rad: f64,
    /// E2: back off, at rest or moving, while the push's yaw moment about the CoM,
    /// `L F_hat |sin(phi_z - phi_s,z)|` (`L` the measured horizontal distance from the CoM to the
    /// pad), exceeds this \[N m\]: the negative yaw spring's torque the rotors' drag must hold.
    pub yaw_moment_backoff_n_m: f64,
    /// E2: how far in front of the surface the yaw-moment back-off alone may take the reference \[m\].
    pub yaw_moment_backoff_max_m: f64,
    /// E1/E2: fraction of the commanded yaw torque the allocation must keep (below it the rotors
    /// have no yaw authority left against the push's negative yaw stiffness) \[1\].
    pub yaw_authority_min: f64,
    /// Time constant of the first-order filter on the kept yaw-torque fraction \[s\]: single ticks
    /// of yaw saturation under noise are not a loss of authority, a persistent cut is.
    pub yaw_authority_tau_s: f64,
    /// E1: while the tilt limit cuts the demand, put the reference at the pad (hold the force).
    pub hold_force_at_tilt_limit: bool,
    /// E1: the forward update stops while the estimated contact force `F_hat` exceeds this \[N\].
    pub push_hold_n: f64,
    /// E2: back off while the estimated contact force `F_hat` exceeds this \[N\] (the push budget).
    pub push_budget_n: f64,
    /// E2: the budget's cap on the penetration is released once the face moved this far from
    /// where the cap was set (the structure gave way) \[m\].
    pub push_release_m: f64,
    /// E2: the cap is set once the estimate stayed over the budget, at rest, this long \[s\].
    pub push_budget_dwell_s: f64,
    /// E2: rate at which the reference moves out of the surface [m/s].
    pub r_backoff_m_s: f64,
    /// E2: the reference goes at most this far in front of the surface \[m\].
    pub backoff_max_m: f64,
}

impl EnvelopeParams {
    /// No envelope: the paper's Algorithm 1.
    pub const OFF: EnvelopeParams = EnvelopeParams {
        enabled: false,
        tilt_hold_rad: f64::INFINITY,
        tilt_backoff_rad: f64::INFINITY,
        heading_hold_rad: f64::INFINITY,
        heading_backoff_rad: f64::INFINITY,
        yaw_moment_backoff_n_m: f64::INFINITY,
        yaw_moment_backoff_max_m: 0.0,
        yaw_authority_min: 0.0,
        yaw_authority_tau_s: 0.0,
        hold_force_at_tilt_limit: false,
        push_hold_n: f64::INFINITY,
        push_budget_n: f64::INFINITY,
        push_release_m: f64::INFINITY,
        push_budget_dwell_s: 0.0,
        r_backoff_m_s: 0.0,
        backoff_max_m: 0.0,
    };
}

/// What the envelope did on a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvelopeState {
    /// Inside the envelope: Algorithm 1 as is.
    #[default]
    Free,
    /// E1: the forward update is held.
    Hold,
    /// E2: the reference backs off.
    BackOff,
}

impl EnvelopeState {
    /// A small integer for logs: Free 0, Hold 1, BackOff 2.
    pub fn as_index(self) -> u8 {
        match self {
            EnvelopeState::Free => 0,
            EnvelopeState::Hold => 1,
            EnvelopeState::BackOff => 2,
        }
    }
}

/// Read-only parameters of the reference generator (validated in `ControllerParams::new`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceParams {
    /// Cart or door variant.
    pub structure: StructureKind,
    /// Forward-update rate `r_fwd` [m/s].
    pub r_fwd_m_s: f64,
    /// Backward-update rate `r_back` [m/s].
    pub r_back_m_s: f64,
    /// Speed-penetration constant `kappa` [m^2/s]: `delta <= kappa / |p_s_dot|` while moving.
    pub kappa_m2_s: f64,
    /// Structure speed below which it is at rest `v_rest` [m/s].
    pub v_rest_m_s: f64,
    /// Largest penetration `delta_max` \[m\].
    pub delta_max_m: f64,
    /// Door only: yaw tolerance of line 2a \[rad\].
    pub yaw_tol_rad: f64,
    /// Door only: the forward-update rate of line 3 [m/s], used in place of `r_fwd_m_s`. The
    /// paper (Section V-C): "we update the penetration level more conservatively (i.e. smaller) by
    /// inserting an if statement between the line number 2 and 3 in Algorithm 1", with the result
    /// that "only little penetrating reference can be found" and the pitch reference takes over
    /// 5 s to reach 20 deg on the door against about 2 s on the cart.
    pub r_fwd_door_m_s: f64,
    /// Whether `p_s_hat`, `n_s` follow the surface while it moves (`true`) or hold the last rest pose.
    pub follow_surface_while_moving: bool,
    /// Line 8 (reconstructed choice): the CoM reference is `p_e,r` minus the end-effector-to-CoM
    /// offset of the current arm configuration. With `true` that offset is turned about z to the
    /// yaw reference (its length and height stay as measured), so the CoM reference lies on the
    /// line through `p_e,r` along the inward normal: a yaw error then moves the CoM off that line
    /// and the position loop, acting through the pinned pad, turns the vehicle back. With `false`
    /// the offset is used as measured and follows any yaw error, which leaves the yaw about the
    /// contact point to the weak drag-torque yaw loop alone (pushing through a lever ahead of the
    /// CoM is a negative yaw spring).
    pub offset_at_yaw_reference: bool,
    /// Approach speed of the end-effector reference [m/s].
    pub approach_speed_m_s: f64,
    /// Distance of the end-effector to the surface below which contact is declared \[m\].
    pub contact_tolerance_m: f64,
    /// Filter for the structure velocity (`eps` = `structure_speed_filter_eps_s`, position period):
    /// line 6 and the logged speed.
    pub speed_filter: QFilterParams,
    /// The rest test's (line 1) own, slower velocity filter (`eps` = `rest_speed_filter_eps_s`).
    /// The surface point is measured by motion capture: a door's from its slab's yaw, so an
    /// attitude noise `sigma_a` moves it by `l sigma_a` at the lever arm `l` on every frame
    /// (5 mm at 5 mrad and 1 m). The filter `s / (eps s + 1)^2` turns white noise `sigma_p` sampled
    /// at period `h` into a speed of standard deviation `sigma_p sqrt(h / (4 eps^3))`: 7.9 mm/s at
    /// `eps = 0.1` s and `h = 10` ms, so a 1 cm/s `v_rest` calls the door moving on about one tick in
    /// five and the backward update (`r_back`, 13 times the door's forward rate) keeps the
    /// penetration at zero. At `eps = 0.2` s the noise is 2.8 mm/s, under a third of `v_rest`.
    pub rest_filter: QFilterParams,
    /// The loop period `h` \[s\].
    pub period_s: f64,
    /// The safety envelope.
    pub envelope: EnvelopeParams,
}

/// Inputs of the generator on one tick (measurements only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceInput {
    /// Target contact point on the surface \[m\] in W and yaw of its inward normal \[rad\], if measured.
    pub surface: Option<(Vec3, f64)>,
    /// Measured end-effector pad centre \[m\] in W.
    pub p_WE: Vec3,
    /// Measured whole-system CoM \[m\] in W.
    pub p_WC: Vec3,
    /// Measured vehicle yaw \[rad\].
    pub yaw_rad: f64,
    /// Measured tilt (angle of body z from world z) \[rad\].
    pub tilt_rad: f64,
    /// Tilt the horizontal loop demanded on the last tick, before the tilt limit \[rad\].
    pub tilt_demand_rad: f64,
    /// Smallest fraction of the commanded yaw torque the allocation kept since the last tick \[1\].
    pub yaw_torque_kept: f64,
    /// Whether the tilt limit cut the last tick's demand.
    pub tilt_limited: bool,
    /// Estimated contact force along the inward normal on the last tick, `F_hat` \[N\] (module docs).
    pub push_force_hat_n: f64,
}

/// Outputs of the generator on one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceOutput {
    /// Phase after this tick.
    pub phase: Phase,
    /// Penetration `delta` \[m\] (0 outside `Push`).
    pub delta_m: f64,
    /// End-effector reference `p_e,r` \[m\] in W (in `Hover`, the held CoM position plus the current offset).
    pub p_e_r_w: Vec3,
    /// Horizontal CoM reference `q_u,r` \[m\].
    pub q_u_r_m: [f64; 2],
    /// CoM altitude reference \[m\].
    pub z_r_m: f64,
    /// Yaw reference \[rad\].
    pub yaw_r_rad: f64,
    /// Estimated horizontal structure velocity [m/s].
    pub structure_velocity_m_s: [f64; 2],
    /// Its norm [m/s].
    pub structure_speed_m_s: f64,
    /// Whether the structure counts as at rest (line 1).
    pub structure_at_rest: bool,
    /// Door only: whether the forward update is deferred by the yaw test (line 2a).
    pub forward_deferred: bool,
    /// What the safety envelope did.
    pub envelope: EnvelopeState,
}

/// State of the reference generator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PushReference {
    phase: Phase,
    delta_m: f64,
    standoff_m: f64,
    p_s_hat_w: Vec3,
    yaw_s_hat_rad: f64,
    hover_p_c_w: Option<Vec3>,
    hover_yaw_rad: f64,
    speed: VelocityEstimator<2>,
    rest_speed: VelocityEstimator<2>,
    yaw_kept_lp: f64,
    /// The push budget's cap on the penetration \[m\] (infinite: none) and where the face was when
    /// it was set.
    cap_m: f64,
    cap_anchor_w: [f64; 2],
    /// How long the estimate has been over the budget with the structure at rest \[s\].
    over_budget_s: f64,
    /// The yaw-moment back-off acted on an earlier tick and has not yet handed back.
    moment_backed_off: bool,
}

impl PushReference {
    /// Starts in `Hover` with nothing held.
    pub const fn new() -> Self {
        Self {
            phase: Phase::Hover,
            delta_m: 0.0,
            standoff_m: 0.0,
            p_s_hat_w: [0.0; 3],
            yaw_s_hat_rad: 0.0,
            hover_p_c_w: None,
            hover_yaw_rad: 0.0,
            speed: VelocityEstimator::new(),
            rest_speed: VelocityEstimator::new(),
            yaw_kept_lp: 1.0,
            cap_m: f64::INFINITY,
            cap_anchor_w: [0.0; 2],
            over_budget_s: 0.0,
            moment_backed_off: false,
        }
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// One tick.
    pub fn update(&mut self, p: &ReferenceParams, m: &ReferenceInput) -> ReferenceOutput {
        let offset = [m.p_WE[0] - m.p_WC[0], m.p_WE[1] - m.p_WC[1], m.p_WE[2] - m.p_WC[2]];
        let Some((p_s, yaw_s)) = m.surface else {
            if self.phase != Phase::Hover || self.hover_p_c_w.is_none() {
                self.phase = Phase::Hover;
                self.hover_p_c_w = Some(m.p_WC);
                self.hover_yaw_rad = m.yaw_rad;
                self.speed = VelocityEstimator::new();
                self.rest_speed = VelocityEstimator::new();
                self.delta_m = 0.0;
                self.cap_m = f64::INFINITY;
            }
            let h = self.hover_p_c_w.unwrap_or(m.p_WC);
            return ReferenceOutput {
                phase: Phase::Hover,
                p_e_r_w: [h[0] + offset[0], h[1] + offset[1], h[2] + offset[2]],
                q_u_r_m: [h[0], h[1]],
                z_r_m: h[2],
                yaw_r_rad: self.hover_yaw_rad,
                structure_at_rest: true,
                ..ReferenceOutput::default()
            };
        };
        let (v, _) = self.speed.update(&p.speed_filter, &[p_s[0], p_s[1]]);
        let speed = norm2(&v);
        let (v_rest, _) = self.rest_speed.update(&p.rest_filter, &[p_s[0], p_s[1]]);
        let at_rest = norm2(&v_rest) <= p.v_rest_m_s;
        let normal = |yaw: f64| {
            let (s, c) = libm::sincos(yaw);
            [c, s]
        };
        let n_now = normal(yaw_s);
        // Signed distance from the end-effector to the surface along the inward normal.
        let gap = (p_s[0] - m.p_WE[0]) * n_now[0] + (p_s[1] - m.p_WE[1]) * n_now[1];
        if self.phase == Phase::Hover {
            self.phase = Phase::Approach;
            self.standoff_m = gap.max(0.0);
            self.hover_p_c_w = None;
        }
        let mut deferred = false;
        let mut envelope = EnvelopeState::Free;
        let p_e_r_xy;
        match self.phase {
            Phase::Approach => {
                self.p_s_hat_w = p_s;
                self.yaw_s_hat_rad = yaw_s;
                self.standoff_m = (self.standoff_m - p.approach_speed_m_s * p.period_s).max(0.0);
                p_e_r_xy =
                    [p_s[0] - self.standoff_m * n_now[0], p_s[1] - self.standoff_m * n_now[1]];
                if gap <= p.contact_tolerance_m {
                    self.phase = Phase::Push;
                    self.delta_m = 0.0;
                    self.moment_backed_off = false;
                    self.cap_m = f64::INFINITY;
                }
            }
            _ => {
                let e = &p.envelope;
                let heading_err = wrap_angle(m.yaw_rad - yaw_s).abs();
                let kept = if m.yaw_torque_kept.is_finite() { m.yaw_torque_kept } else { 0.0 };
                self.yaw_kept_lp +=
                    p.period_s / (e.yaw_authority_tau_s + p.period_s) * (kept - self.yaw_kept_lp);
                // Heading-driven back-off only while the structure is at rest (the pad pinned by
                // friction: the push is a negative yaw spring); while it moves (a door turning its
                // face) a heading error is the lag of the yaw reference and lines 5-6 already
                // reduce the penetration.
                // A non-finite estimate counts as over the budget (back off: the safe side).
                let f_hat =
                    if m.push_force_hat_n.is_nan() { f64::INFINITY } else { m.push_force_hat_n };
                // The push's yaw moment about the CoM (docs/HEADING.md): the face's force at the
                // pad, a lever `L` ahead of the CoM, turns a heading error further.
                let yaw_moment_n_m = push_yaw_moment_n_m(
                    libm::hypot(offset[0], offset[1]),
                    f_hat.max(0.0),
                    heading_err,
                );
                let moment_over = e.enabled && yaw_moment_n_m > e.yaw_moment_backoff_n_m;
                let other_backoff = e.enabled
                    && (m.tilt_rad > e.tilt_backoff_rad
                        || (at_rest
                            && (heading_err > e.heading_backoff_rad
                                || self.yaw_kept_lp < e.yaw_authority_min)));
                let backoff = moment_over || other_backoff;
                let hold = e.enabled
                    && (heading_err > e.heading_hold_rad
                        || m.tilt_demand_rad > e.tilt_hold_rad
                        || (at_rest && f_hat > e.push_hold_n)
                        || self.cap_m.is_finite());
                // The demand is cut by the tilt limit: more penetration would only wind the
                // horizontal DOB's integration further past what can be delivered, so the
                // reference goes to the pad (the push force holds where it is).
                let hold_force = e.enabled && e.hold_force_at_tilt_limit && m.tilt_limited;
                if at_rest {
                    self.p_s_hat_w = p_s;
                    self.yaw_s_hat_rad = yaw_s;
                    deferred = p.structure == StructureKind::Door
                        && wrap_angle(m.yaw_rad - yaw_s).abs() > p.yaw_tol_rad;
                    if (hold || backoff) && !deferred {
                        envelope = EnvelopeState::Hold;
                    } else if !deferred {
                        let r_fwd = match p.structure {
                            StructureKind::Cart => p.r_fwd_m_s,
                            StructureKind::Door => p.r_fwd_door_m_s,
                        };
                        self.delta_m = (self.delta_m + r_fwd * p.period_s).min(p.delta_max_m);
                    }
                } else {
                    if p.follow_surface_while_moving {
                        self.p_s_hat_w = p_s;
                        self.yaw_s_hat_rad = yaw_s;
                    }
                    if self.delta_m > 0.0 {
                        self.delta_m = (self.delta_m - p.r_back_m_s * p.period_s).max(0.0);
                    }
                    self.delta_m = self.delta_m.min(p.kappa_m2_s / speed);
                }
                if hold_force && !backoff {
                    envelope = EnvelopeState::Hold;
                    self.delta_m = self.delta_m.min(-gap);
                }
                // Measured penetration of the pad beyond the surface point, along the normal.
                let pen = -gap;
                if backoff {
                    envelope = EnvelopeState::BackOff;
                    // The yaw-moment back-off alone may go deeper: the horizontal DOB holds the push
                    // as a disturbance and unwinds it at the rate of the PD's pull, which the
                    // reference's distance sets; it hands the reference back once the moment is in.
                    let depth_m = if other_backoff {
                        e.backoff_max_m
                    } else {
                        e.yaw_moment_backoff_max_m.max(e.backoff_max_m)
                    };
                    self.delta_m = (self.delta_m.min(pen) - e.r_backoff_m_s * p.period_s)
                        .max(-depth_m)
                        .min(self.delta_m);
                } else if self.moment_backed_off {
                    // The yaw moment is back inside its budget: the force it shed stays shed, but
                    // the reference returns at once to the pad (or to the face if the pad left
                    // it), so the contact is kept; the forward update rebuilds the push once the
                    // heading is back within heading_hold.
                    self.delta_m = self.delta_m.max(pen.max(0.0));
                } else if pen < 0.0 && self.delta_m < 0.0 {
                    // A back-off has ended with the reference in front of a face the pad has
                    // left: the reference returns to the face at the back-off rate, so contact is
                    // found again (the hold tests and Algorithm 1 then decide whether to push)
                    // rather than lost for good while a door's yaw test defers the forward update.
                    self.delta_m = (self.delta_m + e.r_backoff_m_s * p.period_s).min(0.0);
                }
                self.moment_backed_off = moment_over;
                // The push budget (E2): at rest and over the budget, cap the penetration at the pad
                // and lower the cap at r_backoff; between the hold threshold and the budget the cap
                // stays; below the hold threshold it rises again at r_fwd until it no longer cuts.
                // Algorithm 1's delta is left as it was: once the face has moved `push_release_m`
                // (the structure gave way) the cap goes and the push continues as the paper's.
                let moved =
                    libm::hypot(p_s[0] - self.cap_anchor_w[0], p_s[1] - self.cap_anchor_w[1]);
                if self.cap_m.is_finite() && moved > e.push_release_m {
                    self.cap_m = f64::INFINITY;
                }
                self.over_budget_s = if e.enabled && at_rest && f_hat > e.push_budget_n {
                    self.over_budget_s + p.period_s
                } else {
                    0.0
                };
                if self.over_budget_s > e.push_budget_dwell_s {
                    if !self.cap_m.is_finite() {
                        self.cap_m = self.delta_m.min(-gap);
                        self.cap_anchor_w = [p_s[0], p_s[1]];
                    }
                    self.cap_m = (self.cap_m - e.r_backoff_m_s * p.period_s).max(-e.backoff_max_m);
                    envelope = EnvelopeState::BackOff;
                } else if self.cap_m.is_finite() {
                    if f_hat < e.push_hold_n {
                        let r_fwd = match p.structure {
                            StructureKind::Cart => p.r_fwd_m_s,
                            StructureKind::Door => p.r_fwd_door_m_s,
                        };
                        self.cap_m += r_fwd * p.period_s;
                    }
                    if self.cap_m >= self.delta_m {
                        self.cap_m = f64::INFINITY;
                    } else if envelope == EnvelopeState::Free {
                        envelope = EnvelopeState::Hold;
                    }
                }
                let pen_r = self.delta_m.min(self.cap_m);
                let n = normal(self.yaw_s_hat_rad);
                p_e_r_xy = [self.p_s_hat_w[0] + pen_r * n[0], self.p_s_hat_w[1] + pen_r * n[1]];
            }
        }
        let p_e_r = [p_e_r_xy[0], p_e_r_xy[1], p_s[2]];
        let offset = if p.offset_at_yaw_reference {
            let (s, c) = libm::sincos(wrap_angle(yaw_s - m.yaw_rad));
            [c * offset[0] - s * offset[1], s * offset[0] + c * offset[1], offset[2]]
        } else {
            offset
        };
        ReferenceOutput {
            phase: self.phase,
            delta_m: if self.phase == Phase::Push { self.delta_m.min(self.cap_m) } else { 0.0 },
            p_e_r_w: p_e_r,
            q_u_r_m: [p_e_r[0] - offset[0], p_e_r[1] - offset[1]],
            z_r_m: p_s[2] - offset[2],
            yaw_r_rad: wrap_angle(yaw_s),
            structure_velocity_m_s: v,
            structure_speed_m_s: speed,
            structure_at_rest: at_rest,
            forward_deferred: deferred,
            envelope,
        }
    }
}
