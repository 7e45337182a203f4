//! The movable (and immovable) structures the aerial manipulator pushes (docs/MODEL.md, "Structures").
//!
//! - [`wall`]: a static vertical face (the paper's preliminary experiment).
//! - [`cart`]: a rolling cart, a planar rigid body (x, y, yaw) on the floor with stick-slip floor
//!   resistance (the paper's Figs. 3, 4: 33 kg and 42 kg).
//! - [`door`]: a hinged door rotating about a vertical axis with hinge friction and an optional closer
//!   spring (the paper's Figs. 5, 6: lever arms 0.95 m and 0.85 m).
//! - [`box_sliding`]: a box sliding and turning on the floor (x, y, yaw) with Coulomb friction
//!   distributed over its footprint, pushed on any side (the paper's future work: a structure
//!   movable in any direction in the plane).
//!
//! Parameters ([`StructureParams`], read-only, validated once) are apart from the state
//! ([`StructureState`], fixed size, cheap to copy). The structure only gives derivatives; the runner
//! integrates it together with the vehicle in one RK4 step ([`StructureState::add_scaled`]).
//! The contact force on the structure is `-ContactResult::force_on_pad_W`, applied at
//! `ContactResult::contact_point_W`.
//!
//! # Calibration (set once here, shared by every experiment; docs/MODEL.md, "Calibration")
//! The paper gives the cart masses (33, 42 kg), the door lever arms (0.95, 0.85 m) and, from the
//! group's earlier door paper, the door's size, mass and hinge inertia. Friction is not given; it
//! is chosen from one physical argument, never fitted to a plot: a vehicle of mass `m` (the robot
//! file's, `robots/s500-2dof.toml`: 2.51 kg) tilted by `phi` pushes about `m g tan(phi)`
//! horizontally (30 deg: 14.2 N). The test `calibration_check_breakaway_tilts_from_the_robot_mass`
//! computes the tilts below from the robot file.
//! - Cart break-away `mu_s = 0.038` (estimated range 0.035-0.04): 42 kg breaks away at 15.7 N, i.e. about
//!   32.4 deg of tilt, the paper's "over 30 deg to push 42 kg" and under the attitude reference's
//!   40 deg limit; 33 kg at 12.3 N (26.5 deg).
//! - Cart rolling resistance `mu_k = 0.028` (estimated about 0.028), lower than break-away as for any
//!   caster; viscous `b = 2 N s/m`, a small speed-dependent part (0.6 N at 0.3 m/s).
//! - Door hinge Coulomb (sliding) friction 7 N m and break-away 1.25 times that, 8.75 N m (both in
//!   the estimated 4-9 N m; static above sliding friction as for the cart, whose ratio is 1.36). A
//!   door at rest breaks away at 9.2 N pushed at 0.95 m (about 20.5 deg of tilt) and 10.3 N
//!   at 0.85 m (22.7 deg), so the shorter lever needs more force, as in the paper, and the pitch
//!   reference must build up to about the 20 deg the paper quotes before the door moves; once
//!   turning it needs 7.4 N and 8.2 N. Hinge viscous 0.5 N m s/rad; closer spring off
//!   (0 N m/rad) by default.
//! - Stick bands: 1 mm/s for the cart, 2 mrad/s for the hinge, both below any motion the logs
//!   resolve; residual-velocity time constant 0.02 s (10 physics steps at the default 2 ms).
//!
//! Frames: world W is ENU with z up and the floor at z = 0; every vector here is in W.

// Frame-annotated names (`p_W`, `force_W`) are the house style (docs/MODEL.md, "Conventions").
#![allow(non_snake_case)]

pub mod box_sliding;
pub mod cart;
pub mod door;
pub mod friction;
pub mod section;
pub mod wall;

pub use box_sliding::{BoxParams, BoxSection};
pub use cart::{CartParams, CartSection};
pub use door::{DoorParams, DoorSection};
pub use section::{SectionError, StructureSection};
pub use wall::{WallParams, WallSection};

use crate::contact::Face;
use crate::error::ParamError;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::Deserialize;

