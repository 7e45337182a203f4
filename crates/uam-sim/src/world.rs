//! The coupled world: the vehicle ([`crate::vehicle`], multibody + rotor speeds), the structure
//! ([`crate::structures`]) and the pad-on-face contact ([`crate::contact`]), with the opt-in floor
//! ([`crate::ground`]), stepped together. The contact force is computed inside the derivative
//! (equal and opposite on the structure, at the contact point), so one RK4 (RKMK4) step sees one
//! right-hand side ([`crate::integrator`]); a step in which a switched law changes mode is split
//! until the switch is located (docs/ACCURACY.md).
//!
//! As MuJoCo's model/data split: [`World`] holds the read-only parameters (robot, structure,
//! contact law, floor) and the multibody workspace; [`WorldState`] is what evolves, passed in and
//! out. Inputs are held over a step (zero-order hold): rotor thrust commands and servo references.

#![allow(non_snake_case)]

use crate::contact::{ContactParams, ContactResult, pad_contact_with};
use crate::ground::GroundParams;
use crate::integrator::{self, LieState, Method, Tangent};
use crate::servo;
use crate::structures::{StructureParams, StructureState, StructureStateDerivative};
use crate::vehicle::{PlantError, VehicleInput, VehiclePlant, VehicleState, VehicleTangent};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use uam_model::{ExternalForce, RobotParams};

/// A pose: position \[m, W\] and attitude.
pub type Pose = (Vector3<f64>, UnitQuaternion<f64>);

/// How many times a step that contains an event (a change of [`World::mode_of`]) is halved: the
/// event is located to `dt / 2^EVENT_DEPTH` (2 ms / 64 = 31 us at the default step).
pub const EVENT_DEPTH: u32 = 6;

/// What a step computes anyway besides its end state ([`World::step_from_into_with_rates`]): the
/// body's angular acceleration `w_dot_B` \[rad/s^2, FLU\] at the four RK4 stages of the step, what
/// [`World::body_rate_between`] interpolates with; and the contact at the end state when the
/// step's last mode check computed it (the next step's first stage and the caller's contact
/// there: [`World::contact_at`] of the end state, the same bits).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepExtras {
    /// `k1 .. k4` of the body rate.
    pub w_dot_B_rad_s2: [Vector3<f64>; 4],
    /// The contact at the step's end state, if the step computed it.
    pub end_contact: Option<ContactResult>,
    /// The method whose stages `w_dot_B_rad_s2` holds (RK4: all four of the step's first
    /// attempt; the other methods: the first, at the step's start).
    pub method: Method,
}

/// The contact's part of [`World::mode_of`].
#[inline]
fn contact_mode(c: &ContactResult) -> u32 {
    u32::from(c.active) | (u32::from(c.active && c.normal_force_n == 0.0) << 1)
}

/// Vehicle and structure state, stepped together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldState {
    /// The aerial manipulator.
    pub vehicle: VehicleState,
    /// The structure.
    pub structure: StructureState,
}

/// Tangent of a [`WorldState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldTangent {
    /// Vehicle part.
    pub vehicle: VehicleTangent,
    /// Structure part.
    pub structure: StructureStateDerivative,
}

impl Tangent for WorldTangent {
    #[inline]
    fn zero() -> Self {
        Self { vehicle: VehicleTangent::zero(), structure: StructureStateDerivative::default() }
    }
    #[inline]
    fn axpy(&mut self, a: f64, x: &Self) {
        self.vehicle.axpy(a, &x.vehicle);
        self.axpy_structure(a, x);
    }
    /// `self = a x` directly (no zeroing first; the trait's bits but for the sign of zeros).
    #[inline]
    fn set_scaled(&mut self, a: f64, x: &Self) {
        self.set_combination([(a, x)]);
    }
    /// Each entry written once, the terms summed left to right (the trait's bits), for up to
    /// four terms.
    #[inline(always)]
    fn set_lincomb(&mut self, terms: &[(f64, &Self)]) {
        crate::integrator::lincomb_up_to_four!(self, terms);
    }
}

impl WorldTangent {
    /// `self = sum a_i x_i` over `M >= 1` terms, left to right, each entry written once.
    #[inline(always)]
    fn set_combination<const M: usize>(&mut self, t: [(f64, &Self); M]) {
        self.vehicle.set_combination(t.map(|(a, x)| (a, &x.vehicle)));
        integrator::lincomb_array(&mut self.structure.dq, t.map(|(a, x)| (a, &x.structure.dq)));
        integrator::lincomb_array(&mut self.structure.dv, t.map(|(a, x)| (a, &x.structure.dv)));
    }
    /// The structure part of [`Tangent::axpy`].
    #[inline]
    fn axpy_structure(&mut self, a: f64, x: &Self) {
        for i in 0..self.structure.dq.len() {
            self.structure.dq[i] += a * x.structure.dq[i];
            self.structure.dv[i] += a * x.structure.dv[i];
        }
    }
}

impl LieState for WorldState {
    type Tangent = WorldTangent;
    #[inline]
    fn retract(&self, d: &WorldTangent) -> Self {
        let mut out = *self;
        self.retract_into(d, &mut out);
        out
    }
    #[inline(always)]
    fn retract_into(&self, d: &WorldTangent, out: &mut Self) {
        self.vehicle.retract_into(&d.vehicle, &mut out.vehicle);
        for i in 0..self.structure.q.len() {
            out.structure.q[i] = self.structure.q[i] + d.structure.dq[i];
            out.structure.v[i] = self.structure.v[i] + d.structure.dv[i];
        }
    }
    #[inline]
    fn dexp_inv(theta: &WorldTangent, rate: &WorldTangent) -> WorldTangent {
        let mut r = *rate;
        Self::dexp_inv_in_place(theta, &mut r);
        r
    }
    #[inline]
    fn dexp_inv_in_place(theta: &WorldTangent, rate: &mut WorldTangent) {
        VehicleState::dexp_inv_in_place(&theta.vehicle, &mut rate.vehicle);
    }
}

impl WorldState {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        // As the vehicle's check: `x * 0` is 0 for finite `x`, NaN otherwise.
        let s = &self.structure;
        let sum = s.q.iter().chain(s.v.iter()).fold(0.0, |a, x| a + x * 0.0);
        self.vehicle.is_finite() && sum == 0.0
    }
}

/// The world's parameters (read-only once built) and the vehicle's multibody workspace: vehicle,
/// structure, contact law and the optional floor. Its state is a [`WorldState`].
#[derive(Debug, Clone)]
pub struct World {
    /// The vehicle plant (true robot model; holds the multibody workspace).
    vehicle: VehiclePlant,
    /// The structure (under the vehicle's gravity).
    structure: StructureParams,
    /// The contact law.
    contact: ContactParams,
    /// The floor under the landing gear ([`crate::ground`]); `None` (the default) keeps the world
    /// without ground.
    ground: Option<GroundParams>,
    /// An upper bound of the pad point's inverse inertia `J M^-1 J^T` \[1/kg\] (its largest
    /// eigenvalue over a few arm configurations), for the friction's stiffness check
    /// ([`World::step_plan`]).
    pad_inverse_mass_per_kg: f64,
    /// The same bound at the landing-gear points \[1/kg\] (0 without ground), for the floor
    /// friction's stiffness check.
    gear_inverse_mass_per_kg: f64,
    /// An external wrench held on the vehicle and the structure ([`World::set_external`]).
    external: ExternalWrench,
    /// Whether `external` acts on the vehicle and on the structure (its
    /// [`ExternalWrench::on_vehicle`] and [`ExternalWrench::on_structure`], set with it).
    external_on: (bool, bool),
    /// The integrator of [`World::step_from_into`].
    method: Method,
    /// The structure's derivative and mode from the last step's end-state mode check, with what
    /// they were computed from: the next step's first stage is at that state and reuses them
    /// when its force and point are the same bits.
    end_structure: Option<StructureEval>,
    /// The integrator's stage tangents, kept from step to step (every entry is written before it
    /// is read: no clearing per step); `None` only while a step holds them.
    scratch: Option<Box<[WorldTangent; 4]>>,
}

/// The structure's derivative and friction mode at a state under a force at a point (what
/// [`StructureParams::derivative_with_mode`] gave for them).
#[derive(Debug, Clone, Copy, PartialEq)]
struct StructureEval {
    state: StructureState,
    force_W: Vector3<f64>,
    point_W: Vector3<f64>,
    derivative: StructureStateDerivative,
    mode: u32,
}

impl StructureEval {
    /// Whether it was computed from these inputs (the same bits).
    #[inline]
    fn is_for(&self, s: &StructureState, f_W: &Vector3<f64>, p_W: &Vector3<f64>) -> bool {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits());
        same(&self.state.q, &s.q)
            && same(&self.state.v, &s.v)
            && same(self.force_W.as_slice(), f_W.as_slice())
            && same(self.point_W.as_slice(), p_W.as_slice())
    }
}

/// Forces from outside the world (a gust, a tether, a user's hand), held until changed: a force
/// and a torque on the vehicle's base at its origin, and a force on the structure at a point.
/// All in W (ENU), N and N m; zero by default (then the dynamics are exactly those without it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExternalWrench {
    /// Force on the vehicle's base at the base origin \[N\] in W.
    pub vehicle_force_W_n: Vector3<f64>,
    /// Torque on the vehicle's base [N m] in W.
    pub vehicle_torque_W_n_m: Vector3<f64>,
    /// Force on the structure \[N\] in W.
    pub structure_force_W_n: Vector3<f64>,
    /// Its point of application \[m\] in W (moves with the structure only if the caller moves it).
    pub structure_point_W_m: Vector3<f64>,
}

impl ExternalWrench {
    fn on_vehicle(&self) -> bool {
        self.vehicle_force_W_n != Vector3::zeros() || self.vehicle_torque_W_n_m != Vector3::zeros()
    }
    fn on_structure(&self) -> bool {
        self.structure_force_W_n != Vector3::zeros()
    }
}

