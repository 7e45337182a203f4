//! The aerial-manipulator plant: floating-base multibody (uam-model) driven by rotors
//! ([`crate::rotor`]), joint servos ([`crate::servo`]) and external (contact) forces. It gives the
//! state derivative; [`crate::integrator`] integrates it (docs/MODEL.md, "Aerial manipulator":
//! `M(q) v_dot + h(q, v) = S^T tau + J_c^T F_c`).
//!
//! Tangent representation ([`VehicleTangent`]), used for both derivatives and increments:
//! `dq = [p_dot_W (3, world frame); rotation rate / rotation vector in B (3); joint rates (n)]`,
//! `dv` = generalized acceleration in the free-flyer convention of [`uam_model::VelocityVector`],
//! `d_rotor_speed_rad_s` = rotor accelerations. Retraction: `p += dp`, `R_WB <- R_WB exp(dtheta)`
//! (quaternion renormalized), joints, velocities and rotor speeds add.
// Frame-annotated names (p_WB, w_B, R_WB) follow the project's convention.
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, SMatrix, UnitQuaternion, Vector3};
use uam_model::{
    ConfigVector, Data, EndEffectorState, ExternalForce, GRAVITY_M_S2, MAX_JOINTS, MAX_NV,
    MAX_ROTORS, RobotParams, VelocityVector,
};

use crate::integrator::{LieState, Tangent, lincomb_array, so3_dexp_inv, so3_retract};
use crate::{rotor, servo};

/// What evolves: generalized position and velocity, rotor speeds. Fixed size, cheap to clone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Generalized position (free-flyer convention; quaternion x, y, z, w in `q[3..7]`).
    pub q: ConfigVector,
    /// Generalized velocity (base twist in B, then joint rates).
    pub v: VelocityVector,
    /// Rotor speeds [rad/s] (first `robot.rotors().len()` used).
    pub rotor_speed_rad_s: [f64; MAX_ROTORS],
}

impl VehicleState {
    /// The base attitude `R_WB`.
    #[inline]
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        uam_model::base_attitude(&self.q)
    }
    /// The base position `p_WB` \[m\].
    #[inline]
    pub fn position_W(&self) -> Vector3<f64> {
        Vector3::new(self.q[0], self.q[1], self.q[2])
    }
    /// True if every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        // `x * 0` is 0 for a finite `x` and NaN otherwise: one branch-free sum over every entry.
        let zero = |a: f64, x: &f64| a + x * 0.0;
        let sum = self.q.iter().fold(0.0, zero)
            + self.v.iter().fold(0.0, zero)
            + self.rotor_speed_rad_s.iter().fold(0.0, zero);
        sum == 0.0
    }
}

/// A derivative of (or an increment to) a [`VehicleState`]; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTangent {
    /// Configuration tangent `[p_dot_W; w_B; q_dot_joints]`.
    pub dq: VelocityVector,
    /// Generalized acceleration.
    pub dv: VelocityVector,
    /// Rotor accelerations [rad/s^2].
    pub d_rotor_speed_rad_s: [f64; MAX_ROTORS],
}

impl Tangent for VehicleTangent {
    #[inline]
    fn zero() -> Self {
        Self {
            dq: VelocityVector::zeros(),
            dv: VelocityVector::zeros(),
            d_rotor_speed_rad_s: [0.0; MAX_ROTORS],
        }
    }
    /// `self += a x`, entry by entry (`nalgebra`'s `axpy` would also multiply `self` by its
    /// `beta = 1`: the same bits, more work).
    #[inline]
    fn axpy(&mut self, a: f64, x: &Self) {
        for (s, x) in self.dq.iter_mut().zip(x.dq.iter()) {
            *s += a * x;
        }
        for (s, x) in self.dv.iter_mut().zip(x.dv.iter()) {
            *s += a * x;
        }
        Tangent::axpy(&mut self.d_rotor_speed_rad_s, a, &x.d_rotor_speed_rad_s);
    }
    /// `self = a x` written directly (no zeroing first: the same bits as `zero()` then
    /// `axpy`, but for the sign of zeros).
    #[inline]
    fn set_scaled(&mut self, a: f64, x: &Self) {
        self.set_combination([(a, x)]);
    }
    /// Each entry written once, the terms summed left to right (the trait's bits), for up to
    /// four terms (RK4's and the three-stage methods' stage sums).
    #[inline]
    fn set_lincomb(&mut self, terms: &[(f64, &Self)]) {
        crate::integrator::lincomb_up_to_four!(self, terms);
    }
}