/// Standard gravity \[m/s^2\]: the one definition, `uam_model::GRAVITY_M_S2`. A structure's floor
/// load uses its own `gravity_m_s2` (this by default; [`StructureParams::with_gravity`] sets it to
/// the vehicle's).
pub const GRAVITY_M_S2: f64 = uam_model::GRAVITY_M_S2;

/// Number of generalized coordinates of the largest structure (the cart: x, y, yaw).
pub const STRUCTURE_DOF: usize = 3;

/// The state of a structure: generalized positions and velocities, fixed size.
///
/// - Wall: unused (all zero).
/// - Cart: `q = [x_m, y_m, yaw_rad]` of its centre of mass (on the floor plane) in W,
///   `v = [vx_m_s, vy_m_s, yaw_rate_rad_s]` in W.
/// - Door: `q[0]` = opening angle \[rad\] (0 closed, positive opening, counter-clockwise about +z),
///   `v[0]` its rate \[rad/s\]; the other entries are unused (zero).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StructureState {
    /// Generalized positions (see the type's docs for their meaning and units).
    pub q: [f64; STRUCTURE_DOF],
    /// Generalized velocities (see the type's docs).
    pub v: [f64; STRUCTURE_DOF],
}

/// Time derivative of a [`StructureState`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StructureStateDerivative {
    /// `d q / d t`.
    pub dq: [f64; STRUCTURE_DOF],
    /// `d v / d t`.
    pub dv: [f64; STRUCTURE_DOF],
}

impl StructureState {
    /// `self + h * d`, the building block of an explicit integrator stage.
    pub fn add_scaled(&self, d: &StructureStateDerivative, h: f64) -> Self {
        let mut out = *self;
        for i in 0..STRUCTURE_DOF {
            out.q[i] += h * d.dq[i];
            out.v[i] += h * d.dv[i];
        }
        out
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.v.iter()).all(|x| x.is_finite())
    }
}

/// A structure's parameters, tagged by kind in scenario files (`kind = "cart"`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum StructureParams {
    /// A static wall.
    Wall(WallParams),
    /// A rolling cart.
    Cart(CartParams),
    /// A hinged door.
    Door(DoorParams),
    /// A box sliding on the floor.
    Box(BoxParams),
}

impl Default for StructureParams {
    fn default() -> Self {
        Self::Cart(CartParams::default())
    }
}

impl StructureParams {
    /// The same structure under gravity `g_m_s2` (the vehicle's, `VehiclePlant::gravity_m_s2`):
    /// the cart's floor load and so its friction scale with it; wall and door do not depend on it.
    pub fn with_gravity(mut self, g_m_s2: f64) -> Self {
        match &mut self {
            StructureParams::Cart(c) => c.gravity_m_s2 = g_m_s2,
            StructureParams::Box(b) => b.gravity_m_s2 = g_m_s2,
            StructureParams::Wall(_) | StructureParams::Door(_) => {}
        }
        self
    }