/// The contact force on the structure and the external one as one force at one point: their sum,
/// at the contact point moved horizontally so that the moment about any vertical axis is theirs
/// (the structures move in the plane: their horizontal force and vertical moment act). A sum
/// without a horizontal part (a pure couple) acts at the contact point, without the couple.
fn structure_resultant(c: &ContactResult, e: &ExternalWrench) -> (Vector3<f64>, Vector3<f64>) {
    if !c.active {
        return (e.structure_force_W_n, e.structure_point_W_m);
    }
    let f = -c.force_on_pad_W + e.structure_force_W_n;
    let m_z = (e.structure_point_W_m - c.contact_point_W).cross(&e.structure_force_W_n).z;
    let fh2 = f.x * f.x + f.y * f.y;
    if fh2 < 1e-18 {
        return (f, c.contact_point_W);
    }
    (f, c.contact_point_W + Vector3::new(m_z * f.y, -m_z * f.x, 0.0) / fh2)
}

/// The environment variable that chooses the integrator of worlds built by [`World::new`] (a
/// [`Method::name`]; unset: [`Method::default`]), for work-precision studies of runs whose world
/// the runner builds (docs/ACCURACY.md).
pub const INTEGRATOR_ENV: &str = "UAM_SIM_INTEGRATOR";

/// The process-wide override of [`World::new`]'s integrator ([`set_study_method`]): 0 none, else
/// the index in [`Method::ALL`] plus one.
static STUDY_METHOD: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Makes every world built by [`World::new`] from now on in this process step with `method`
/// (`None`: back to [`INTEGRATOR_ENV`] or the default). For work-precision studies, whose runs'
/// worlds the runner builds; a run's own code keeps [`Method::default`].
pub fn set_study_method(method: Option<Method>) {
    let i = method.map_or(0, |m| Method::ALL.iter().position(|x| *x == m).map_or(0, |i| i + 1));
    STUDY_METHOD.store(i as u8, std::sync::atomic::Ordering::Relaxed);
}

/// The integrator of a new world: [`set_study_method`]'s, else the one [`INTEGRATOR_ENV`] names,
/// else the default (an unknown name is reported on standard error and ignored).
fn new_world_method() -> Method {
    let i = STUDY_METHOD.load(std::sync::atomic::Ordering::Relaxed) as usize;
    if i > 0 {
        return Method::ALL[i - 1];
    }
    match std::env::var(INTEGRATOR_ENV) {
        Ok(name) => Method::from_name(&name).unwrap_or_else(|| {
            eprintln!("{INTEGRATOR_ENV}={name}: not a method name; using the default");
            Method::default()
        }),
        Err(_) => Method::default(),
    }
}

/// The largest `h lambda` of the pad friction's zero-slip slope a step may take unsplit: RK4's
/// real stability limit is 2.785; 2.5 leaves 10 % for the normal force growing inside the step.
pub const FRICTION_H_LAMBDA_MAX: f64 = 2.5;

/// The largest eigenvalue of the pad point's inverse inertia `J M^-1 J^T` \[1/kg\] over a few arm
/// configurations at hover (the response of the pad's acceleration to a unit force along x, y and
/// z); 0 if the robot cannot hover (such a robot is refused before a run).
fn pad_inverse_mass_bound_per_kg(vehicle: &mut VehiclePlant) -> f64 {
    let link = vehicle.robot().end_effector().link;
    inverse_mass_bound_per_kg(
        vehicle,
        link,
        |v, vehicle| vehicle.pad_position_W(v),
        |dv, vehicle| vehicle.pad_velocity_W(dv),
    )
}

/// The largest eigenvalue of the inverse inertia `J M^-1 J^T` \[1/kg\] of the base's points
/// `gear_B_m` (the landing gear), over the same arm configurations; 0 if the robot cannot hover.
fn gear_inverse_mass_bound_per_kg(vehicle: &mut VehiclePlant, gear_B_m: &[[f64; 3]; 4]) -> f64 {
    let mut worst = 0.0_f64;
    for g in gear_B_m {
        let r_B = Vector3::new(g[0], g[1], g[2]);
        let w = inverse_mass_bound_per_kg(
            vehicle,
            0,
            |v, _| v.position_W() + v.attitude() * r_B,
            |dv, _| {
                // Velocity of the base point r_B (FLU) from the base twist (body frame).
                let lin = Vector3::new(dv.v[0], dv.v[1], dv.v[2]);
                let ang = Vector3::new(dv.v[3], dv.v[4], dv.v[5]);
                dv.attitude() * (lin + ang.cross(&r_B))
            },
        );
        worst = worst.max(w);
    }
    worst
}

/// The largest eigenvalue of the inverse inertia at a point of `link` (its position `point` and
/// the velocity `vel` of that material point for the state with a given generalized velocity), over five arm
/// configurations at hover: the response of the point's acceleration to unit forces along x, y, z.
fn inverse_mass_bound_per_kg(
    vehicle: &mut VehiclePlant,
    link: usize,
    point: impl Fn(&VehicleState, &mut VehiclePlant) -> Vector3<f64>,
    vel: impl Fn(&VehicleState, &mut VehiclePlant) -> Vector3<f64>,
) -> f64 {
    let mut worst = 0.0_f64;
    for joints in [[0.0, 0.0], [0.4, -0.4], [-0.6, 0.6], [0.7, 0.0], [-0.7, -0.3]] {
        let Ok((v, u)) = vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &joints) else {
            continue;
        };
        let pad = point(&v, vehicle);
        let mut free = VehicleTangent::zero();
        if vehicle.derivative_into(&v, &u, &[], &mut free).is_err() {
            continue;
        }
        let mut m = nalgebra::Matrix3::zeros();
        for (k, dir) in [Vector3::x(), Vector3::y(), Vector3::z()].into_iter().enumerate() {
            let mut pushed = VehicleTangent::zero();
            let f = [ExternalForce::at_point(link, pad, dir)];
            if vehicle.derivative_into(&v, &u, &f, &mut pushed).is_err() {
                continue;
            }
            let mut dv = v;
            dv.v = pushed.dv - free.dv;
            m.set_column(k, &vel(&dv, vehicle));
        }
        let sym = (m + m.transpose()) * 0.5;
        let top = sym.symmetric_eigenvalues().max();
        if top.is_finite() {
            worst = worst.max(top);
        }
    }
    worst
}

impl World {
    /// A world of the robot `robot` (standard gravity), the structure (put under the vehicle's
    /// gravity: one gravity everywhere) and the contact law, without a floor.
    pub fn new(robot: RobotParams, structure: StructureParams, contact: ContactParams) -> Self {
        let mut vehicle = VehiclePlant::new(robot);
        let structure = structure.with_gravity(vehicle.gravity_m_s2());
        let pad_inverse_mass_per_kg = pad_inverse_mass_bound_per_kg(&mut vehicle);
        Self {
            vehicle,
            structure,
            contact,
            ground: None,
            external: ExternalWrench::default(),
            external_on: (false, false),
            pad_inverse_mass_per_kg,
            gear_inverse_mass_per_kg: 0.0,
            method: new_world_method(),
            end_structure: None,
            scratch: Some(Box::new([WorldTangent::zero(); 4])),
        }
    }

    /// The same world stepped by `method`.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// The integrator of its steps.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The same world with a floor under the landing gear.
    pub fn with_ground(mut self, ground: GroundParams) -> Self {
        self.gear_inverse_mass_per_kg =
            gear_inverse_mass_bound_per_kg(&mut self.vehicle, &ground.gear_points_B_m);
        self.ground = Some(ground);
        self
    }

    /// Holds `w` on the vehicle and the structure from the next derivative on (zero: none).
    pub fn set_external(&mut self, w: ExternalWrench) {
        self.external = w;
        self.external_on = (w.on_vehicle(), w.on_structure());
    }

    /// The external wrench held ([`World::set_external`]).
    pub fn external(&self) -> &ExternalWrench {
        &self.external
    }

    /// The robot (true model).
    #[inline]
    pub fn robot(&self) -> &RobotParams {
        self.vehicle.robot()
    }

    /// The vehicle plant.
    #[inline]
    pub fn vehicle(&self) -> &VehiclePlant {
        &self.vehicle
    }

    /// The vehicle plant, for queries that use its workspace (kinematics, end effector, hover);
    /// its parameters stay read-only.
    #[inline]
    pub fn vehicle_mut(&mut self) -> &mut VehiclePlant {
        &mut self.vehicle
    }

    /// The structure.
    #[inline]
    pub fn structure(&self) -> &StructureParams {
        &self.structure
    }

    /// The contact law.
    #[inline]
    pub fn contact(&self) -> &ContactParams {
        &self.contact
    }

    /// The floor, if any.
    #[inline]
    pub fn ground(&self) -> Option<&GroundParams> {
        self.ground.as_ref()
    }

    /// The world state with the vehicle at `vehicle` and the structure at its initial state.
    pub fn initial_state(&self, vehicle: VehicleState) -> WorldState {
        WorldState { vehicle, structure: self.structure.initial_state() }
    }

    /// The contact at a state (pad against the structure's face).
    pub fn contact_at(&mut self, x: &WorldState) -> ContactResult {
        self.vehicle.ensure_kinematics(&x.vehicle.q);
        self.contact_on_kinematics(x)
    }

    /// [`World::contact_at`] on the kinematics the vehicle's workspace holds (those at
    /// `x.vehicle.q`: the caller refreshed or ensured them).
    #[inline]
    fn contact_on_kinematics(&self, x: &WorldState) -> ContactResult {
        // The pad's velocity only when the pad touches the face (a box: the side it faces).
        let p_WE = self.vehicle.pad_position_on_kinematics();
        let face = self.structure.face_toward(&x.structure, &p_WE);
        let pad_r = self.vehicle.robot().end_effector().pad_radius_m;
        pad_contact_with(&self.contact, &face, &p_WE, pad_r, |contact_point_W| {
            let v_WE = self.vehicle.pad_velocity_on_kinematics(&x.vehicle);
            (v_WE, self.structure.point_velocity(&x.structure, contact_point_W))
        })
    }