impl VehicleTangent {
    /// `self = sum a_i x_i` over `M >= 1` terms, left to right, each entry written once.
    #[inline(always)]
    pub(crate) fn set_combination<const M: usize>(&mut self, t: [(f64, &Self); M]) {
        lincomb_array(&mut self.dq.data.0[0], t.map(|(a, x)| (a, &x.dq.data.0[0])));
        lincomb_array(&mut self.dv.data.0[0], t.map(|(a, x)| (a, &x.dv.data.0[0])));
        lincomb_array(&mut self.d_rotor_speed_rad_s, t.map(|(a, x)| (a, &x.d_rotor_speed_rad_s)));
    }
}

/// Whether every entry of `a` is finite, branch-free: `x * 0` is 0 for a finite `x` and NaN
/// otherwise, summed in four independent lanes (any order gives 0 exactly when all are finite).
#[inline]
fn all_finite(a: &VelocityVector) -> bool {
    let mut lanes = [0.0; 4];
    for (i, x) in a.iter().enumerate() {
        lanes[i % 4] += x * 0.0;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) == 0.0
}

impl LieState for VehicleState {
    type Tangent = VehicleTangent;
    #[inline]
    fn retract(&self, d: &VehicleTangent) -> Self {
        let mut s = *self;
        self.retract_into(d, &mut s);
        s
    }
    #[inline(always)]
    fn retract_into(&self, d: &VehicleTangent, s: &mut Self) {
        for k in 0..3 {
            s.q[k] = self.q[k] + d.dq[k];
        }
        let att = so3_retract(&self.attitude(), &Vector3::new(d.dq[3], d.dq[4], d.dq[5]));
        let c = att.coords; // (x, y, z, w)
        s.q[3] = c.x;
        s.q[4] = c.y;
        s.q[5] = c.z;
        s.q[6] = c.w;
        for j in 0..MAX_JOINTS {
            s.q[7 + j] = self.q[7 + j] + d.dq[6 + j];
        }
        s.v = self.v + d.dv;
        for k in 0..MAX_ROTORS {
            s.rotor_speed_rad_s[k] = self.rotor_speed_rad_s[k] + d.d_rotor_speed_rad_s[k];
        }
    }
    #[inline]
    fn dexp_inv(theta: &VehicleTangent, rate: &VehicleTangent) -> VehicleTangent {
        let mut r = *rate;
        Self::dexp_inv_in_place(theta, &mut r);
        r
    }
    #[inline]
    fn dexp_inv_in_place(theta: &VehicleTangent, r: &mut VehicleTangent) {
        let w = so3_dexp_inv(
            &Vector3::new(theta.dq[3], theta.dq[4], theta.dq[5]),
            &Vector3::new(r.dq[3], r.dq[4], r.dq[5]),
        );
        r.dq[3] = w.x;
        r.dq[4] = w.y;
        r.dq[5] = w.z;
    }
}

/// The plant's inputs, held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleInput {
    /// Thrust command per rotor \[N\] (clamped to the rotor limits by the rotor model).
    pub rotor_thrust_cmd_n: [f64; MAX_ROTORS],
    /// Servo position references \[rad\].
    pub joint_pos_ref_rad: [f64; MAX_JOINTS],
}

impl Default for VehicleInput {
    fn default() -> Self {
        Self { rotor_thrust_cmd_n: [0.0; MAX_ROTORS], joint_pos_ref_rad: [0.0; MAX_JOINTS] }
    }
}

/// Actuator efforts at a state (for logs): rotor thrusts and servo torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorEfforts {
    /// Rotor thrusts \[N\].
    pub rotor_thrust_n: [f64; MAX_ROTORS],
    /// Servo torques [N m].
    pub joint_torque_n_m: [f64; MAX_JOINTS],
}