    /// Check every field; the error names the field (`cart.mass_kg`, ...) and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Self::Wall(p) => p.validate(),
            Self::Cart(p) => p.validate(),
            Self::Door(p) => p.validate(),
            Self::Box(p) => p.validate(),
        }
    }

    /// The state at the start of a run (cart at its initial pose at rest, door at its initial angle).
    pub fn initial_state(&self) -> StructureState {
        match self {
            Self::Wall(_) => StructureState::default(),
            Self::Cart(p) => p.initial_state(),
            Self::Door(p) => p.initial_state(),
            Self::Box(p) => p.initial_state(),
        }
    }

    /// The contact face in the current state (the door's face turns with the door).
    #[inline]
    pub fn face(&self, s: &StructureState) -> Face {
        match self {
            Self::Wall(p) => p.face(),
            Self::Cart(p) => p.face(s),
            Self::Door(p) => p.face(s),
            Self::Box(p) => p.face(s),
        }
    }

    /// The face the pad at `p_W` \[m, W\] touches or faces: the box's side the point is in front
    /// of ([`BoxParams::face_toward`]), the one face of the other kinds ([`Self::face`]).
    #[inline]
    pub fn face_toward(&self, s: &StructureState, p_W: &Vector3<f64>) -> Face {
        match self {
            Self::Box(p) => p.face_toward(s, p_W),
            _ => self.face(s),
        }
    }

    /// The point on the face the vehicle should push \[m, W\]: the wall's and cart's face centre, the
    /// door's point at the lever arm from the hinge.
    pub fn push_target_W(&self, s: &StructureState) -> Vector3<f64> {
        match self {
            Self::Wall(p) => p.face().center_W,
            Self::Cart(p) => p.face(s).center_W,
            Self::Door(p) => p.push_target_W(s),
            Self::Box(p) => p.push_target_W(s),
        }
    }

    /// Velocity of the structure's material point at `p_W` \[m/s, W\].
    #[inline]
    pub fn point_velocity(&self, s: &StructureState, p_W: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Wall(_) => Vector3::zeros(),
            Self::Cart(p) => p.point_velocity(s, p_W),
            Self::Door(p) => p.point_velocity(s, p_W),
            Self::Box(p) => p.point_velocity(s, p_W),
        }
    }

    /// State derivative under the external force `force_W` \[N\] applied at `point_W` \[m\] (the
    /// contact force on the structure, i.e. `-force_on_pad_W`, at the contact point).
    pub fn derivative(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> StructureStateDerivative {
        match self {
            Self::Wall(_) => StructureStateDerivative::default(),
            Self::Cart(p) => p.derivative(s, force_W, point_W),
            Self::Door(p) => p.derivative(s, force_W, point_W),
            Self::Box(p) => p.derivative(s, force_W, point_W),
        }
    }

    /// [`Self::derivative`] and the mode of the structure's friction law (0 for a wall; the
    /// cart's and the door's `derivative_with_mode`): a change of mode inside a physics step is an
    /// event the plant's step locates (docs/ACCURACY.md).
    #[inline]
    pub fn derivative_with_mode(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> (StructureStateDerivative, u32) {
        match self {
            Self::Wall(_) => (StructureStateDerivative::default(), 0),
            Self::Cart(p) => p.derivative_with_mode(s, force_W, point_W),
            Self::Door(p) => p.derivative_with_mode(s, force_W, point_W),
            Self::Box(p) => p.derivative_with_mode(s, force_W, point_W),
        }
    }

    /// Kinetic energy \[J\].
    pub fn kinetic_energy(&self, s: &StructureState) -> f64 {
        match self {
            Self::Wall(_) => 0.0,
            Self::Cart(p) => p.kinetic_energy(s),
            Self::Door(p) => p.kinetic_energy(s),
            Self::Box(p) => p.kinetic_energy(s),
        }
    }

    /// Potential energy stored in the structure \[J\] (the door's closer spring; zero otherwise).
    pub fn potential_energy(&self, s: &StructureState) -> f64 {
        match self {
            Self::Door(p) => p.potential_energy(s),
            Self::Wall(_) | Self::Cart(_) | Self::Box(_) => 0.0,
        }
    }

    /// Pose of the structure's body frame for motion capture and logs: position \[m, W\] and
    /// orientation (a yaw rotation) of the wall's face centre, the cart's centre of mass on the
    /// floor, or the door's hinge on the floor (yaw along the door slab, from hinge to free edge).
    pub fn pose_W(&self, s: &StructureState) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let (p, yaw) = match self {
            Self::Wall(p) => (p.face().center_W, p.normal_yaw_rad),
            Self::Cart(_) | Self::Box(_) => (Vector3::new(s.q[0], s.q[1], 0.0), s.q[2]),
            Self::Door(p) => (Vector3::new(p.hinge_m[0], p.hinge_m[1], 0.0), p.slab_yaw_rad(s)),
        };
        (p, UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
    }

    /// The state implied by a motion-capture pose of the structure's body frame (position
    /// `p_W` \[m, W\] and orientation `q_WB`, as [`StructureParams::pose_W`] gives them): cart
    /// `[x, y, yaw]`, door opening angle (the yaw from the closed slab, wrapped to (-pi, pi]),
    /// wall nothing; rates zero (the estimator differentiates).
    pub fn state_from_pose(
        &self,
        p_W: &Vector3<f64>,
        q_WB: &UnitQuaternion<f64>,
    ) -> StructureState {
        let yaw = q_WB.euler_angles().2;
        let mut s = StructureState::default();
        match self {
            Self::Wall(_) => {}
            Self::Cart(_) | Self::Box(_) => s.q = [p_W.x, p_W.y, yaw],
            Self::Door(d) => s.q[0] = wrap_angle(yaw - d.closed_yaw_rad),
        }
        s
    }

    /// The calibration constants a sweep may change (`plant.structure.<name>` of a sweep file),
    /// by name: the cart's friction, the door's mass and hinge; none for the wall.
    pub fn calibration_knobs(&mut self) -> Vec<(&'static str, &mut f64)> {
        match self {
            Self::Cart(c) => vec![
                ("mu_static", &mut c.mu_static),
                ("mu_rolling", &mut c.mu_rolling),
                ("viscous_n_s_per_m", &mut c.viscous_n_s_per_m),
            ],
            Self::Door(d) => vec![
                ("mass_kg", &mut d.mass_kg),
                ("hinge_friction_n_m", &mut d.hinge_friction_n_m),
                ("hinge_breakaway_ratio", &mut d.hinge_breakaway_ratio),
                ("hinge_viscous_n_m_s_per_rad", &mut d.hinge_viscous_n_m_s_per_rad),
                ("closer_stiffness_n_m_per_rad", &mut d.closer_stiffness_n_m_per_rad),
            ],
            Self::Box(b) => vec![
                ("mass_kg", &mut b.mass_kg),
                ("mu_static", &mut b.mu_static),
                ("mu_kinetic", &mut b.mu_kinetic),
            ],
            Self::Wall(_) => Vec::new(),
        }
    }
}

/// How a run's summary measures a structure's motion, from the pose of its body frame
/// ([`StructureParams::pose_W`]) at the start and later (`summary.json`, docs/CHANGELOG.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Motion {
    /// It does not move (a wall): no displacement in the summary.
    #[default]
    None,
    /// Translation: the horizontal distance of the body frame's origin from its start \[m\]
    /// (summary `structure_displacement_m`, `time_to_move_0p3m_s`); the cart.
    Translation,
    /// Rotation about the vertical: the body frame's yaw from its start, wrapped to (-pi, pi], in
    /// magnitude \[rad\] (summary `door_angle_deg`, in degrees, `time_to_open_15deg_s`); the door.
    Rotation,
}