    /// The kinematics at `x.vehicle.q` into the vehicle's workspace: computed afresh when `fresh`
    /// (a state the step just made, whose configuration is new: no comparison), else unless the
    /// workspace already holds them.
    #[inline]
    fn kinematics_for(&mut self, x: &WorldState, fresh: bool) {
        if fresh {
            self.vehicle.refresh_kinematics(&x.vehicle.q);
        } else {
            self.vehicle.ensure_kinematics(&x.vehicle.q);
        }
    }

    /// One derivative evaluation of a step at `x` into `d`, on one kinematics pass that the
    /// contact (unless given: `c`, the contact at `x`) and the dynamics share; `fresh` as
    /// [`World::kinematics_for`]. Returns the mode there ([`World::mode_of`]).
    #[inline]
    fn stage_into(
        &mut self,
        x: &WorldState,
        c: Option<&ContactResult>,
        fresh: bool,
        u: &VehicleInput,
        d: &mut WorldTangent,
    ) -> Result<u32, PlantError> {
        self.kinematics_for(x, fresh);
        // A first stage (not fresh) may be at the last step's end state: its structure
        // derivative may be reused.
        match c {
            Some(c) => self.derivative_on_kinematics(x, u, c, !fresh, fresh, d),
            None => {
                let c = self.contact_on_kinematics(x);
                self.derivative_on_kinematics(x, u, &c, !fresh, fresh, d)
            }
        }
    }

    /// The state derivative under held input `u`, contact included.
    pub fn derivative(
        &mut self,
        x: &WorldState,
        u: &VehicleInput,
    ) -> Result<WorldTangent, PlantError> {
        let c = self.contact_at(x);
        self.derivative_with_contact(x, u, &c)
    }

    /// The state derivative with the contact at `x` already computed (by [`World::contact_at`]).
    pub fn derivative_with_contact(
        &mut self,
        x: &WorldState,
        u: &VehicleInput,
        c: &ContactResult,
    ) -> Result<WorldTangent, PlantError> {
        let mut d = WorldTangent::zero();
        self.derivative_into(x, u, c, &mut d)?;
        Ok(d)
    }

    /// [`World::derivative_with_contact`] written into `d` (every entry; on error unspecified);
    /// returns the mode of the plant's switched laws there ([`World::mode_of`]).
    #[inline]
    fn derivative_into(
        &mut self,
        x: &WorldState,
        u: &VehicleInput,
        c: &ContactResult,
        d: &mut WorldTangent,
    ) -> Result<u32, PlantError> {
        self.vehicle.ensure_kinematics(&x.vehicle.q);
        self.derivative_on_kinematics(x, u, c, false, false, d)
    }

    /// [`World::derivative_into`] on the kinematics the vehicle's workspace holds (those at
    /// `x.vehicle.q`); with `reuse`, the structure's derivative of the last end-state mode check
    /// if it was computed from the same inputs (the same bits as computing it); with
    /// `input_held`, `u` is the input of the vehicle's previous derivative (a later stage of the
    /// step: [`VehiclePlant::derivative_and_servo_clamps_held`]).
    #[inline(always)]
    fn derivative_on_kinematics(
        &mut self,
        x: &WorldState,
        u: &VehicleInput,
        c: &ContactResult,
        reuse: bool,
        input_held: bool,
        d: &mut WorldTangent,
    ) -> Result<u32, PlantError> {
        let link = self.vehicle.robot().end_effector().link;
        let ext = [ExternalForce::at_point(link, c.contact_point_W, c.force_on_pad_W)];
        let n_ext = usize::from(c.active);
        // (The servos' clamp bits of the mode come with the vehicle's derivative: the same bits
        // as `servo_mode`.)
        let servo_bits = if self.external_on.0 {
            let e = &self.external;
            let mut all = [ext[0]; 3];
            let mut n = 0;
            if c.active {
                all[n] = ext[0];
                n += 1;
            }
            if let Some(g) = &self.ground {
                all[n] = g.wrench_on(&x.vehicle).as_external_force(&x.vehicle.position_W());
                n += 1;
            }
            all[n] = ExternalForce {
                link: 0,
                point_W: x.vehicle.position_W(),
                force_W: e.vehicle_force_W_n,
                torque_W: e.vehicle_torque_W_n_m,
            };
            n += 1;
            self.vehicle.derivative_and_servo_clamps_held(
                &x.vehicle,
                u,
                input_held,
                &all[..n],
                &mut d.vehicle,
            )?
        } else if let Some(g) = &self.ground {
            let ext = [ext[0], g.wrench_on(&x.vehicle).as_external_force(&x.vehicle.position_W())];
            let ext = if c.active { &ext[..] } else { &ext[1..] };
            self.vehicle.derivative_and_servo_clamps_held(
                &x.vehicle,
                u,
                input_held,
                ext,
                &mut d.vehicle,
            )?
        } else {
            self.vehicle.derivative_and_servo_clamps_held(
                &x.vehicle,
                u,
                input_held,
                &ext[..n_ext],
                &mut d.vehicle,
            )?
        };
        let (f_s, p_s) = if self.external_on.1 {
            structure_resultant(c, &self.external)
        } else {
            (-c.force_on_pad_W, c.contact_point_W)
        };
        let (ds, mode) = match &self.end_structure {
            Some(e) if reuse && e.is_for(&x.structure, &f_s, &p_s) => (e.derivative, e.mode),
            _ => self.structure.derivative_with_mode(&x.structure, &f_s, &p_s),
        };
        d.structure = ds;
        Ok(contact_mode(c) | (mode << 2) | (servo_bits << 8))
    }

    /// The servos' clamps at `x` under `u` (per joint: speed command and torque, each below,
    /// inside or above its limit; two bits each): the torque has kinks where they change.
    #[inline]
    fn servo_mode(&self, x: &WorldState, u: &VehicleInput) -> u32 {
        let mut m = 0;
        let robot = self.vehicle.robot();
        let s = &x.vehicle;
        for (j, sv) in robot.servos().iter().enumerate().take(robot.n_joints().min(6)) {
            let (_, bits) =
                servo::servo_torque_and_clamps(sv, u.joint_pos_ref_rad[j], s.q[7 + j], s.v[6 + j]);
            m |= bits << (4 * j);
        }
        m
    }

    /// The mode of the plant's switched laws at `x` (no dynamics evaluated): bit 0 the pad
    /// touches the face, bit 1 the normal law `k d + c d_dot` is clamped at zero, bits 2-7 the
    /// structure's friction mode, bits 8 on the servos' clamps (speed command, torque). The force jumps or kinks where the mode changes.
    pub fn mode_of(&mut self, x: &WorldState, u: &VehicleInput) -> u32 {
        self.mode_and_contact(x, false, u).0
    }

    /// Whether the structure slides at `x` under input `u`: its stick-slip friction law out of the
    /// stick band ([`crate::structures::friction::MODE_SLIP`]; a wall, with no friction law, counts
    /// as sliding, constantly). Under a slowly rising push the instant a structure breaks away
    /// and leaves the band is a threshold crossing of the plant itself ([`World::mode_of`]'s bits
    /// 2-7).
    pub fn structure_sliding(&mut self, x: &WorldState, u: &VehicleInput) -> bool {
        (self.mode_of(x, u) >> 2) & 0x3F == crate::structures::friction::MODE_SLIP
    }

    /// [`World::mode_of`] and the contact at `x` it computed on the way (`fresh` as
    /// [`World::kinematics_for`]).
    #[inline]
    fn mode_and_contact(
        &mut self,
        x: &WorldState,
        fresh: bool,
        u: &VehicleInput,
    ) -> (u32, ContactResult) {
        self.kinematics_for(x, fresh);
        let c = self.contact_on_kinematics(x);
        let (f_W, p_W) = (-c.force_on_pad_W, c.contact_point_W);
        let (derivative, mode) = self.structure.derivative_with_mode(&x.structure, &f_W, &p_W);
        if fresh {
            // A step's end state: the next step's first stage.
            self.end_structure = Some(StructureEval {
                state: x.structure,
                force_W: f_W,
                point_W: p_W,
                derivative,
                mode,
            });
        }
        (contact_mode(&c) | (mode << 2) | (self.servo_mode(x, u) << 8), c)
    }

    /// One step of the world's method from `x` into `out` (the first stage's contact `c_x` when
    /// given); returns whether every stage and the end state saw one mode (no event inside the
    /// step).
    #[inline]
    fn rk4_one_mode(
        &mut self,
        method: Method,
        x: &WorldState,
        c_x: Option<&ContactResult>,
        u: &VehicleInput,
        h_s: f64,
        out: &mut WorldState,
        mut stages: Option<&mut StepExtras>,
        may_abort: bool,
    ) -> Result<bool, PlantError> {
        /// Why the stages stopped: the plant failed, or (when `may_abort`) a stage's mode differs
        /// from the first's, so the attempt will be redone in halves and its other stages are
        /// not needed.
        enum Stop {
            Plant(PlantError),
            Mode,
        }
        let mut first = c_x;
        let mut mode0 = None;
        let mut uniform = true;
        let mut stage = 0;
        if let Some(st) = stages.as_deref_mut() {
            st.method = method;
        }
        let mut scratch =
            self.scratch.take().unwrap_or_else(|| Box::new([WorldTangent::zero(); 4]));
        let mut f = |s: &WorldState, d: &mut WorldTangent| {
            // The first stage is at `x`, whose kinematics the workspace may hold; every later
            // one at a state the step just made.
            let m = self.stage_into(s, first.take(), stage > 0, u, d).map_err(Stop::Plant)?;
            if let Some(st) = stages.as_deref_mut()
                && stage < 4
            {
                st.w_dot_B_rad_s2[stage] =
                    Vector3::new(d.vehicle.dv[3], d.vehicle.dv[4], d.vehicle.dv[5]);
            }
            stage += 1;
            uniform &= *mode0.get_or_insert(m) == m;
            if may_abort && !uniform {
                return Err(Stop::Mode);
            }
            Ok(())
        };
        let result = integrator::try_step_with(method, x, h_s, out, &mut scratch, &mut f);
        self.scratch = Some(scratch);
        match result {
            Ok(()) => {}
            Err(Stop::Plant(e)) => return Err(e),
            Err(Stop::Mode) => {}
        }
        if !uniform {
            if let Some(st) = stages {
                st.end_contact = None;
            }
            return Ok(false);
        }
        let (mode1, c1) = self.mode_and_contact(out, true, u);
        if let Some(st) = stages {
            st.end_contact = Some(c1);
        }
        Ok(mode0 == Some(mode1))
    }