/// Why a derivative could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PlantError {
    /// The state or an input is not finite, or the mass matrix is not positive definite.
    #[error(
        "non-finite vehicle state or input (the multibody mass matrix could not be factorized)"
    )]
    NonFinite,
    /// An external force names a body the robot does not have.
    #[error("external force on link {link}, but the robot has {n_bodies} bodies (0..{n_bodies})")]
    LinkOutOfRange {
        /// The body index the force named.
        link: usize,
        /// The robot's number of bodies.
        n_bodies: usize,
    },
}

impl From<uam_model::DynamicsError> for PlantError {
    fn from(e: uam_model::DynamicsError) -> Self {
        match e {
            uam_model::DynamicsError::NotPositiveDefinite => Self::NonFinite,
            uam_model::DynamicsError::LinkOutOfRange { link, n_bodies } => {
                Self::LinkOutOfRange { link, n_bodies }
            }
        }
    }
}

/// Why a hover state could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HoverError {
    /// The robot has no rotors, or they cannot produce the needed wrench.
    #[error("the rotors cannot balance gravity: {0}")]
    Rotors(String),
    /// A servo cannot hold its joint against gravity.
    #[error("servo {0} cannot hold its joint against gravity")]
    Servo(usize),
}

/// The plant: read-only robot parameters plus the multibody workspace.
///
/// The workspace remembers the configuration its link poses were computed at, so that the
/// kinematics of one state are computed once however many queries (contact, dynamics, logs) follow.
#[derive(Debug, Clone)]
pub struct VehiclePlant {
    robot: RobotParams,
    data: Data,
    /// The configuration `data`'s link poses (forward kinematics) hold, if any.
    kinematics_q: Option<ConfigVector>,
    /// The rotor thrust commands the speeds `rotor_cmd_speed_rad_s` were computed for, if any
    /// (an input is held over a step: its commanded speeds serve every stage).
    rotor_cmd_n: Option<[f64; MAX_ROTORS]>,
    /// The speeds of the commanded (clamped) thrusts `rotor_cmd_n`
    /// ([`rotor::speed_for_thrust_rad_s`]).
    rotor_cmd_speed_rad_s: [f64; MAX_ROTORS],
    gravity_m_s2: f64,
}

impl VehiclePlant {
    /// A plant for a robot under standard gravity.
    pub fn new(robot: RobotParams) -> Self {
        Self {
            robot,
            data: Data::new(),
            kinematics_q: None,
            rotor_cmd_n: None,
            rotor_cmd_speed_rad_s: [0.0; MAX_ROTORS],
            gravity_m_s2: GRAVITY_M_S2,
        }
    }
    /// The same plant under gravity `g_m_s2` along -z of W (0 for conservation checks).
    pub fn with_gravity(mut self, g_m_s2: f64) -> Self {
        self.gravity_m_s2 = g_m_s2;
        self
    }
    /// Forward kinematics at `q` into the workspace, without comparing `q` with the configuration
    /// it holds: for a state just made (an integrator's stage or step end), whose configuration
    /// is new, one pass that the contact, the dynamics and the mode then share.
    #[inline]
    pub(crate) fn refresh_kinematics(&mut self, q: &ConfigVector) {
        uam_model::forward_kinematics(&self.robot, &mut self.data, q);
        self.kinematics_q = Some(*q);
    }
    /// Forward kinematics at `q` into the workspace, unless it already holds them (same bits).
    #[inline]
    pub(crate) fn ensure_kinematics(&mut self, q: &ConfigVector) {
        let same =
            |k: &ConfigVector| k.iter().zip(q.iter()).all(|(a, b)| a.to_bits() == b.to_bits());
        if !self.kinematics_q.as_ref().is_some_and(same) {
            uam_model::forward_kinematics(&self.robot, &mut self.data, q);
            self.kinematics_q = Some(*q);
        }
    }
    /// Link poses and twists at a state into the workspace.
    #[inline]
    fn ensure_kinematics_and_velocity(&mut self, s: &VehicleState) {
        self.ensure_kinematics(&s.q);
        uam_model::forward_velocity(&self.robot, &mut self.data, &s.v);
    }
    /// The robot.
    #[inline]
    pub fn robot(&self) -> &RobotParams {
        &self.robot
    }
    /// Gravity [m/s^2].
    pub fn gravity_m_s2(&self) -> f64 {
        self.gravity_m_s2
    }