impl Motion {
    /// The displacement between the poses `from` and `to`, each `[x_m, y_m, yaw_rad]` of the body
    /// frame: \[m\] for [`Motion::Translation`], \[rad\] for [`Motion::Rotation`], 0 for
    /// [`Motion::None`].
    pub fn displacement(self, from: [f64; 3], to: [f64; 3]) -> f64 {
        match self {
            Motion::None => 0.0,
            Motion::Translation => (to[0] - from[0]).hypot(to[1] - from[1]),
            Motion::Rotation => wrap_angle(to[2] - from[2]).abs(),
        }
    }
}

/// A box standing for the structure's body in figures and animations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyBox {
    /// Centre \[m, W\].
    pub center_W: Vector3<f64>,
    /// Orientation: the columns are the box's axes in W (a rotation).
    pub R_W: Matrix3<f64>,
    /// Half extents along the box's axes \[m\].
    pub half_m: Vector3<f64>,
}

/// Depth of the box drawn behind a wall's face \[m\] (drawing only: the wall is a face only in the
/// simulator).
pub const WALL_DRAWN_DEPTH_M: f64 = 0.10;

impl StructureParams {
    /// How the summary measures this structure's motion.
    pub fn motion(&self) -> Motion {
        match self {
            Self::Wall(_) => Motion::None,
            Self::Cart(_) | Self::Box(_) => Motion::Translation,
            Self::Door(_) => Motion::Rotation,
        }
    }