    /// A step of `h_s` from `x` into `out` located to `h_s / 2^depth`: one RK4 step; if it
    /// contains an event (more than one mode of the switched laws) and `depth > 0`, redone as two
    /// half steps, each located to `depth - 1`. The jump or kink then falls in a sub-step of
    /// `h_s / 2^depth` and the sub-steps on either side see one smooth law each
    /// (docs/ACCURACY.md). Bounded recursion on the stack: no allocation.
    /// `min_splits` levels are split whatever the modes ([`World::step_plan`]: the pad friction
    /// too stiff for a step of `h_s`).
    fn step_located(
        &mut self,
        method: Method,
        x: &WorldState,
        c_x: Option<&ContactResult>,
        u: &VehicleInput,
        h_s: f64,
        out: &mut WorldState,
        depth: u32,
        min_splits: u32,
        mut extras: Option<&mut StepExtras>,
    ) -> Result<(), PlantError> {
        // RK4's body-rate interpolation uses every stage of the whole step's attempt; the other
        // methods' only its first (the rate's slope at `x`), which a first half step has too.
        let rk4_extras = method == Method::Rk4 && extras.is_some();
        if min_splits == 0 || depth == 0 {
            let may_abort = depth > 0 && !rk4_extras;
            if self.rk4_one_mode(method, x, c_x, u, h_s, out, extras.as_deref_mut(), may_abort)?
                || depth == 0
            {
                return Ok(());
            }
        } else if rk4_extras && let Some(st) = extras.as_deref_mut() {
            // Split for the friction's stiffness: the whole step's stages still give the body-rate
            // interpolation its shape (its end rates are exact whatever they are).
            self.rk4_one_mode(method, x, c_x, u, h_s, out, Some(st), false)?;
        }
        // The halves keep the step's method (a stabilized step's halves may still be past the
        // world's own method's interval).
        let h = 0.5 * h_s;
        let mut mid = *x;
        let below = min_splits.saturating_sub(1);
        let m = method;
        if rk4_extras {
            self.step_located(m, x, None, u, h, &mut mid, depth - 1, below, None)?;
        } else {
            // The first half's first stage is at `x` (its contact `c_x`, the same bits as
            // `contact_at(x)`): it records the slope there.
            let ex = extras.as_deref_mut();
            self.step_located(m, x, c_x, u, h, &mut mid, depth - 1, below, ex)?;
        }
        self.step_located(m, &mid, None, u, h, out, depth - 1, below, None)?;
        // The first attempt's end contact is not the split step's.
        if let Some(st) = extras {
            st.end_contact = None;
        }
        Ok(())
    }

    /// The pad friction's `h lambda` for a step of `h_s` starting in contact `c` (0 out of
    /// contact): its zero-slip slope `lambda = mu F_n / v_eps` on the pad's inverse-inertia bound,
    /// times `h` ([`World::step_plan`]).
    fn friction_h_lambda(&self, c: &ContactResult, h_s: f64) -> f64 {
        if !c.active {
            return 0.0;
        }
        let p = &self.contact;
        h_s * p.friction_mu * c.normal_force_n / p.v_eps_m_s * self.pad_inverse_mass_per_kg
    }

    /// The floor friction's `h lambda` under the landing gear at `x` (worlds with ground only; 0
    /// without ground or load): `h mu N / v_slip` times the gear points' inverse-inertia bound,
    /// with `N` the floor's total normal force (an upper bound of the legs' summed stiffness).
    fn ground_friction_h_lambda(&self, x: &WorldState, h_s: f64) -> f64 {
        let Some(g) = &self.ground else {
            return 0.0;
        };
        let n = g.wrench_on(&x.vehicle).force_W.z.max(0.0);
        if n == 0.0 {
            return 0.0;
        }
        h_s * g.friction_coefficient * n / g.slip_velocity_m_s * self.gear_inverse_mass_per_kg
    }

    /// How a step of `h_s` from `x` in contact `c_x` is taken: by the world's method unsplit
    /// while the friction laws' `h lambda` is inside its [`Method::h_lambda_max`]; past it, by
    /// the method's [`Method::stabilized`] one when it has one (a second-order method: one damped
    /// three-stage step, [`Method::Damped3`], instead of two halves), else in halves; and in
    /// halves of the stabilized method past its own interval. The method and the number of
    /// halvings.
    pub fn step_plan(&self, x: &WorldState, c_x: &ContactResult, h_s: f64) -> (Method, u32) {
        let hl = self.friction_h_lambda(c_x, h_s).max(self.ground_friction_h_lambda(x, h_s));
        let method = match self.method.stabilized() {
            Some(m) if hl > self.method.h_lambda_max() => m,
            _ => self.method,
        };
        (method, Self::halvings(method, hl))
    }

    /// How often `h_lambda` must be halved to reach `method`'s [`Method::h_lambda_max`] (at most
    /// [`EVENT_DEPTH`]).
    fn halvings(method: Method, h_lambda: f64) -> u32 {
        let max = method.h_lambda_max();
        let mut n = 0;
        let mut hl = h_lambda;
        while hl > max && n < EVENT_DEPTH {
            hl *= 0.5;
            n += 1;
        }
        n
    }

    /// One step of `dt_s` under held input `u`: RK4, split where a switched law changes mode
    /// ([`World::step_from_into`]).
    pub fn step(
        &mut self,
        x: &WorldState,
        u: &VehicleInput,
        dt_s: f64,
    ) -> Result<WorldState, PlantError> {
        let c = self.contact_at(x);
        let mut out = *x;
        self.step_from_into(x, &c, u, dt_s, &mut out)?;
        Ok(out)
    }

    /// One step of `dt_s` from `x`, whose contact `c_x` the caller already computed (it is
    /// reused for the first stage instead of being computed again), written into `out` (no state
    /// copies; on error `out` is unspecified).
    ///
    /// One RK4 step; if its stages or its end state see more than one mode of the switched laws
    /// (contact onset or release, the normal law's clamp, the structure's stick-slip branches, the
    /// servos' clamps), the step is redone in halves, recursively ([`EVENT_DEPTH`]), so the jump or
    /// kink falls in a sub-step of `dt / 64` instead of spoiling the whole step's order
    /// (docs/ACCURACY.md).
    #[inline]
    pub fn step_from_into(
        &mut self,
        x: &WorldState,
        c_x: &ContactResult,
        u: &VehicleInput,
        dt_s: f64,
        out: &mut WorldState,
    ) -> Result<(), PlantError> {
        let (method, splits) = self.step_plan(x, c_x, dt_s);
        self.step_located(method, x, Some(c_x), u, dt_s, out, EVENT_DEPTH, splits, None)
    }

    /// [`World::step_from_into`] that also writes what the step computes anyway into `extras`
    /// ([`StepExtras`]): the body's angular acceleration at the four RK4 stages of the step (its
    /// first attempt, before any split), for [`World::body_rate_between`], and the contact at the
    /// end state when the step's mode check computed it (steps without an event).
    #[inline]
    pub fn step_from_into_with_rates(
        &mut self,
        x: &WorldState,
        c_x: &ContactResult,
        u: &VehicleInput,
        dt_s: f64,
        out: &mut WorldState,
        stages: &mut StepExtras,
    ) -> Result<(), PlantError> {
        let (method, splits) = self.step_plan(x, c_x, dt_s);
        self.step_located(method, x, Some(c_x), u, dt_s, out, EVENT_DEPTH, splits, Some(stages))
    }

    /// The true body rate `w_B` \[rad/s, FLU\] at `t0 + s h`, `s` in \[0, 1\], inside a step of
    /// `h_s` from `x0` to `x1` whose RK4 stages' angular accelerations are `stages`
    /// ([`World::step_from_into_with_rates`]): RK4's continuous extension
    /// `w0 + h (b1(s) k1 + b2(s) (k2 + k3) + b4(s) k4)` (`b1 = s - 3 s^2 / 2 + 2 s^3 / 3`,
    /// `b2 = s^2 - 2 s^3 / 3`, `b4 = 2 s^3 / 3 - s^2 / 2`; third order, exact for a rate cubic in
    /// time), plus `s` times what it misses of `w(x1)` (nothing but rounding unless the step was
    /// split at an event), so `s = 0` and `s = 1` give the end states' rates exactly. A gyro sample
    /// due between two physics steps is taken at its instant (docs/ACCURACY.md).
    pub fn body_rate_between(
        x0: &WorldState,
        x1: &WorldState,
        stages: &StepExtras,
        h_s: f64,
        s: f64,
    ) -> Vector3<f64> {
        let w = |x: &WorldState| Vector3::new(x.vehicle.v[3], x.vehicle.v[4], x.vehicle.v[5]);
        let (w0, w1) = (w(x0), w(x1));
        if s <= 0.0 {
            return w0;
        }
        if s >= 1.0 {
            return w1;
        }
        let k = &stages.w_dot_B_rad_s2;
        if stages.method != Method::Rk4 {
            // The quadratic through w0, its slope k1 (the first stage, at the step's start) and
            // w1: third order. (A cubic Hermite with Kutta's last stage as the end slope was
            // tried: 5e-5 rad/s inside a 2 ms step against the quadratic's 2e-5, the test below;
            // that stage's state is only a second-order predictor of the end.)
            let m0 = k[0] * h_s;
            return w0 + m0 * s + (w1 - w0 - m0) * (s * s);
        }
        let dense = |s: f64| {
            let (s2, s3) = (s * s, s * s * s);
            let b1 = s - 1.5 * s2 + s3 * (2.0 / 3.0);
            let b2 = s2 - s3 * (2.0 / 3.0);
            let b4 = s3 * (2.0 / 3.0) - 0.5 * s2;
            (k[0] * b1 + (k[1] + k[2]) * b2 + k[3] * b4) * h_s
        };
        w0 + dense(s) + (w1 - w0 - dense(1.0)) * s
    }

