//! The composed controller (docs/CONTROLLER.md, "Controller variants"): two loops with their own periods.
//!
//! - [`Controller::position_tick`] (period `position_period_s`): CoM velocity estimate, reference
//!   generator (approach + Algorithm 1), horizontal outer loop (`Phi_0`) and DOB (8) -> roll/pitch
//!   references with the tilt limit; altitude outer loop (`T_0`) and the altitude channel of (22) ->
//!   collective thrust `T`, kept in `[T_min, T_max]` within `(0, 2 T_bar]`. The altitude channel's
//!   command filter is fed the collective thrust the allocation achieved (its mean over the attitude
//!   ticks of the last period, which the air-mode may shift from `T`), as the attitude channels are
//!   fed the achieved torque.
//! - [`Controller::attitude_tick`] (period `attitude_period_s`): P-PID -> `tau_0`, attitude channels of
//!   (22) -> `tau`, quad-X allocation of `(T, tau)` to rotor thrusts.
//!
//! Inputs are measurements only (motion capture, gyro, encoders). Non-finite input is caught at the
//! boundary: the tick returns its previous (finite) command with `nonfinite_input` set and leaves its
//! state untouched; huge finite positions and rates are clamped (`input_clamped`). Nothing allocates.

#![allow(non_snake_case)] // frame-annotated names (docs/ARCHITECTURE.md, "Conventions in code")

use crate::allocation::Allocation;
use crate::arm::{joint_reference, yaw_reference};
use crate::attitude::{AttitudeLoop, torque_from_angular_acceleration};
use crate::config::{ControllerParams, Variant};
use crate::dob_fully_actuated::{
    AltitudeDob, AttitudeDob, ChannelCorrection, NominalAttitudeModel,
};
use crate::dob_horizontal::{HorizontalDob, nominal_acceleration, push_moment_cap, tilt_reference};
use crate::math::{EulerTrig, Quat, Vec3, all_finite, clamp_abs, norm2, psi_times_sc, wrap_angle};
use crate::nominal_dynamics::{DelayLine, RotorLag};
use crate::planar_reference::{PlanarCommand, PlanarReference, PlanarTask};
use crate::position::{
    CascadedPid, MIN_THRUST_PROJECTION, altitude_pd, horizontal_pd_acceleration,
    phi_from_acceleration_sc, thrust_for_vertical_acceleration,
};
use crate::push_reference::{EnvelopeState, Phase, PushReference, ReferenceInput, ReferenceOutput};
use crate::velocity_estimator::VelocityEstimator;

/// The structure's contact surface, from motion capture of the structure.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceMeasurement {
    /// Target contact point on the structure's face \[m\] in W.
    pub p_WS: Vec3,
    /// Yaw of the face's inward normal \[rad\]: the direction to push and the yaw the vehicle must take.
    pub yaw_s_rad: f64,
}

/// What the position loop sees on one tick.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionMeasurement {
    /// Measurement time \[s\] (for logs; the loop uses its fixed period).
    pub t_s: f64,
    /// Whole-system CoM \[m\] in W (motion capture + encoders through the nominal kinematics).
    pub p_WC: Vec3,
    /// End-effector pad centre \[m\] in W.
    pub p_WE: Vec3,
    /// Euler angles `[roll, pitch, yaw]` \[rad\] from motion capture.
    pub euler_rad: Vec3,
    /// The contact surface, if a structure is tracked.
    pub surface: Option<SurfaceMeasurement>,
}

/// What the attitude loop sees on one tick.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeMeasurement {
    /// Euler angles `[roll, pitch, yaw]` \[rad\] from the attitude estimate.
    pub euler_rad: Vec3,
    /// Gyro body rates [rad/s] in B.
    pub omega_B_rad_s: Vec3,
    /// Joint encoder angles \[rad\] (logged; the arm references do not need them).
    pub joint_rad: [f64; 2],
}