    /// Actuator efforts at a state under an input.
    #[inline]
    pub fn efforts(&self, s: &VehicleState, u: &VehicleInput) -> ActuatorEfforts {
        let mut e = ActuatorEfforts {
            rotor_thrust_n: [0.0; MAX_ROTORS],
            joint_torque_n_m: [0.0; MAX_JOINTS],
        };
        for (k, r) in self.robot.rotors().iter().enumerate() {
            e.rotor_thrust_n[k] = rotor::thrust_n(r, s.rotor_speed_rad_s[k]);
        }
        for (j, sv) in self.robot.servos().iter().enumerate() {
            e.joint_torque_n_m[j] =
                servo::servo_torque_n_m(sv, u.joint_pos_ref_rad[j], s.q[7 + j], s.v[6 + j]);
        }
        e
    }

    /// The state derivative under an input and external forces (contact). Allocation-free.
    #[inline]
    pub fn derivative(
        &mut self,
        s: &VehicleState,
        u: &VehicleInput,
        ext: &[ExternalForce],
    ) -> Result<VehicleTangent, PlantError> {
        let mut d = VehicleTangent::zero();
        self.derivative_into(s, u, ext, &mut d)?;
        Ok(d)
    }

    /// [`Self::derivative`] written into `d` (every entry), for integrators that keep their stage
    /// buffers; on error `d` is unspecified.
    #[inline]
    pub fn derivative_into(
        &mut self,
        s: &VehicleState,
        u: &VehicleInput,
        ext: &[ExternalForce],
        d: &mut VehicleTangent,
    ) -> Result<(), PlantError> {
        self.derivative_and_servo_clamps_into(s, u, ext, d).map(|_| ())
    }

    /// [`Self::derivative_into`], also returning which servo clamps act at `s` under `u`
    /// ([`servo::servo_torque_and_clamps`]'s four bits for joint `j` at bit `4 j`), found on the
    /// way to the servo torques.
    #[inline]
    pub fn derivative_and_servo_clamps_into(
        &mut self,
        s: &VehicleState,
        u: &VehicleInput,
        ext: &[ExternalForce],
        d: &mut VehicleTangent,
    ) -> Result<u32, PlantError> {
        self.ensure_kinematics(&s.q);
        self.derivative_and_servo_clamps_held(s, u, false, ext, d)
    }