    /// The true poses at `t0 + s h`, `s` in \[0, 1\], inside a step of `h_s` from `x0` to `x1`:
    /// the base position `p_WB` \[m\], the base attitude `q_WB` and the structure's pose (position
    /// \[m, W\] and attitude), by cubic Hermite interpolation on the step's end states and their
    /// rates (the base's world velocity `R_WB v_B`, the quaternion rate `q (0, w_B / 2)`, the
    /// structure's `q_dot = v`): error O(h^4), so a sample taken at an instant between two physics
    /// steps is as accurate as the step itself (docs/ACCURACY.md). `s = 0` and `s = 1` give the end
    /// states exactly.
    #[allow(clippy::type_complexity)]
    pub fn poses_between(
        &self,
        x0: &WorldState,
        x1: &WorldState,
        h_s: f64,
        s: f64,
    ) -> (Vector3<f64>, UnitQuaternion<f64>, Pose) {
        if s <= 0.0 {
            return (
                x0.vehicle.position_W(),
                x0.vehicle.attitude(),
                self.structure.pose_W(&x0.structure),
            );
        }
        if s >= 1.0 {
            return (
                x1.vehicle.position_W(),
                x1.vehicle.attitude(),
                self.structure.pose_W(&x1.structure),
            );
        }
        let s2 = s * s;
        let s3 = s2 * s;
        let (h00, h10, h01, h11) =
            (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, 3.0 * s2 - 2.0 * s3, s3 - s2);
        let (a, b) = (h10 * h_s, h11 * h_s);
        let (q0, mut q1) = (x0.vehicle.attitude(), x1.vehicle.attitude());
        let v_W = |q: &UnitQuaternion<f64>, x: &WorldState| {
            q * Vector3::new(x.vehicle.v[0], x.vehicle.v[1], x.vehicle.v[2])
        };
        let p = x0.vehicle.position_W() * h00
            + v_W(&q0, x0) * a
            + x1.vehicle.position_W() * h01
            + v_W(&q1, x1) * b;
        let w = |x: &WorldState| {
            Quaternion::new(0.0, x.vehicle.v[3], x.vehicle.v[4], x.vehicle.v[5]) * 0.5
        };
        let (w0, mut w1) = (w(x0), w(x1));
        let (c0, mut c1) = (*q0.quaternion(), *q1.quaternion());
        if c0.dot(&c1) < 0.0 {
            c1 = -c1;
            w1 = -w1;
            q1 = UnitQuaternion::new_unchecked(c1);
        }
        let _ = q1;
        let qc = c0 * h00 + (c0 * w0) * a + c1 * h01 + (c1 * w1) * b;
        let q = UnitQuaternion::new_normalize(qc);
        let mut st = x0.structure;
        for i in 0..st.q.len() {
            st.q[i] = x0.structure.q[i] * h00
                + x0.structure.v[i] * a
                + x1.structure.q[i] * h01
                + x1.structure.v[i] * b;
        }
        (p, q, self.structure.pose_W(&st))
    }

    /// Position of the whole-system centre of mass [m, W].
    pub fn com_W(&mut self, x: &WorldState) -> Vector3<f64> {
        self.vehicle.com_W(&x.vehicle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::try_rk4_step_into;
    use crate::structures::CartParams;
    use crate::vehicle::VehicleTangent;
    use uam_model::MAX_ROTORS;

    fn robot() -> RobotParams {
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .unwrap()
    }

    /// The default robot before a cart (default calibration) at `cart`.
    fn with_cart(cart: CartParams) -> World {
        World::new(robot(), StructureParams::Cart(cart), ContactParams::default())
    }

    fn plant() -> World {
        with_cart(CartParams { position_m: [0.82, 0.0], ..CartParams::default() })
    }

    /// The default robot hovering at (0, 0, 1) m and a default cart whose face is `depth_m` into
    /// the pad (a negative depth: a gap), with the hover state and input.
    fn hover_at_face(depth_m: f64) -> (World, VehicleState, VehicleInput) {
        let mut p = plant();
        let (v, u) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let pad = p.vehicle_mut().end_effector(&v).p_WE;
        let r = p.robot().end_effector().pad_radius_m;
        let cart = CartParams::default();
        let p = with_cart(CartParams {
            position_m: [pad.x + r - depth_m + cart.length_m / 2.0, pad.y],
            ..cart
        });
        (p, v, u)
    }

    /// An external force on the free vehicle (no contact, no floor) accelerates its centre of
    /// mass by `F / m` whatever the torque it also makes about the CoM (Newton for the whole
    /// multibody): over one 1 ms step the CoM moves `F h^2 / (2 m)` farther than without it, and
    /// over 20 ms of 20 us steps `m a` of the CoM (second differences) stays `F` plus the change
    /// of the rotors' thrust as the force's torque about the CoM turns the vehicle. A zero wrench
    /// leaves the step bit for bit as it was.
    #[test]
    fn external_force_on_the_vehicle_moves_its_com_by_f_over_m() {
        // The cart far away: the pad, 0.45 m ahead and turned by the 0.2 rad yaw, touches nothing.
        let mut p = with_cart(CartParams { position_m: [5.0, 0.0], ..CartParams::default() });
        let (v, u) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.2, &[0.0; 2]).unwrap();
        let x = p.initial_state(v);
        assert!(!p.contact_at(&x).active);
        let h = 1e-3;
        let base = p.step(&x, &u, h).unwrap();
        p.set_external(ExternalWrench::default());
        assert_eq!(p.step(&x, &u, h).unwrap(), base);
        let m = p.robot().total_mass_kg();
        let f = Vector3::new(1.5, -2.0, 3.0);
        let pushed_by = |p: &mut World, on: bool| {
            let w = if on { f } else { Vector3::zeros() };
            p.set_external(ExternalWrench { vehicle_force_W_n: w, ..ExternalWrench::default() });
        };
        pushed_by(&mut p, true);
        let pushed = p.step(&x, &u, h).unwrap();
        let d = p.com_W(&pushed) - p.com_W(&base);
        let want = f * (0.5 * h * h / m);
        assert!((d - want).norm() < 1e-6 * want.norm(), "{d:?} vs {want:?}");
        // The same over 20 ms: the pushed vehicle turns (the force acts at the base origin, off
        // the CoM), the CoM's acceleration does not notice.
        let hh = 2e-5;
        let (mut xb, mut xp) = (x, x);
        let (mut cb, mut cp) = (vec![p.com_W(&xb)], vec![p.com_W(&xp)]);
        for _ in 0..1000 {
            pushed_by(&mut p, false);
            xb = p.step(&xb, &u, hh).unwrap();
            pushed_by(&mut p, true);
            xp = p.step(&xp, &u, hh).unwrap();
            cb.push(p.com_W(&xb));
            cp.push(p.com_W(&xp));
        }
        let turned = xp.vehicle.v.fixed_rows::<3>(3).norm();
        assert!(turned > 1e-3, "the force's torque turns the vehicle: {turned} rad/s");
        // Newton: m a = F + the rotors' thrust in W + m g; the thrust turns with the vehicle (by
        // 1e-4 of F at 20 ms), so it is taken at each state. The states are those at step k.
        let rotors = p.robot().rotors().to_vec();
        let thrust_W = |x: &WorldState| {
            let s = &x.vehicle;
            s.attitude() * crate::rotor::rotor_wrench_B(&rotors, &s.rotor_speed_rad_s[..4]).0
        };
        let (mut xb, mut xp) = (x, x);
        for k in 1..1000 {
            pushed_by(&mut p, false);
            xb = p.step(&xb, &u, hh).unwrap();
            pushed_by(&mut p, true);
            xp = p.step(&xp, &u, hh).unwrap();
            if k % 250 == 1 || k == 999 {
                let acc = |c: &[Vector3<f64>]| (c[k + 1] - 2.0 * c[k] + c[k - 1]) / (hh * hh);
                let got = (acc(&cp) - acc(&cb)) * m;
                let want = f + thrust_W(&xp) - thrust_W(&xb);
                assert!(
                    (got - want).norm() < 2e-5 * f.norm(),
                    "t = {} s: m a = {got:?}, F + thrust change = {want:?}",
                    k as f64 * hh
                );
            }
        }
    }

    /// A step's later stages keep the commanded rotor speeds its first stage computed for the held
    /// input: a world that stepped under one input steps under another bit for bit as a fresh
    /// world does (in contact and free), and not as under the first.
    #[test]
    fn a_new_input_is_taken_at_the_steps_first_stage() {
        for depth in [0.002, -0.05] {
            let (mut a, v, u) = hover_at_face(depth);
            let (mut b, _, _) = hover_at_face(depth);
            let x = a.initial_state(v);
            assert_eq!(a.contact_at(&x).active, depth > 0.0);
            let mut u2 = u;
            for (k, t) in u2.rotor_thrust_cmd_n.iter_mut().take(4).enumerate() {
                *t *= 1.0 + 0.05 * (k as f64 + 1.0);
            }
            let before = a.step(&x, &u, 2e-3).unwrap();
            let got = a.step(&x, &u2, 2e-3).unwrap();
            assert_eq!(got, b.step(&x, &u2, 2e-3).unwrap(), "depth {depth}");
            assert_ne!(got, before, "depth {depth}");
            assert_eq!(a.step(&x, &u, 2e-3).unwrap(), before, "depth {depth}");
        }
    }

    /// The contact force and an external force on the structure act as one force at one point:
    /// the same sum, and the same moment about the vertical through any point.
    #[test]
    fn the_structures_resultant_keeps_force_and_vertical_moment() {
        let c = ContactResult {
            active: true,
            force_on_pad_W: Vector3::new(-12.0, 3.0, 0.5),
            contact_point_W: Vector3::new(0.6, 0.1, 0.9),
            penetration_m: 0.01,
            penetration_rate_m_s: 0.0,
            normal_force_n: 12.0,
            friction_force_W: Vector3::new(0.0, 3.0, 0.5),
        };
        let e = ExternalWrench {
            structure_force_W_n: Vector3::new(5.0, 7.0, 0.0),
            structure_point_W_m: Vector3::new(1.0, -0.3, 0.7),
            ..ExternalWrench::default()
        };
        let (f, p) = structure_resultant(&c, &e);
        assert!((f - (-c.force_on_pad_W + e.structure_force_W_n)).norm() < 1e-12);
        for o in [Vector3::zeros(), Vector3::new(1.0, 2.0, 0.0), Vector3::new(-0.4, 0.3, 5.0)] {
            let want = (c.contact_point_W - o).cross(&(-c.force_on_pad_W))
                + (e.structure_point_W_m - o).cross(&e.structure_force_W_n);
            let got = (p - o).cross(&f);
            assert!((got.z - want.z).abs() < 1e-9, "about {o:?}: {} vs {}", got.z, want.z);
        }
        // Without contact the external force acts alone, at its point.
        let off = ContactResult { active: false, ..c };
        assert_eq!(structure_resultant(&off, &e), (e.structure_force_W_n, e.structure_point_W_m));
    }

    /// Reusing the first stage's contact gives the same step, bit for bit.
    #[test]
    fn step_from_into_equals_step() {
        let (mut p, v, u) = hover_at_face(0.005);
        let mut x = p.initial_state(v);
        x.vehicle.v[0] = 0.3; // moving into the face
        let c = p.contact_at(&x);
        assert!(c.active);
        let a = p.step(&x, &u, 1e-3).unwrap();
        let mut b = x;
        p.step_from_into(&x, &c, &u, 1e-3, &mut b).unwrap();
        assert_eq!(a, b);
        // With its extras: the same step; it contains an event (the cart breaks away), so the
        // end state's contact was not computed by the step (the caller computes it).
        let (mut e, mut extras) = (x, StepExtras::default());
        p.step_from_into_with_rates(&x, &c, &u, 1e-3, &mut e, &mut extras).unwrap();
        assert_eq!(a, e);
        assert_ne!(p.mode_of(&x, &u), p.mode_of(&e, &u));
        assert_eq!(extras.end_contact, None);
    }

    /// The interpolated poses inside a step: the end states exactly at s = 0 and 1, and at the
    /// middle the state a part step reaches, far below the motion-capture noise (measured 4e-8 m
    /// and 8e-7 rad at 1 ms on a moving, rotating vehicle; a wrong rate convention gives 2e-4 rad).
    #[test]
    fn poses_between_interpolates_to_fourth_order() {
        let mut p = plant();
        let (mut v, u) =
            p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.3, &[0.0; 2]).unwrap();
        v.v[0] = 0.4;
        v.v[1] = -0.2;
        v.v[3] = 0.8;
        v.v[5] = -0.5;
        let x0 = p.initial_state(v);
        let h = 1e-3;
        let x1 = p.step(&x0, &u, h).unwrap();
        let (p0, q0, _) = p.poses_between(&x0, &x1, h, 0.0);
        assert_eq!((p0, q0), (x0.vehicle.position_W(), x0.vehicle.attitude()));
        let (p1, q1, _) = p.poses_between(&x0, &x1, h, 1.0);
        assert_eq!((p1, q1), (x1.vehicle.position_W(), x1.vehicle.attitude()));
        for s in [0.25, 0.5, 0.8] {
            let xs = p.step(&x0, &u, s * h).unwrap();
            let (ps, qs, _) = p.poses_between(&x0, &x1, h, s);
            let moved = (x1.vehicle.position_W() - x0.vehicle.position_W()).norm();
            assert!(moved > 3e-4, "the vehicle moves: {moved}");
            let (e_p, e_q) =
                ((ps - xs.vehicle.position_W()).norm(), qs.angle_to(&xs.vehicle.attitude()));
            assert!(e_p < 1e-6 && e_q < 1e-5, "s = {s}: {e_p:e} m, {e_q:e} rad");
        }
    }