/// Internals of the position loop, for logs.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionInternals {
    /// Reference-generator phase.
    pub phase: Phase,
    /// Penetration `delta` \[m\].
    pub delta_m: f64,
    /// End-effector reference `p_e,r` \[m\] in W.
    pub p_WE_ref: Vec3,
    /// Horizontal CoM reference `q_u,r` \[m\].
    pub q_u_r_m: [f64; 2],
    /// CoM altitude reference \[m\].
    pub z_r_m: f64,
    /// Estimated CoM velocity [m/s] in W.
    pub v_c_W_m_s: Vec3,
    /// Outer-loop `Phi_0`.
    pub phi_0: [f64; 2],
    /// `Phi_r` before the tilt limit.
    pub phi_r: [f64; 2],
    /// `Phi` actually commanded (after the tilt limit).
    pub phi_applied: [f64; 2],
    /// Horizontal DOB `u_u` [m/s^2] (0 when the variant has no horizontal DOB).
    pub u_u_m_s2: [f64; 2],
    /// Estimated horizontal disturbance acceleration `-u_u` [m/s^2] in W.
    pub d_u_hat_m_s2: [f64; 2],
    /// `Pi_u` outside its linear range, per channel.
    pub u_u_saturated: [bool; 2],
    /// The tilt limit shaped the attitude reference.
    pub tilt_limited: bool,
    /// Nominal thrust `T_0` \[N\].
    pub thrust_0_n: f64,
    /// Altitude DOB `u_f,1` (Lambda-scaled) (0 without it).
    pub u_z_sqrt_kg_m_s2: f64,
    /// Estimated vertical disturbance acceleration `-u_f,1 / Lambda_1` [m/s^2].
    pub d_z_hat_m_s2: f64,
    /// `Pi_f,1` outside its linear range.
    pub u_z_saturated: bool,
    /// The thrust was clamped to its range.
    pub thrust_limited: bool,
    /// Estimated horizontal structure speed [m/s].
    pub structure_speed_m_s: f64,
    /// Estimated horizontal structure velocity [m/s].
    pub structure_velocity_m_s: [f64; 2],
    /// Door: forward update deferred by the yaw test.
    pub forward_deferred: bool,
    /// Algorithm 1's line 1: the structure is at rest (forward update) rather than moving
    /// (backward update).
    pub structure_at_rest: bool,
    /// What the push's safety envelope did.
    pub envelope: EnvelopeState,
    /// `pid` variant: velocity-loop integrals [m/s^2].
    pub pid_integral_m_s2: Vec3,
    /// A measurement was not finite: the previous command was held.
    pub nonfinite_input: bool,
    /// A measurement was clamped to its guard.
    pub input_clamped: bool,
}

/// Output of the position loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionOutput {
    /// Attitude reference `[roll, pitch, yaw]` \[rad\].
    pub attitude_ref_rad: Vec3,
    /// Collective thrust `T` \[N\].
    pub thrust_n: f64,
    /// Arm joint references `[-roll, -pitch]` \[rad\] (from the measured attitude).
    pub joint_ref_rad: [f64; 2],
    /// Internals.
    pub internals: PositionInternals,
}

/// Internals of the attitude loop, for logs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeInternals {
    /// Rate setpoint [rad/s] in B.
    pub omega_sp_B_rad_s: Vec3,
    /// Commanded body angular acceleration [rad/s^2].
    pub alpha_B_rad_s2: Vec3,
    /// Nominal torque `tau_0` [N m].
    pub tau_0_B_n_m: Vec3,
    /// Attitude DOB `u_f` (roll, pitch, yaw channels; Lambda-scaled) (0 without it).
    pub u_f_sqrt_kg_m_rad_s2: Vec3,
    /// Estimated Euler-acceleration disturbance `-u_f / Lambda` [rad/s^2].
    pub d_f_hat_rad_s2: Vec3,
    /// `Pi_f` outside its linear range, per channel.
    pub u_f_saturated: [bool; 3],
    /// The allocation had to give.
    pub allocation_saturated: bool,
    /// Fraction of the roll/pitch torque kept.
    pub roll_pitch_scale: f64,
    /// Fraction of the yaw torque kept.
    pub yaw_scale: f64,
    /// Collective thrust `T` the rotors produce \[N\].
    pub achieved_thrust_n: f64,
    /// Body torque `[tau_x, tau_y, tau_z]` the rotors produce, in B [N m].
    pub achieved_torque_B_n_m: Vec3,
    /// A measurement was not finite: the previous command was held.
    pub nonfinite_input: bool,
    /// A measurement was clamped to its guard.
    pub input_clamped: bool,
}