    /// [`Self::derivative_and_servo_clamps_into`] on the kinematics the workspace holds, which
    /// must be those at `s.q` ([`Self::refresh_kinematics`] or [`Self::ensure_kinematics`]); with
    /// `input_held`, `u` is the input of this plant's previous derivative (a later stage of the
    /// step that held it), whose commanded rotor speeds are kept without comparing the commands
    /// again (the same bits).
    #[inline(always)]
    pub(crate) fn derivative_and_servo_clamps_held(
        &mut self,
        s: &VehicleState,
        u: &VehicleInput,
        input_held: bool,
        ext: &[ExternalForce],
        d: &mut VehicleTangent,
    ) -> Result<u32, PlantError> {
        let nr = self.robot.rotors().len();
        let (f_B, m_B) = rotor::rotor_wrench_B(self.robot.rotors(), &s.rotor_speed_rad_s[..nr]);
        let mut tau = VelocityVector::zeros();
        for k in 0..3 {
            tau[k] = f_B[k];
            tau[3 + k] = m_B[k];
        }
        let mut clamps = 0;
        for (j, sv) in self.robot.servos().iter().enumerate().take(self.robot.n_joints()) {
            let (t, bits) =
                servo::servo_torque_and_clamps(sv, u.joint_pos_ref_rad[j], s.q[7 + j], s.v[6 + j]);
            tau[6 + j] = t;
            clamps |= bits << (4 * j);
        }
        self.multibody_derivative_on_kinematics(s, &tau, ext, d)?;
        // `rotor::speed_derivative_rad_s2` with the commanded speeds of the held input computed
        // once (the same bits).
        let same = |c: &[f64; MAX_ROTORS]| {
            c[..nr].iter().zip(&u.rotor_thrust_cmd_n[..nr]).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let kept = self.rotor_cmd_n.is_some()
            && (input_held || self.rotor_cmd_n.as_ref().is_some_and(same));
        if !kept {
            for (k, r) in self.robot.rotors().iter().enumerate() {
                self.rotor_cmd_speed_rad_s[k] =
                    rotor::speed_for_thrust_rad_s(r, u.rotor_thrust_cmd_n[k]);
            }
            self.rotor_cmd_n = Some(u.rotor_thrust_cmd_n);
        }
        for (k, r) in self.robot.rotors().iter().enumerate() {
            d.d_rotor_speed_rad_s[k] = rotor::speed_derivative_toward_rad_s2(
                r,
                s.rotor_speed_rad_s[k],
                self.rotor_cmd_speed_rad_s[k],
            );
        }
        Ok(clamps)
    }

    /// The derivative of the bare multibody under a generalized force `tau` (no rotors, no servos;
    /// rotor speeds constant).
    #[inline]
    pub fn multibody_derivative(
        &mut self,
        s: &VehicleState,
        tau: &VelocityVector,
        ext: &[ExternalForce],
    ) -> Result<VehicleTangent, PlantError> {
        let mut d = VehicleTangent::zero();
        self.multibody_derivative_into(s, tau, ext, &mut d)?;
        Ok(d)
    }

    /// [`Self::multibody_derivative`] written into `d` (every entry; on error unspecified).
    #[inline]
    pub fn multibody_derivative_into(
        &mut self,
        s: &VehicleState,
        tau: &VelocityVector,
        ext: &[ExternalForce],
        d: &mut VehicleTangent,
    ) -> Result<(), PlantError> {
        self.ensure_kinematics(&s.q);
        self.multibody_derivative_on_kinematics(s, tau, ext, d)
    }

    /// [`Self::multibody_derivative_into`] on the kinematics the workspace holds (those at `s.q`).
    #[inline]
    fn multibody_derivative_on_kinematics(
        &mut self,
        s: &VehicleState,
        tau: &VelocityVector,
        ext: &[ExternalForce],
        d: &mut VehicleTangent,
    ) -> Result<(), PlantError> {
        d.dv = uam_model::forward_dynamics_on_kinematics(
            &self.robot,
            &mut self.data,
            &s.v,
            tau,
            ext,
            self.gravity_m_s2,
        )
        .map_err(PlantError::from)
        .and_then(|a| if all_finite(&a) { Ok(a) } else { Err(PlantError::NonFinite) })?;
        d.dq = s.v;
        // `R_WB v_B` with the rotation matrix the kinematics hold (the same normalized quaternion's
        // matrix; no second normalization and quaternion rotation).
        let p_dot_W = self.data.link_pose_W(0).rot * Vector3::new(s.v[0], s.v[1], s.v[2]);
        for k in 0..3 {
            d.dq[k] = p_dot_W[k];
        }
        d.d_rotor_speed_rad_s = [0.0; MAX_ROTORS];
        Ok(())
    }

    /// The pad's mobility on the kinematics the workspace holds: `B = M^-1 J_c^T`, the
    /// generalized accelerations of unit world-frame forces along x, y and z at `point_W` on the
    /// end-effector link (the forward dynamics at rest without gravity, rotors or servos: exactly
    /// the inverse mass matrix on the forces' generalized forces), and `J`, the first three rows
    /// of the end-effector Jacobian at `pad_W` (generalized velocity to that point's velocity, W).
    pub(crate) fn pad_mobility_on_kinematics(
        &mut self,
        point_W: &Vector3<f64>,
        pad_W: &Vector3<f64>,
    ) -> Result<(SMatrix<f64, MAX_NV, 3>, SMatrix<f64, 3, MAX_NV>), PlantError> {
        let link = self.robot.end_effector().link;
        let zero = VelocityVector::zeros();
        let mut b = SMatrix::<f64, MAX_NV, 3>::zeros();
        for i in 0..3 {
            let ext = [ExternalForce::at_point(link, *point_W, Vector3::ith(i, 1.0))];
            let a = uam_model::forward_dynamics_on_kinematics(
                &self.robot,
                &mut self.data,
                &zero,
                &zero,
                &ext,
                0.0,
            )?;
            b.set_column(i, &a);
        }
        let j6 = uam_model::kinematics::point_jacobian_W(&self.robot, &self.data, link, pad_W);
        Ok((b, j6.fixed_rows::<3>(0).into_owned()))
    }

    /// The end-effector pad's pose and velocity at a state.
    #[inline]
    pub fn end_effector(&mut self, s: &VehicleState) -> EndEffectorState {
        self.ensure_kinematics_and_velocity(s);
        uam_model::end_effector_state(&self.robot, &self.data)
    }

    /// The end-effector pad centre's velocity `v_WE` [m/s, W] at a state: [`Self::end_effector`]'s
    /// velocity (the same bits) without the pad's position, orientation and angular velocity.
    #[inline]
    pub fn pad_velocity_W(&mut self, s: &VehicleState) -> Vector3<f64> {
        self.ensure_kinematics_and_velocity(s);
        let ee = self.robot.end_effector();
        let x = self.data.link_pose_W(ee.link);
        let v = self.data.link_twist(ee.link);
        x.rot * (v.lin + v.ang.cross(&ee.offset_m))
    }

    /// The pad centre `p_WE` \[m, W\] on the kinematics the workspace holds (those at the state's
    /// configuration: [`Self::refresh_kinematics`] or [`Self::ensure_kinematics`]); the bits of
    /// [`Self::pad_position_W`].
    #[inline]
    pub(crate) fn pad_position_on_kinematics(&self) -> Vector3<f64> {
        let ee = self.robot.end_effector();
        let x = self.data.link_pose_W(ee.link);
        x.pos + x.rot * ee.offset_m
    }

    /// The pad centre's velocity `v_WE` [m/s, W] at `s` on the kinematics the workspace holds
    /// (those at `s.q`), from the link poses and the joint rates alone
    /// ([`uam_model::kinematics::pad_velocity_on_poses_W`]: [`Self::pad_velocity_W`] to
    /// round-off, without the twists of every link).
    #[inline]
    pub(crate) fn pad_velocity_on_kinematics(&self, s: &VehicleState) -> Vector3<f64> {
        uam_model::kinematics::pad_velocity_on_poses_W(&self.robot, &self.data, &s.v)
    }

    /// The end-effector pad centre `p_WE` \[m, W\] at a state: [`Self::end_effector`]'s position
    /// (the same bits) from the link poses alone, without the velocity kinematics.
    #[inline]
    pub fn pad_position_W(&mut self, s: &VehicleState) -> Vector3<f64> {
        self.ensure_kinematics(&s.q);
        let ee = self.robot.end_effector();
        let x = self.data.link_pose_W(ee.link);
        x.pos + x.rot * ee.offset_m
    }

    /// Kinematics at a state, for callers that need more (link poses, CoM, Jacobians): returns the
    /// updated workspace.
    #[inline]
    pub fn kinematics(&mut self, s: &VehicleState) -> &Data {
        self.ensure_kinematics_and_velocity(s);
        &self.data
    }

    /// Position of the whole-system centre of mass \[m, W\] at a state.
    pub fn com_W(&mut self, s: &VehicleState) -> Vector3<f64> {
        // From the link poses alone (no velocity pass).
        self.ensure_kinematics(&s.q);
        uam_model::com_position_W(&self.robot, &self.data)
    }

    /// Total mechanical energy (kinetic + potential) \[J\] at a state.
    pub fn energy_J(&mut self, s: &VehicleState) -> f64 {
        self.ensure_kinematics_and_velocity(s);
        uam_model::kinetic_energy_J(&self.robot, &self.data)
            + uam_model::potential_energy_J(&self.robot, &self.data, self.gravity_m_s2)
    }

    /// The hover equilibrium: the base at `p_WB` with yaw `yaw_rad` and level, the joints at
    /// `joint_angles_rad`, at rest; rotor speeds and thrust commands balance gravity (force and
    /// moment, least-norm over the rotors), and servo references hold the joints against gravity.
    pub fn hover(
        &mut self,
        p_WB: Vector3<f64>,
        yaw_rad: f64,
        joint_angles_rad: &[f64],
    ) -> Result<(VehicleState, VehicleInput), HoverError> {
        let n = self.robot.n_joints();
        let mut q = ConfigVector::zeros();
        for k in 0..3 {
            q[k] = p_WB[k];
        }
        let att = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad);
        q[3] = att.coords.x;
        q[4] = att.coords.y;
        q[5] = att.coords.z;
        q[6] = att.coords.w;
        for (j, a) in joint_angles_rad.iter().take(n).enumerate() {
            q[7 + j] = *a;
        }
        let g = self.gravity_m_s2;
        // The calls below compute kinematics at this configuration behind the cache's back.
        self.kinematics_q = None;
        // Generalized gravity under this plant's g: rest means tau = g(q).
        let z = VelocityVector::zeros();
        let tau = uam_model::forward_dynamics_with_gravity(
            &self.robot,
            &mut self.data,
            &q,
            &z,
            &z,
            &[],
            g,
        )
        .map(|_| ())
        .map_err(|_| HoverError::Rotors("non-finite configuration".into()));
        tau?;
        let grav = uam_model::gravity(&self.robot, &mut self.data, &q) * (g / GRAVITY_M_S2);
        let rotors = self.robot.rotors();
        let nr = rotors.len();
        if nr == 0 {
            return Err(HoverError::Rotors("the robot has no rotors".into()));
        }
        // Rows: force z, torque x, y, z in B per newton of each rotor's thrust.
        let mut a = DMatrix::zeros(4, nr);
        for (k, r) in rotors.iter().enumerate() {
            a[(0, k)] = 1.0;
            a[(1, k)] = r.position_B_m.y;
            a[(2, k)] = -r.position_B_m.x;
            a[(3, k)] = rotor::drag_torque_n_m(r, 1.0);
        }
        let b = DVector::from_vec(vec![grav[2], grav[3], grav[4], grav[5]]);
        let f =
            a.clone().pseudo_inverse(1e-12).map_err(|e| HoverError::Rotors(e.to_string()))? * &b;
        if (&a * &f - &b).norm() > 1e-9 * b.norm().max(1.0)
            || grav[0].abs() + grav[1].abs() > 1e-9 * b.norm()
        {
            return Err(HoverError::Rotors("the needed wrench is outside the rotors' span".into()));
        }
        let mut s =
            VehicleState { q, v: VelocityVector::zeros(), rotor_speed_rad_s: [0.0; MAX_ROTORS] };
        let mut u = VehicleInput::default();
        for (k, r) in rotors.iter().enumerate() {
            if f[k] < r.thrust_min_n || f[k] > r.thrust_max_n {
                return Err(HoverError::Rotors(format!(
                    "rotor {k} needs {:.3} N, outside its limits",
                    f[k]
                )));
            }
            u.rotor_thrust_cmd_n[k] = f[k];
            s.rotor_speed_rad_s[k] = rotor::speed_for_thrust_rad_s(r, f[k]);
        }
        for (j, sv) in self.robot.servos().iter().enumerate() {
            u.joint_pos_ref_rad[j] =
                servo::reference_for_holding_torque_rad(sv, q[7 + j], grav[6 + j])
                    .ok_or(HoverError::Servo(j))?;
        }
        Ok((s, u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> RobotParams {
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .unwrap()
    }

    /// A moving, tilted state with the arm bent, `k` selecting one of a few.
    fn state(p: &mut VehiclePlant, k: usize) -> (VehicleState, VehicleInput) {
        let (mut s, u) = p.hover(Vector3::new(0.1, -0.2, 1.0), 0.3, &[0.2, -0.4]).unwrap();
        let a = k as f64;
        let att = UnitQuaternion::from_euler_angles(0.1 * a, -0.05 * a, 0.3 + 0.2 * a);
        s.q[3] = att.coords.x;
        s.q[4] = att.coords.y;
        s.q[5] = att.coords.z;
        s.q[6] = att.coords.w;
        s.q[7] += 0.1 * a;
        s.q[8] -= 0.07 * a;
        for i in 0..8 {
            s.v[i] = 0.1 * (i as f64 + 1.0) * (a - 1.0);
        }
        (s, u)
    }

    /// The finiteness check of the accelerations flags a NaN or an infinity in any entry and
    /// passes finite ones, huge, tiny or negative.
    #[test]
    fn all_finite_flags_every_entry() {
        let mut a = VelocityVector::from_fn(|i, _| (i as f64 - 5.5) * 1e3);
        a[3] = -1e300;
        a[7] = 1e-310;
        assert!(all_finite(&a));
        for i in 0..a.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut b = a;
                b[i] = bad;
                assert!(!all_finite(&b), "entry {i} = {bad}");
            }
        }
    }

    /// A contact force on a body the robot does not have is the plant's error, not dropped.
    #[test]
    fn external_force_on_a_missing_link_is_a_plant_error() {
        let mut p = VehiclePlant::new(robot());
        let (s, u) = state(&mut VehiclePlant::new(robot()), 1);
        let nb = p.robot().n_bodies();
        let f = Vector3::new(-3.0, 0.5, 0.2);
        assert!(p.derivative(&s, &u, &[ExternalForce::at_point(nb - 1, s.q.xyz(), f)]).is_ok());
        let bad = [ExternalForce::at_point(nb, s.q.xyz(), f)];
        assert_eq!(
            p.derivative(&s, &u, &bad),
            Err(PlantError::LinkOutOfRange { link: nb, n_bodies: nb })
        );
    }

    /// The kinematics cache never serves stale poses, nor the rotor-command cache stale speeds:
    /// whatever was queried before (other states and inputs, the end effector, hover), the
    /// derivative and the pad state equal a fresh plant's, bit for bit, and equal uam-model's
    /// forward dynamics from scratch and the rotor law's speed derivatives.
    #[test]
    fn cached_kinematics_give_the_same_results_as_fresh() {
        let mut p = VehiclePlant::new(robot());
        let ext =
            [ExternalForce::at_point(2, Vector3::new(0.6, 0.0, 1.0), Vector3::new(-3.0, 0.5, 0.2))];
        let order = [0, 1, 1, 2, 0, 0, 3, 1];
        for (n, &k) in order.iter().enumerate() {
            if n == 5 {
                // hover computes kinematics at its own configuration: the next query repeats the
                // previous state, which must not be served from the overwritten workspace.
                p.hover(Vector3::new(0.0, 0.0, 2.0), -1.0, &[0.5, 0.5]).unwrap();
            }
            let (s, mut u) = state(&mut VehiclePlant::new(robot()), k);
            // The rotor commands vary between calls too (their commanded speeds are kept).
            u.rotor_thrust_cmd_n[k % 4] *= 1.0 + 0.1 * n as f64;
            let ee = p.end_effector(&s);
            let d = p.derivative(&s, &u, &ext).unwrap();
            let mut fresh = VehiclePlant::new(robot());
            assert_eq!(d, fresh.derivative(&s, &u, &ext).unwrap(), "state {k} (call {n})");
            assert_eq!(ee, VehiclePlant::new(robot()).end_effector(&s), "state {k} (call {n})");
            assert_eq!(ee.v_WE, VehiclePlant::new(robot()).pad_velocity_W(&s), "state {k}");
            assert_eq!(ee.p_WE, VehiclePlant::new(robot()).pad_position_W(&s), "state {k}");
            // Against the model crate computing its own kinematics.
            let mut tau = VelocityVector::zeros();
            let nr = p.robot().rotors().len();
            let (f_B, m_B) = rotor::rotor_wrench_B(p.robot().rotors(), &s.rotor_speed_rad_s[..nr]);
            for i in 0..3 {
                tau[i] = f_B[i];
                tau[3 + i] = m_B[i];
            }
            let e = p.efforts(&s, &u);
            tau[6] = e.joint_torque_n_m[0];
            tau[7] = e.joint_torque_n_m[1];
            let mut data = Data::new();
            let dv = uam_model::forward_dynamics(p.robot(), &mut data, &s.q, &s.v, &tau, &ext);
            assert_eq!(Ok(d.dv), dv, "state {k} (call {n})");
            for (r, rotor) in p.robot().rotors().iter().enumerate() {
                let want = rotor::speed_derivative_rad_s2(
                    rotor,
                    s.rotor_speed_rad_s[r],
                    u.rotor_thrust_cmd_n[r],
                );
                assert_eq!(d.d_rotor_speed_rad_s[r], want, "rotor {r}, state {k} (call {n})");
            }
        }
    }
}