    /// Whether the face turns about a fixed hinge as it is pushed (the door): the controller's
    /// reference then runs the hinged variant of Algorithm 1 (`uam_control::StructureKind::Door`,
    /// docs/CONTROLLER.md), else the free-body one (`StructureKind::Cart`, also for a wall).
    pub fn is_hinged(&self) -> bool {
        matches!(self, Self::Door(_))
    }

    /// The push \[N\] at which the structure at rest starts to move, under gravity `g_m_s2`
    /// (docs/MODEL.md, "Calibration"): the cart's static floor friction `mu_s M g`; the door's
    /// break-away hinge torque plus its closer's at the initial angle, over the lever arm,
    /// `(r T_c + k theta_0) / l`; `None` for a wall (it never moves).
    pub fn breakaway_force_n(&self, g_m_s2: f64) -> Option<f64> {
        match self {
            Self::Wall(_) => None,
            Self::Cart(c) => Some(c.mu_static * c.mass_kg * g_m_s2),
            Self::Box(b) => Some(b.mu_static * b.mass_kg * g_m_s2),
            Self::Door(d) => Some(
                (d.hinge_breakaway_ratio * d.hinge_friction_n_m
                    + d.closer_stiffness_n_m_per_rad * d.angle_rad)
                    / d.lever_arm_m,
            ),
        }
    }

    /// The box drawn for the structure's body in state `s`: the wall's slab behind its face
    /// ([`WALL_DRAWN_DEPTH_M`] deep), the cart's footprint up to its face's top, the door's slab.
    pub fn body_box_W(&self, s: &StructureState) -> BodyBox {
        let z = Vector3::z();
        match self {
            Self::Wall(p) => {
                let face = p.face();
                let n = face.normal_W;
                BodyBox {
                    center_W: face.center_W - n * (0.5 * WALL_DRAWN_DEPTH_M),
                    R_W: Matrix3::from_columns(&[n, face.tangent_W, z]),
                    half_m: Vector3::new(
                        0.5 * WALL_DRAWN_DEPTH_M,
                        face.half_width_m,
                        face.half_height_m,
                    ),
                }
            }
            Self::Cart(c) => {
                let x = Vector3::new(s.q[2].cos(), s.q[2].sin(), 0.0);
                let top = c.face_center_height_m + c.face_half_height_m;
                BodyBox {
                    center_W: Vector3::new(s.q[0], s.q[1], 0.5 * top),
                    R_W: Matrix3::from_columns(&[x, z.cross(&x), z]),
                    half_m: Vector3::new(0.5 * c.length_m, 0.5 * c.width_m, 0.5 * top),
                }
            }
            Self::Box(b) => {
                let x = horizontal(s.q[2]);
                BodyBox {
                    center_W: Vector3::new(s.q[0], s.q[1], 0.5 * b.height_m),
                    R_W: Matrix3::from_columns(&[x, z.cross(&x), z]),
                    half_m: Vector3::new(0.5 * b.length_m, 0.5 * b.width_m, 0.5 * b.height_m),
                }
            }
            Self::Door(d) => {
                let yaw = d.slab_yaw_rad(s);
                let u = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
                let hinge = Vector3::new(d.hinge_m[0], d.hinge_m[1], 0.0);
                BodyBox {
                    center_W: hinge
                        + u * (0.5 * d.width_m)
                        + z * (d.bottom_height_m + 0.5 * d.height_m),
                    R_W: Matrix3::from_columns(&[u, z.cross(&u), z]),
                    half_m: Vector3::new(0.5 * d.width_m, 0.5 * d.thickness_m, 0.5 * d.height_m),
                }
            }
        }
    }
}

/// Wraps an angle to (-pi, pi].
fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a - t * (a / t).round();
    if r <= -std::f64::consts::PI { r + t } else { r }
}

/// Horizontal unit vector at `yaw_rad` from +x.
pub(crate) fn horizontal(yaw_rad: f64) -> Vector3<f64> {
    let (s, c) = uam_model::sin_cos(yaw_rad);
    Vector3::new(c, s, 0.0)
}

/// z-component of `r x f` (the planar moment).
pub(crate) fn moment_z(r: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
    r.x * f.y - r.y * f.x
}