/// Output of the attitude loop.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeOutput {
    /// Rotor thrusts \[N\], within their limits.
    pub rotor_thrust_n: [f64; 4],
    /// Arm joint references `[-roll, -pitch]` \[rad\].
    pub joint_ref_rad: [f64; 2],
    /// Body torque commanded to the allocation [N m].
    pub tau_B_n_m: Vec3,
    /// Internals.
    pub internals: AttitudeInternals,
}

/// The controller: validated parameters plus the state of every block (`Copy`, no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    params: ControllerParams,
    vel: VelocityEstimator<3>,
    reference: PushReference,
    dob_u: HorizontalDob,
    dob_z: AltitudeDob,
    pid: CascadedPid,
    att: AttitudeLoop,
    dob_att: AttitudeDob,
    last_position: PositionOutput,
    last_attitude: AttitudeOutput,
    /// Quaternion of the last attitude reference.
    q_ref: Quat,
    /// Least `yaw_scale` of the attitude ticks since the last position tick.
    yaw_kept_since_tick: f64,
    /// The altitude DOB's command-filter step still to take: the thrust projection of the last
    /// position tick. It is taken at the next position tick with the collective thrust the
    /// allocation achieved over the period (as the attitude channels are fed the achieved torque).
    dob_z_pending_cc: Option<f64>,
    /// Sum of the achieved collective thrusts \[N\] of the attitude ticks since the last position tick.
    achieved_collective_sum_n: f64,
    /// Number of attitude ticks since the last position tick.
    achieved_collective_count: u32,
    /// Pushing a box to a goal pose ([`crate::planar_reference`]): the task, its state and the
    /// box's last measured pose `[x, y, yaw]`; `None`: the paper's Algorithm 1 alone.
    planar: Option<(PlanarTask, PlanarReference)>,
    structure_pose: Option<[f64; 3]>,
    /// An end-effector reference `(p_e_r in W, yaw_r)` set from outside
    /// ([`Controller::set_end_effector_target`]) in place of the reference generator.
    external_target: Option<(Vec3, f64)>,
    /// The rotors' nominal lag of the torque fed to the attitude DOB (roll, pitch, yaw).
    torque_lag: [RotorLag; 3],
    /// The rotors' nominal lag of the collective thrust fed to the altitude DOB.
    collective_lag: RotorLag,
    /// The horizontal DOB's command input, delayed to the position's instant.
    delay_u: DelayLine<2>,
    /// The altitude DOB's command input (thrust, thrust projection), delayed likewise.
    delay_z: DelayLine<2>,
}

impl Controller {
    /// A controller at rest: level attitude reference, hover thrust, until the first position tick.
    pub fn new(params: ControllerParams) -> Self {
        let mut c = Self {
            params,
            vel: VelocityEstimator::new(),
            reference: PushReference::new(),
            dob_u: HorizontalDob::new(),
            dob_z: AltitudeDob::new(),
            pid: CascadedPid::new(),
            att: AttitudeLoop::new(),
            dob_att: AttitudeDob::new(),
            last_position: PositionOutput::default(),
            last_attitude: AttitudeOutput::default(),
            q_ref: [1.0, 0.0, 0.0, 0.0],
            yaw_kept_since_tick: 1.0,
            dob_z_pending_cc: None,
            achieved_collective_sum_n: 0.0,
            achieved_collective_count: 0,
            planar: None,
            structure_pose: None,
            external_target: None,
            torque_lag: [RotorLag::new(); 3],
            collective_lag: RotorLag::new(),
            delay_u: DelayLine::new(),
            delay_z: DelayLine::new(),
        };
        c.reset();
        c
    }