    /// The body rate inside a step (the gyro's interpolation): the end states' rates exactly at
    /// s = 0 and 1, and inside a 2 ms step of a rotating vehicle whose rate changes by 0.07 rad/s
    /// (servos driving the arm, a rotor off hover; no contact) the rate 16 part steps reach,
    /// within 1e-5 rad/s (measured 3e-6; RK4's own error at the step's end is 1e-6), far below the
    /// gyro's 0.003 rad/s noise and over 100 times closer than linear interpolation (2e-3 rad/s;
    /// a wrong stage weight or a missing factor h fails).
    #[test]
    fn body_rate_between_interpolates_inside_the_step() {
        // (method, bound [rad/s]): RK4's continuous extension measured 3e-6, the quadratic on
        // Kutta's first stage 4.8e-5 (with Kutta's own end-rate error; against 16 RK4 part
        // steps); both far below the gyro's 0.003 rad/s noise and over 20 times closer than
        // linear interpolation (1.6e-3 to 2.2e-3).
        for (method, bound) in [(Method::Rk4, 1e-5), (Method::Kutta3, 7e-5)] {
            let mut p = with_cart(CartParams { position_m: [5.0, 0.0], ..CartParams::default() })
                .with_method(method);
            let (mut v, mut u) =
                p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.3, &[0.0; 2]).unwrap();
            v.v[3] = 0.8;
            v.v[5] = -0.5;
            u.joint_pos_ref_rad[0] += 0.1;
            u.joint_pos_ref_rad[1] -= 0.05;
            u.rotor_thrust_cmd_n[0] *= 1.3;
            let x0 = p.initial_state(v);
            let h = 2e-3;
            let c = p.contact_at(&x0);
            let (mut x1, mut d0) = (x0, StepExtras::default());
            p.step_from_into_with_rates(&x0, &c, &u, h, &mut x1, &mut d0).unwrap();
            assert_eq!(p.step(&x0, &u, h).unwrap(), x1, "the same step");
            assert_eq!(p.mode_of(&x0, &u), p.mode_of(&x1, &u), "no event");
            assert_eq!(d0.end_contact, Some(p.contact_at(&x1)), "the end contact, same bits");
            assert_eq!(d0.method, method);
            let k1 = p.derivative(&x0, &u).unwrap().vehicle.dv;
            assert_eq!(d0.w_dot_B_rad_s2[0], Vector3::new(k1[3], k1[4], k1[5]), "k1 at x0");
            let w = |x: &WorldState| Vector3::new(x.vehicle.v[3], x.vehicle.v[4], x.vehicle.v[5]);
            assert_eq!(World::body_rate_between(&x0, &x1, &d0, h, 0.0), w(&x0));
            assert_eq!(World::body_rate_between(&x0, &x1, &d0, h, 1.0), w(&x1));
            let changed = (w(&x1) - w(&x0)).norm();
            assert!(changed > 1e-3, "the rate changes inside the step: {changed:e} rad/s");
            // The reference: 16 RK4 part steps.
            let mut fine =
                with_cart(CartParams { position_m: [5.0, 0.0], ..CartParams::default() })
                    .with_method(Method::Rk4);
            for s in [0.25, 0.5, 0.8] {
                let mut xs = x0;
                for _ in 0..16 {
                    xs = fine.step(&xs, &u, s * h / 16.0).unwrap();
                }
                let e = (World::body_rate_between(&x0, &x1, &d0, h, s) - w(&xs)).norm();
                let e_lin = (w(&x0) * (1.0 - s) + w(&x1) * s - w(&xs)).norm();
                assert!(
                    e < bound && e < e_lin / 20.0,
                    "{}: s = {s}: {e:e} rad/s (linear {e_lin:e})",
                    method.name()
                );
            }
        }
    }

    /// A body rate that varies as a cubic in time is interpolated exactly from its end values and
    /// its stages' accelerations (`k1 = w_dot(0)`, `k2 = k3 = w_dot(h / 2)`, `k4 = w_dot(h)`).
    #[test]
    fn body_rate_between_is_exact_for_a_cubic_rate() {
        let mut p = plant();
        let (v, _) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let a = Vector3::new(0.1, -0.2, 0.3);
        let b = Vector3::new(5.0, 1.0, -2.0);
        let c = Vector3::new(-300.0, 40.0, 7.0);
        let d = Vector3::new(2.0e4, -5.0e3, 1.0e3);
        let w = |t: f64| a + b * t + c * (t * t) + d * (t * t * t);
        let w_dot = |t: f64| b + c * (2.0 * t) + d * (3.0 * t * t);
        let h = 2e-3;
        let (mut x0, mut x1) = (p.initial_state(v), p.initial_state(v));
        for i in 0..3 {
            x0.vehicle.v[3 + i] = w(0.0)[i];
            x1.vehicle.v[3 + i] = w(h)[i];
        }
        let st = StepExtras {
            w_dot_B_rad_s2: [w_dot(0.0), w_dot(h / 2.0), w_dot(h / 2.0), w_dot(h)],
            end_contact: None,
            method: Method::Rk4,
        };
        for s in [0.1, 0.5, 0.75] {
            let e = (World::body_rate_between(&x0, &x1, &st, h, s) - w(s * h)).norm();
            assert!(e < 1e-14, "s = {s}: {e:e}");
        }
    }

    /// The pad friction's zero-slip slope is inside RK4's stability interval at the default 2 ms
    /// step (docs/ACCURACY.md, "What keeps the answer the model's", c): `h lambda < 2.785` with
    /// `lambda = (mu F_n / v_eps) m_t^-1`, the pad point's tangential inverse inertia `m_t^-1` measured from the dynamics (the
    /// pad's acceleration per newton of tangential force, `J M^-1 J^T`), at 25 N (the largest
    /// normal force of the shipped runs, cart-42kg and the wall) and several arm poses. With the
    /// former `v_eps` = 0.08 m/s it is outside (2 ms steps then diverged from their 1/16 ms runs by
    /// 164 mm); the test checks both.
    #[test]
    fn pad_friction_slope_is_inside_rk4_stability_at_the_default_step() {
        const RK4_REAL_LIMIT: f64 = 2.785;
        // Kutta's RK3's interval is smaller (2.512): the slope at 25 N is inside it too, above its
        // split bound (such steps are halved, `World::step_plan`); Heun's RK2 (the default, 2)
        // takes them by the damped three-stage method.
        let kutta = Method::Kutta3.real_stability_limit();
        assert!(kutta < RK4_REAL_LIMIT);
        let h = 0.002;
        let f_n = 25.0;
        let mut p = plant();
        let link = p.robot().end_effector().link;
        let mut worst = 0.0_f64;
        for joints in [[0.0, 0.0], [0.4, -0.4], [-0.6, 0.6], [0.7, 0.0]] {
            let (v, u) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &joints).unwrap();
            let pad = p.vehicle_mut().pad_position_W(&v);
            let mut free = VehicleTangent::zero();
            p.vehicle_mut().derivative_into(&v, &u, &[], &mut free).unwrap();
            // The face's normal is x (the cart's rear face); y and z are tangential.
            for dir in [Vector3::y(), Vector3::z()] {
                let mut pushed = VehicleTangent::zero();
                let f = [ExternalForce::at_point(link, pad, dir)];
                p.vehicle_mut().derivative_into(&v, &u, &f, &mut pushed).unwrap();
                let mut dv = v;
                dv.v = pushed.dv - free.dv;
                let inv_mass = p.vehicle_mut().pad_velocity_W(&dv).dot(&dir);
                assert!(inv_mass > 1.0, "a light arm: {inv_mass} 1/kg");
                worst = worst.max(inv_mass);
            }
        }
        let mu = p.contact().friction_mu;
        let h_lambda = |v_eps: f64| h * mu * f_n / v_eps * worst;
        let now = h_lambda(p.contact().v_eps_m_s);
        assert!(now < RK4_REAL_LIMIT, "h lambda {now:.2} at v_eps {}", p.contact().v_eps_m_s);
        assert!(now < kutta, "h lambda {now:.2} against Kutta's {kutta}");
        let r3 = |z: f64| 1.0 - z + z * z / 2.0 - z.powi(3) / 6.0;
        assert!(r3(now).abs() < 1.0 && r3(kutta + 0.01).abs() > 1.0);
        assert!(h_lambda(0.08) > RK4_REAL_LIMIT, "the former 0.08 m/s: {:.2}", h_lambda(0.08));
        // RK4's amplification on the real axis: below 1 in magnitude inside the limit.
        let r = |z: f64| 1.0 - z + z * z / 2.0 - z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!(r(now).abs() < 1.0 && r(h_lambda(0.08)).abs() > 1.0);
    }

    /// A step across contact onset (the damping's jump at zero penetration) is split: one 1 ms
    /// step lands within 1e-4 m/s of 64 steps of 1/64 ms, where a plain RK4 step is far off.
    #[test]
    fn a_step_across_contact_onset_is_located() {
        // The face 0.15 mm ahead of the pad, closing at 0.3 m/s: touches half a step in.
        let (mut p, v, u) = hover_at_face(-0.00015);
        let mut x = p.initial_state(v);
        x.vehicle.v[0] = 0.3;
        assert!(!p.contact_at(&x).active);
        let h = 1e-3;
        let one = p.step(&x, &u, h).unwrap();
        assert!(p.contact_at(&one).active);
        let mut fine = x;
        for _ in 0..64 {
            fine = p.step(&fine, &u, h / 64.0).unwrap();
        }
        let mut plain = x;
        try_rk4_step_into(&x, h, &mut plain, |s, d| {
            let c = p.contact_at(s);
            p.derivative_into(s, &u, &c, d).map(|_| ())
        })
        .unwrap();
        let dv = |a: &WorldState| (a.vehicle.v[0] - fine.vehicle.v[0]).abs();
        assert!(dv(&one) < 1e-4, "located step: {:e}, plain {:e}", dv(&one), dv(&plain));
        assert!(dv(&plain) > 10.0 * dv(&one), "plain {:e}, located {:e}", dv(&plain), dv(&one));
    }

    /// A push harder than the 2 ms step's friction stability (`h lambda` past a method's
    /// interval unsplit) is stepped inside it ([`World::step_plan`]): RK4 and Kutta's RK3 in
    /// halves, Heun's RK2 by the damped three-stage step ([`Method::Damped3`]; in halves too past
    /// its own interval). On a pad pressed with about 30 N (`h lambda` about 3: one such step for
    /// Heun) and about 50 N (5: halves for every method), sliding along the face at 2 cm/s, 20
    /// steps of 2 ms land within `1e-3 v_eps` of the 1/64 ms run in the pad's tangential velocity
    /// (its friction force within 0.1 % of `mu F_n`); at 50 N, five steps in, each method's plan
    /// is more than 10 times closer to the fine run than its unsplit steps (RK4 within 1e-5
    /// m/s). Below the bound (a 10 N push) no step is split. (The bound is an upper bound of the
    /// slope, the pad's largest inverse inertia: the unsplit steps of this push do not grow
    /// without end within 20 steps; the damping itself is tested on the methods' polynomials,
    /// `integrator::tests`.)
    #[test]
    fn a_hard_push_is_stepped_inside_the_friction_stability() {
        use crate::integrator::{HEUN2, KUTTA3, try_erk_step_into};
        let h = 0.002;
        let (mut soft, v, _) = hover_at_face(0.002);
        let c_soft = soft.contact_at(&soft.initial_state(v));
        assert!(c_soft.active && c_soft.normal_force_n < 15.0, "{}", c_soft.normal_force_n);
        assert_eq!(soft.step_plan(&soft.initial_state(v), &c_soft, h), (Method::Heun2, 0));
        for (depth_m, n_min, n_max) in [(0.006, 25.0, 35.0), (0.01, 40.0, 60.0)] {
            for method in [Method::Rk4, Method::Kutta3, Method::Heun2] {
                let (p, v, u) = hover_at_face(depth_m);
                let mut p = p.with_method(method);
                let mut x = p.initial_state(v);
                x.vehicle.v[1] = 0.02; // sliding along the face at 2 cm/s
                let c = p.contact_at(&x);
                let n = c.normal_force_n;
                assert!(c.active && (n_min..n_max).contains(&n), "{n}");
                let plan = p.step_plan(&x, &c, h);
                let m = method.name();
                match (method, depth_m < 0.008) {
                    (Method::Heun2, true) => assert_eq!(plan, (Method::Damped3, 0), "{m}"),
                    (Method::Heun2, false) => assert_eq!(plan, (Method::Damped3, 1), "{m}"),
                    _ => assert!(plan.0 == method && plan.1 >= 1, "{m} at {n} N: {plan:?}"),
                }
                let slip =
                    |p: &mut World, a: &WorldState| p.vehicle_mut().pad_velocity_W(&a.vehicle).y;
                let (mut planned, mut fine, mut plain) = (x, x, Ok(x));
                for k in 1..=20 {
                    planned = p.step(&planned, &u, h).unwrap();
                    for _ in 0..64 {
                        fine = p.step(&fine, &u, h / 64.0).unwrap();
                    }
                    // The same method unsplit (or the plant's error, if it fails).
                    plain = plain.and_then(|from| {
                        let mut to = from;
                        let f = |s: &WorldState, d: &mut WorldTangent| {
                            let c = p.contact_at(s);
                            p.derivative_into(s, &u, &c, d).map(|_| ())
                        };
                        match method {
                            Method::Rk4 => try_rk4_step_into(&from, h, &mut to, f),
                            Method::Kutta3 => try_erk_step_into(&from, h, &KUTTA3, &mut to, f),
                            _ => try_erk_step_into(&from, h, &HEUN2, &mut to, f),
                        }
                        .map(|_| to)
                    });
                    // At 50 N, five steps in: the plan more than 10 times closer to the fine run
                    // than the unsplit steps (RK4 5.5e-7 against 7.2e-5 m/s, Kutta's RK3 3.3e-6
                    // against 1.3e-4, Heun's RK2 5.5e-5 against 8.9e-4).
                    if k == 5 && depth_m > 0.008 {
                        let want = slip(&mut p, &fine);
                        let e = (slip(&mut p, &planned) - want).abs();
                        if let Ok(a) = &plain {
                            let e_plain = (slip(&mut p, a) - want).abs();
                            assert!(e_plain > 10.0 * e, "{m} at {n} N: {e:e}, unsplit {e_plain:e}");
                        }
                        if method == Method::Rk4 {
                            assert!(e < 1e-5, "{m} at {n} N: {e:e}");
                        }
                    }
                }
                let want = slip(&mut p, &fine);
                let e_planned = (slip(&mut p, &planned) - want).abs();
                // The friction force's error, relative to `mu F_n` (its slope's scale `1 / v_eps`).
                let v_eps = p.contact.v_eps_m_s;
                assert!(e_planned / v_eps < 1e-3, "{m} at {n} N: {e_planned:e} m/s");
            }
        }
    }

    /// The lazy contact (the pad's velocity only when touching, from the link poses and joint
    /// rates) equals the full law on the full end-effector state (the twist recursion's pad
    /// velocity), touching or not, moving cart and vehicle: the geometry bit for bit, the forces
    /// to 1e-12 relative (the pad velocity is summed in another order).
    #[test]
    fn contact_at_equals_the_full_contact_law() {
        let mut p = plant();
        let (v, _) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.1, &[0.1, -0.2]).unwrap();
        let pad = p.vehicle_mut().end_effector(&v).p_WE;
        let r = p.robot().end_effector().pad_radius_m;
        let cart = CartParams::default();
        let mut active = 0;
        for k in 0..40 {
            let gap = -0.02 + 0.001 * k as f64; // pressed 2 cm in .. 2 cm away
            let mut p = with_cart(CartParams {
                position_m: [pad.x + r - gap + cart.length_m / 2.0, pad.y + 0.01],
                yaw_rad: 0.05,
                ..cart.clone()
            });
            let mut x = p.initial_state(v);
            x.vehicle.v[0] = 0.3;
            x.vehicle.v[4] = -0.2;
            x.vehicle.v[7] = 0.4;
            x.structure.v = [0.05, -0.01, 0.02];
            let c = p.contact_at(&x);
            let ee = p.vehicle_mut().end_effector(&x.vehicle);
            let face = p.structure().face(&x.structure);
            let v_face = p.structure().point_velocity(&x.structure, &face.project(&ee.p_WE));
            let want =
                crate::contact::pad_contact(p.contact(), &face, &ee.p_WE, &ee.v_WE, &v_face, r);
            assert_eq!(
                (c.active, c.penetration_m, c.contact_point_W),
                (want.active, want.penetration_m, want.contact_point_W),
                "gap {gap}"
            );
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
            let f = want.normal_force_n.max(1.0);
            assert!(close(c.penetration_rate_m_s, want.penetration_rate_m_s, 1.0), "gap {gap}");
            assert!(close(c.normal_force_n, want.normal_force_n, f), "gap {gap}");
            assert!((c.force_on_pad_W - want.force_on_pad_W).norm() <= 1e-12 * f, "gap {gap}");
            assert!((c.friction_force_W - want.friction_force_W).norm() <= 1e-12 * f, "gap {gap}");
            active += usize::from(c.active);
        }
        assert!(active > 5 && active < 35, "both cases covered: {active} active");
    }

    /// A stage sum written in one pass (`set_lincomb`, `set_scaled`) has the bits of the trait's
    /// `zero` then `axpy` per term, for one to five terms of dense random tangents.
    #[test]
    fn stage_sums_in_one_pass_equal_scaled_then_axpy() {
        let mut seed = 7_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let mut tangents = [WorldTangent::zero(); 5];
        for t in &mut tangents {
            for i in 0..t.vehicle.dq.len() {
                t.vehicle.dq[i] = next();
                t.vehicle.dv[i] = next() * 1e3;
            }
            for r in &mut t.vehicle.d_rotor_speed_rad_s {
                *r = next() * 1e4;
            }
            for i in 0..3 {
                t.structure.dq[i] = next();
                t.structure.dv[i] = next() * 1e-3;
            }
        }
        let coefficients = [1e-3 / 6.0, -2e-3, 2.0 / 3.0 * 2e-3, 0.5, 1e-7];
        for n in 1..=5 {
            let terms: Vec<(f64, &WorldTangent)> =
                coefficients.iter().copied().zip(&tangents).take(n).collect();
            let mut want = WorldTangent::zero();
            for (a, x) in &terms {
                want.vehicle.dq.axpy(*a, &x.vehicle.dq, 1.0);
                want.vehicle.dv.axpy(*a, &x.vehicle.dv, 1.0);
                for k in 0..MAX_ROTORS {
                    want.vehicle.d_rotor_speed_rad_s[k] += a * x.vehicle.d_rotor_speed_rad_s[k];
                }
                for i in 0..3 {
                    want.structure.dq[i] += a * x.structure.dq[i];
                    want.structure.dv[i] += a * x.structure.dv[i];
                }
            }
            let mut got = tangents[4];
            got.set_lincomb(&terms);
            assert_eq!(got, want, "{n} terms");
            let mut v = tangents[4].vehicle;
            let vt: Vec<(f64, &VehicleTangent)> =
                terms.iter().map(|(a, x)| (*a, &x.vehicle)).collect();
            v.set_lincomb(&vt);
            assert_eq!(v, want.vehicle, "{n} terms, vehicle");
            if n == 1 {
                let mut one = tangents[3];
                one.set_scaled(terms[0].0, terms[0].1);
                assert_eq!(one, want);
            }
        }
        let mut none = tangents[0];
        none.set_lincomb(&[]);
        assert_eq!(none, WorldTangent::zero());
    }

    /// The next step's first stage reuses the structure's derivative of the last step's end-state
    /// mode check: 300 steps of a push that moves the cart (contact, stick and slip, an external
    /// force on the structure part of the time, the input changing every step) are the same bits
    /// as with that reuse disabled before every step.
    #[test]
    fn reusing_the_end_states_structure_derivative_changes_no_bit() {
        let (mut a, v, mut u) = hover_at_face(0.008);
        let mut b = a.clone();
        let mut x = a.initial_state(v);
        x.vehicle.v[0] = 0.2;
        let (mut xa, mut xb) = (x, x);
        let (mut ea, mut eb) = (StepExtras::default(), StepExtras::default());
        let mut reused = 0;
        for k in 0..300 {
            u.rotor_thrust_cmd_n[0] += 1e-3 * (k as f64 * 0.7).sin();
            u.joint_pos_ref_rad[1] = 0.05 * (k as f64 * 0.05).sin();
            let w = ExternalWrench {
                structure_force_W_n: if (100..150).contains(&k) {
                    Vector3::new(3.0, 1.0, 0.0)
                } else {
                    Vector3::zeros()
                },
                structure_point_W_m: Vector3::new(1.0, 0.2, 0.9),
                ..ExternalWrench::default()
            };
            a.set_external(w);
            b.set_external(w);
            let ca = ea.end_contact.take().unwrap_or_else(|| a.contact_at(&xa));
            let cb = eb.end_contact.take().unwrap_or_else(|| b.contact_at(&xb));
            if a.end_structure.is_some_and(|e| e.state == xa.structure) {
                reused += 1;
            }
            b.end_structure = None;
            let (ya, yb) = (xa, xb);
            a.step_from_into_with_rates(&ya, &ca, &u, 2e-3, &mut xa, &mut ea).unwrap();
            b.step_from_into_with_rates(&yb, &cb, &u, 2e-3, &mut xb, &mut eb).unwrap();
            assert_eq!(xa, xb, "step {k}");
            assert_eq!(ea, eb, "step {k}");
        }
        assert!(reused > 200, "the end state's derivative was there to reuse: {reused}");
        let moved = xa.structure.q[0] - x.structure.q[0];
        assert!(moved.abs() > 1e-4 && xa.structure.v[0] != 0.0, "the cart moved {moved} m");
    }

    /// The branch-free finiteness check flags a NaN or an infinity in any single entry (vehicle
    /// configuration, velocity, rotor speeds, structure), and passes finite states, huge or tiny.
    #[test]
    fn is_finite_flags_every_entry() {
        let mut p = plant();
        let (v, _) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let x = p.initial_state(v);
        assert!(x.is_finite());
        let mut big = x;
        big.vehicle.v[0] = 1e300;
        big.structure.v[1] = -1e-310;
        assert!(big.is_finite());
        let n = x.vehicle.q.len() + x.vehicle.v.len() + x.vehicle.rotor_speed_rad_s.len() + 6;
        for i in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut y = x;
                let (nq, nv, nr) = (y.vehicle.q.len(), y.vehicle.v.len(), MAX_ROTORS);
                match i {
                    i if i < nq => y.vehicle.q[i] = bad,
                    i if i < nq + nv => y.vehicle.v[i - nq] = bad,
                    i if i < nq + nv + nr => y.vehicle.rotor_speed_rad_s[i - nq - nv] = bad,
                    i if i < nq + nv + nr + 3 => y.structure.q[i - nq - nv - nr] = bad,
                    i => y.structure.v[i - nq - nv - nr - 3] = bad,
                }
                assert!(!y.is_finite(), "entry {i} = {bad}");
            }
        }
    }

    /// A pad pressed 1 cm into the cart's face: the face pushes the pad (and the base) back along
    /// -x, and the cart receives the opposite force (it would accelerate forward if free).
    #[test]
    fn pad_pressed_into_the_cart_is_pushed_back() {
        let mut p = plant();
        let (v, u) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let pad = p.vehicle_mut().end_effector(&v).p_WE;
        let r = p.robot().end_effector().pad_radius_m;
        let cart = CartParams::default();
        // Face (the cart's rear side) 1 cm inside the pad's front surface.
        let face_x = pad.x + r - 0.01;
        let mut p =
            with_cart(CartParams { position_m: [face_x + cart.length_m / 2.0, pad.y], ..cart });
        let x = p.initial_state(v);
        let c = p.contact_at(&x);
        assert!(c.active, "{c:?}");
        let k = p.contact().stiffness_n_per_m;
        assert!(
            (c.normal_force_n - k * 0.01).abs() < 1e-6 * k,
            "F_n = k d at rest: {}",
            c.normal_force_n
        );
        assert!(c.force_on_pad_W.x < 0.0, "the face pushes the pad back along -x");
        let d = p.derivative(&x, &u).unwrap();
        assert!(d.vehicle.dv[0] < 0.0, "the base decelerates along x_B");
    }
}