    /// Forgets all state (filters re-initialize at the next measurements).
    pub fn reset(&mut self) {
        let params = self.params;
        self.vel = VelocityEstimator::new();
        self.reference = PushReference::new();
        self.dob_u = HorizontalDob::new();
        self.dob_z = AltitudeDob::new();
        self.pid = CascadedPid::new();
        self.att = AttitudeLoop::new();
        self.dob_att = AttitudeDob::new();
        self.q_ref = [1.0, 0.0, 0.0, 0.0];
        self.yaw_kept_since_tick = 1.0;
        self.dob_z_pending_cc = None;
        self.achieved_collective_sum_n = 0.0;
        self.achieved_collective_count = 0;
        if let Some((_, r)) = &mut self.planar {
            *r = PlanarReference::new();
        }
        self.structure_pose = None;
        self.torque_lag = [RotorLag::new(); 3];
        self.collective_lag = RotorLag::new();
        self.delay_u = DelayLine::new();
        self.delay_z = DelayLine::new();
        self.last_position =
            PositionOutput { thrust_n: params.hover_thrust_n, ..PositionOutput::default() };
        let alloc = params.mixer.allocate(params.hover_thrust_n, &[0.0; 3]);
        self.last_attitude = AttitudeOutput {
            rotor_thrust_n: alloc.rotor_thrust_n,
            internals: AttitudeInternals {
                achieved_thrust_n: alloc.achieved[0],
                achieved_torque_B_n_m: [alloc.achieved[1], alloc.achieved[2], alloc.achieved[3]],
                roll_pitch_scale: 1.0,
                yaw_scale: 1.0,
                ..AttitudeInternals::default()
            },
            ..AttitudeOutput::default()
        };
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The last position-loop output (held between ticks).
    pub fn last_position_output(&self) -> &PositionOutput {
        &self.last_position
    }

    /// The last attitude-loop output (held between ticks).
    pub fn last_attitude_output(&self) -> &AttitudeOutput {
        &self.last_attitude
    }

    /// Pushes a box to a goal pose (`None`: the paper's Algorithm 1 on the measured surface):
    /// the side and contact point come from [`crate::planar_reference`], fed the box's pose by
    /// [`Self::set_structure_pose`].
    pub fn set_planar_task(&mut self, task: Option<PlanarTask>) {
        self.planar = task.map(|t| (t, PlanarReference::new()));
    }

    /// The planar task's state, if any.
    pub fn planar_state(&self) -> Option<&PlanarReference> {
        self.planar.as_ref().map(|(_, r)| r)
    }

    /// The structure's measured pose `[x, y, yaw]` \[m, rad\] for the next position tick (read
    /// only with a planar task).
    pub fn set_structure_pose(&mut self, pose: [f64; 3]) {
        self.structure_pose = Some(pose);
    }

    /// Replaces the reference generator (approach and Algorithm 1) by an end-effector reference
    /// set from outside: `Some((p_e_r, yaw_r))` \[m in W, rad\] from the next position tick on, the
    /// CoM reference being `p_e_r` less the measured pad-to-CoM offset as for a planar task's
    /// move; the position loop, the observers, the attitude loop and the allocation run as
    /// always. `None` gives the reference back to Algorithm 1, which starts again from its
    /// approach. A non-finite target is refused (returns `false`, nothing changes).
    pub fn set_end_effector_target(&mut self, target: Option<(Vec3, f64)>) -> bool {
        if let Some((p, yaw)) = target
            && !(all_finite(&p) && yaw.is_finite())
        {
            return false;
        }
        self.external_target = target;
        true
    }

    /// One position-loop tick (call every `position_period_s`).
    pub fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput {
        let surface_ok = m.surface.is_none_or(|s| all_finite(&s.p_WS) && s.yaw_s_rad.is_finite());
        if !(all_finite(&m.p_WC) && all_finite(&m.p_WE) && all_finite(&m.euler_rad) && surface_ok) {
            let mut out = self.last_position;
            out.internals.nonfinite_input = true;
            return out;
        }
        let p = &self.params;
        let lim = p.config.limits.max_position_m;
        let (mut p_c, mut p_e) = (m.p_WC, m.p_WE);
        let mut clamped = clamp_abs(&mut p_c, lim) | clamp_abs(&mut p_e, lim);
        let surface = m.surface.map(|s| {
            let mut ps = s.p_WS;
            clamped |= clamp_abs(&mut ps, lim);
            (ps, s.yaw_s_rad)
        });
        let e =
            [wrap_angle(m.euler_rad[0]), wrap_angle(m.euler_rad[1]), wrap_angle(m.euler_rad[2])];
        let yaw = e[2];
        let trig = EulerTrig::new(&e);
        let (s_yaw, c_yaw) = (trig.s[2], trig.c[2]);
        let h = p.config.position_period_s;
        // A planar task replaces the measured surface by its side and contact point, or moves the
        // end-effector away from the box (then Algorithm 1 restarts at the next approach).
        let mut planar_move = None;
        let surface = match (&mut self.planar, self.structure_pose, surface) {
            (Some((task, pr)), Some(pose), Some(_)) => match pr.update(task, &pose, &p_e, yaw, h) {
                PlanarCommand::Push { p_s, yaw_s } => Some((p_s, yaw_s)),
                PlanarCommand::Move { p_e_r, yaw_r } => {
                    planar_move = Some((p_e_r, yaw_r));
                    None
                }
            },
            (_, _, s) => s,
        };
        if let Some((p_e_r, yaw_r)) = self.external_target {
            planar_move = Some((p_e_r, yaw_r));
        }

        let (v, a) = self.vel.update(&p.velocity_filter, &p_c);
        // The envelope's inputs: the measured tilt, the last tick's tilt demand (before the tilt
        // limit) and the least yaw torque the allocation kept since then.
        let tilt = libm::acos((trig.c[0] * trig.c[1]).clamp(-1.0, 1.0));
        let demand = libm::asin(norm2(&self.last_position.internals.phi_r).min(1.0));
        let yaw_kept = self.yaw_kept_since_tick;
        self.yaw_kept_since_tick = 1.0;
        // The push budget's force estimate along the face's inward normal (push_reference): the
        // larger of the horizontal DOB's last estimate and the last applied horizontal command
        // (the command alone without a horizontal DOB).
        // The sine and cosine of the surface's yaw, for the push budget and the push-moment cap.
        let yaw_s_sc = surface.map(|(_, yaw_s)| libm::sincos(yaw_s));
        let push_force_hat_n = yaw_s_sc.map_or(0.0, |(s, c)| {
            let li = &self.last_position.internals;
            let cmd = psi_times_sc(s_yaw, c_yaw, &li.phi_applied);
            let f_cmd = p.nominal.mass_kg * p.dob_u.g_bar_m_s2 * (cmd[0] * c + cmd[1] * s);
            if p.variant.has_horizontal_dob() {
                let f_dob = p.nominal.mass_kg * (li.u_u_m_s2[0] * c + li.u_u_m_s2[1] * s);
                f_dob.max(f_cmd)
            } else {
                f_cmd
            }
        });
        let r: ReferenceOutput = if let Some((p_e_r, yaw_r)) = planar_move {
            self.reference = PushReference::new();
            crate::planar_reference::move_output(&p_e_r, yaw_r, &p_e, &p_c, yaw, &p.reference)
        } else {
            self.reference.update(
                &p.reference,
                &ReferenceInput {
                    surface,
                    p_WE: p_e,
                    p_WC: p_c,
                    yaw_rad: yaw,
                    tilt_rad: tilt,
                    tilt_demand_rad: if demand.is_finite() { demand } else { 0.0 },
                    yaw_torque_kept: yaw_kept,
                    tilt_limited: self.last_position.internals.tilt_limited,
                    push_force_hat_n,
                },
            )
        };
        let g_bar = p.dob_u.g_bar_m_s2;
        let cc = (trig.c[0] * trig.c[1]).max(MIN_THRUST_PROJECTION);

        let mut it = PositionInternals {
            phase: r.phase,
            delta_m: r.delta_m,
            p_WE_ref: r.p_e_r_w,
            q_u_r_m: r.q_u_r_m,
            z_r_m: r.z_r_m,
            v_c_W_m_s: v,
            structure_speed_m_s: r.structure_speed_m_s,
            structure_velocity_m_s: r.structure_velocity_m_s,
            forward_deferred: r.forward_deferred,
            structure_at_rest: r.structure_at_rest,
            envelope: r.envelope,
            input_clamped: clamped,
            ..PositionInternals::default()
        };

        // Outer loops: Phi_0 and T_0.
        let (phi_0, t_0) = if p.variant == Variant::Pid {
            let acc =
                self.pid.update(&p.config.pid, h, [r.q_u_r_m[0], r.q_u_r_m[1], r.z_r_m], p_c, v, a);
            it.pid_integral_m_s2 = self.pid.integral_m_s2();
            (
                phi_from_acceleration_sc(g_bar, [acc[0], acc[1]], s_yaw, c_yaw),
                thrust_for_vertical_acceleration(p.nominal.mass_kg, acc[2], cc),
            )
        } else {
            let acc = horizontal_pd_acceleration(
                &p.config.horizontal,
                r.q_u_r_m,
                [p_c[0], p_c[1]],
                [v[0], v[1]],
            );
            let phi_0 = phi_from_acceleration_sc(g_bar, acc, s_yaw, c_yaw);
            (phi_0, altitude_pd(&p.config.altitude, p.nominal.mass_kg, r.z_r_m, p_c[2], v[2], cc))
        };
        it.phi_0 = phi_0;
        it.thrust_0_n = t_0;

        // Horizontal DOB (8).
        let phi_r = if p.variant.has_horizontal_dob() {
            let q_u = [p_c[0], p_c[1]];
            let c = if p.horizontal_measured_tilt {
                // The measured tilt's nominal acceleration at the position's instant.
                let phi_meas = [trig.c[0] * trig.s[1], trig.s[0]];
                let a = nominal_acceleration(&p.dob_u, phi_meas, s_yaw, c_yaw);
                let a = self.delay_u.push(a, p.position_delay_periods);
                self.dob_u.update_measured(&p.dob_u, q_u, a, phi_0, s_yaw, c_yaw)
            } else {
                self.dob_u.update(&p.dob_u, q_u, phi_0, s_yaw, c_yaw)
            };
            it.u_u_m_s2 = c.u_u_m_s2;
            it.d_u_hat_m_s2 = [-c.u_u_m_s2[0], -c.u_u_m_s2[1]];
            it.u_u_saturated = c.saturated;
            match (surface, yaw_s_sc) {
                (Some((_, yaw_s)), Some((s_n, c_n)))
                    if r.phase == Phase::Push && p.push_moment_limit_n_m.is_finite() =>
                {
                    let a_w = nominal_acceleration(&p.dob_u, c.phi_r, s_yaw, c_yaw);
                    let lever_m = libm::hypot(p_e[0] - p_c[0], p_e[1] - p_c[1]);
                    let cut = push_moment_cap(
                        a_w,
                        [c_n, s_n],
                        p.nominal.mass_kg,
                        lever_m,
                        wrap_angle(yaw - yaw_s),
                        p.push_moment_limit_n_m,
                    );
                    let d = psi_times_sc(s_yaw, c_yaw, &cut);
                    let inv_g = 1.0 / g_bar;
                    [c.phi_r[0] - inv_g * d[0], c.phi_r[1] - inv_g * d[1]]
                }
                _ => c.phi_r,
            }
        } else {
            phi_0
        };
        it.phi_r = phi_r;

        let tr = tilt_reference(phi_r, p.sin_tilt_limit);
        it.tilt_limited = tr.limited;
        let (roll_r, pitch_r) = (tr.roll_rad, tr.pitch_rad);
        let phi_applied = tr.phi_applied;
        it.phi_applied = phi_applied;
        if p.variant.has_horizontal_dob() && !p.horizontal_measured_tilt {
            let a = nominal_acceleration(&p.dob_u, phi_applied, s_yaw, c_yaw);
            let a = self.delay_u.push(a, p.position_delay_periods);
            self.dob_u.commit_accel(&p.dob_u, a);
        }

        // Altitude channel of (22). First the command filter's step over the last period, fed the
        // collective thrust the allocation achieved then (its mean over the period's attitude ticks;
        // the commanded thrust if no attitude tick ran), then the new correction.
        let mut t = t_0;
        if p.variant.has_fully_actuated_dob() {
            if let Some(cc_prev) = self.dob_z_pending_cc {
                let applied = if self.achieved_collective_count > 0 {
                    self.achieved_collective_sum_n / f64::from(self.achieved_collective_count)
                } else {
                    self.last_position.thrust_n
                };
                let [applied, cc_prev] =
                    self.delay_z.push([applied, cc_prev], p.position_delay_periods);
                self.dob_z.commit(&p.dob_z, applied, cc_prev);
            }
            let (c, dt): (ChannelCorrection, f64) = self.dob_z.update(&p.dob_z, p_c[2], cc);
            it.u_z_sqrt_kg_m_s2 = c.u;
            it.d_z_hat_m_s2 = -c.u / p.dob_z.channel.lambda;
            it.u_z_saturated = c.saturated;
            t += dt;
        }
        let [t_min, t_max] = p.thrust_range_n;
        let t_cmd = if t.is_finite() { t.clamp(t_min, t_max) } else { p.hover_thrust_n };
        it.thrust_limited = t_cmd != t;
        if p.variant.has_fully_actuated_dob() {
            self.dob_z_pending_cc = Some(cc);
        }
        self.achieved_collective_sum_n = 0.0;
        self.achieved_collective_count = 0;

        let yaw_r = yaw_reference(r.yaw_r_rad);
        let (s_yr, c_yr) = libm::sincos(yaw_r);
        self.q_ref =
            EulerTrig { s: [tr.sin[0], tr.sin[1], s_yr], c: [tr.cos[0], tr.cos[1], c_yr] }.quat();
        let out = PositionOutput {
            attitude_ref_rad: [roll_r, pitch_r, yaw_r],
            thrust_n: t_cmd,
            joint_ref_rad: joint_reference(&e),
            internals: it,
        };
        self.last_position = out;
        out
    }

    /// Sets the attitude loop's reference directly, in place of a position tick: the next
    /// [`Controller::attitude_tick`] tracks attitude `q_ref` (`[w, x, y, z]`, `R_WB`) with collective
    /// thrust `thrust_n` (an inner loop driven from outside, as PX4's attitude controller is by
    /// offboard attitude setpoints). The quaternion is normalized and the thrust clamped to the
    /// thrust range; a non-finite or zero quaternion or a non-finite thrust is refused (returns
    /// `false`, nothing changes).
    pub fn set_attitude_target(&mut self, q_ref: Quat, thrust_n: f64) -> bool {
        let n = libm::sqrt(q_ref.iter().map(|x| x * x).sum::<f64>());
        if !(all_finite(&q_ref) && n > 1e-6 && n.is_finite() && thrust_n.is_finite()) {
            return false;
        }
        self.q_ref = q_ref.map(|x| x / n);
        let [t_min, t_max] = self.params.thrust_range_n;
        self.last_position.thrust_n = thrust_n.clamp(t_min, t_max);
        true
    }

    /// For a position loop flown without this controller's attitude loop (an autopilot's attitude
    /// controller tracks the attitude and thrust setpoints: a companion computer): what an attitude
    /// tick gives the altitude DOB, the collective thrust `thrust_n` \[N\] commanded over one
    /// attitude period through the nominal rotor lag. Call once per attitude period between
    /// position ticks, with the thrust last sent; without it the altitude DOB takes the commanded
    /// thrust as applied at once, and reads the rotors' lag as an altitude disturbance.
    pub fn note_collective_command(&mut self, thrust_n: f64) {
        let p = &self.params;
        let [t_min, t_max] = p.thrust_range_n;
        let t = if thrust_n.is_finite() { thrust_n.clamp(t_min, t_max) } else { p.hover_thrust_n };
        self.achieved_collective_sum_n += self.collective_lag.step(&p.rotor_lag, t);
        self.achieved_collective_count += 1;
    }

    /// One attitude-loop tick (call every `attitude_period_s`), tracking the latest position-loop
    /// attitude reference and thrust.
    pub fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput {
        if !(all_finite(&m.euler_rad) && all_finite(&m.omega_B_rad_s) && all_finite(&m.joint_rad)) {
            let mut out = self.last_attitude;
            out.internals.nonfinite_input = true;
            return out;
        }
        let p = &self.params;
        let e =
            [wrap_angle(m.euler_rad[0]), wrap_angle(m.euler_rad[1]), wrap_angle(m.euler_rad[2])];
        let mut w = m.omega_B_rad_s;
        let clamped = clamp_abs(&mut w, p.config.limits.max_body_rate_rad_s);
        let j = p.nominal.inertia_kg_m2;
        let h = p.config.attitude_period_s;
        let trig = EulerTrig::new(&e);
        let q = trig.quat();
        let q_r = self.q_ref;
        let lo = self.att.update(&p.config.attitude, h, &q, &q_r, &w);
        let tau_0 = torque_from_angular_acceleration(&j, &w, &lo.alpha_B_rad_s2);
        let mut it = AttitudeInternals {
            omega_sp_B_rad_s: lo.omega_sp_B_rad_s,
            alpha_B_rad_s2: lo.alpha_B_rad_s2,
            tau_0_B_n_m: tau_0,
            input_clamped: clamped,
            ..AttitudeInternals::default()
        };
        let mut tau = tau_0;
        let model = if p.variant.has_fully_actuated_dob() {
            let model = NominalAttitudeModel::from_trig(&j, &trig, &w);
            let c = self.dob_att.update(&p.dob_att, &e, &model);
            let inv_l = 1.0 / p.dob_att.channel.lambda;
            for i in 0..3 {
                it.u_f_sqrt_kg_m_rad_s2[i] = c.channels[i].u;
                it.d_f_hat_rad_s2[i] = -c.channels[i].u * inv_l;
                it.u_f_saturated[i] = c.channels[i].saturated;
                tau[i] += c.torque_correction_n_m[i];
            }
            Some(model)
        } else {
            None
        };
        let alloc: Allocation = p.mixer.allocate(self.last_position.thrust_n, &tau);
        if let Some(model) = model {
            // What the rotors deliver over the coming period through their nominal lag (the
            // command itself without it).
            let applied: Vec3 = core::array::from_fn(|i| {
                self.torque_lag[i].step(&p.rotor_lag, alloc.achieved[i + 1])
            });
            self.dob_att.commit(&p.dob_att, &model, &applied);
        }
        self.achieved_collective_sum_n += self.collective_lag.step(&p.rotor_lag, alloc.achieved[0]);
        self.achieved_collective_count += 1;
        it.allocation_saturated = alloc.saturated;
        it.roll_pitch_scale = alloc.roll_pitch_scale;
        it.yaw_scale = alloc.yaw_scale;
        self.yaw_kept_since_tick = self.yaw_kept_since_tick.min(alloc.yaw_scale);
        it.achieved_thrust_n = alloc.achieved[0];
        it.achieved_torque_B_n_m = [alloc.achieved[1], alloc.achieved[2], alloc.achieved[3]];
        let out = AttitudeOutput {
            rotor_thrust_n: alloc.rotor_thrust_n,
            joint_ref_rad: joint_reference(&e),
            tau_B_n_m: tau,
            internals: it,
        };
        self.last_attitude = out;
        out
    }
}
