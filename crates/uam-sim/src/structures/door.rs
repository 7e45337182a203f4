//! A hinged door: a slab rotating about a vertical hinge axis.
//!
//! Equation of motion about the hinge (opening angle `theta`, counter-clockwise about +z):
//! `I theta_ddot = ((p - p_hinge) x F)_z - k_closer theta + tau_hinge`, with `tau_hinge` Karnopp
//! stick-slip hinge friction ([`super::friction`]): break-away level `r_s T_c` (`r_s >= 1`, static
//! above sliding friction as in any real hinge) and Coulomb level `T_c` plus the viscous term
//! `b theta_dot` while moving. The hinge reacts every other force and moment.
//!
//! Geometry: the slab leaves the hinge along `u = (cos psi, sin psi, 0)`, `psi = closed_yaw + theta`.
//! The pushed face is the slab side whose outward normal is `n = u x z`, so pushing it (force
//! `-F_n n`) opens the door (`theta` grows). The face's centre is at `W / 2` along `u`, half the
//! thickness along `n`; its tangent is `u`. The pushing target is on that face at the lever arm from
//! the hinge. There is no door stop: the angle is not limited. Calibration: see [`super`].

#![allow(non_snake_case)]

use super::friction::StickSlip;
use super::section::{SectionError, finite, physics_over_defaults, positive_at_most};
use super::{StructureState, StructureStateDerivative, horizontal, moment_z};
use crate::contact::Face;
use crate::error::{ParamError, check_range};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The scenario's `[structure]` section of a door (`kind = "door"`): a hinged door, closed at the
/// start, its face towards -x; pushing along +x opens it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSection {
    /// Distance from the hinge to the contact point along the slab \[m\] (the paper: 0.95 or 0.85).
    pub lever_arm_m: f64,
    /// Hinge position on the floor, `[x, y]` in W \[m\].
    pub hinge_m: [f64; 2],
    /// Overrides of the shared calibration of this structure's physics (`[structure.physics]`):
    /// any field of [`DoorParams`] (size `width_m`, `height_m`, `thickness_m`; mass distribution
    /// `mass_kg`, `inertia_kg_m2`; hinge `hinge_friction_n_m`, `hinge_breakaway_ratio`,
    /// `hinge_viscous_n_m_s_per_rad`; closer `closer_stiffness_n_m_per_rad`; ...) except the ones
    /// set above. A locked door: `hinge_friction_n_m = 1000`, `hinge_breakaway_ratio = 3`
    /// (break-away 3000 N m, over 3 kN at a 0.95 m lever). Absent: the shared calibration (the
    /// paper's five scenarios use none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<toml::Table>,
}

impl DoorSection {
    /// The fields the section sets itself (not allowed in `physics`).
    pub const OWN: &'static [&'static str] = &["lever_arm_m", "hinge_m"];

    /// The section's own values: the lever arm in (0, 1.2] m.
    pub fn check_values(&self, errs: &mut Vec<SectionError>) {
        positive_at_most(errs, "lever_arm_m", self.lever_arm_m, 1.2, "m (the door is 1.2 m wide)");
    }

    /// Whether the geometry is finite.
    pub fn geometry_is_finite(&self) -> bool {
        finite(&self.hinge_m)
    }

    /// The shared calibration with the section's lever arm and hinge and the `physics` overrides
    /// (not validated here: [`super::StructureSection::params`] does).
    pub fn params(&self, physics: &Option<toml::Table>) -> Result<DoorParams, SectionError> {
        Ok(DoorParams {
            lever_arm_m: self.lever_arm_m,
            hinge_m: self.hinge_m,
            ..physics_over_defaults(physics, Self::OWN)?
        })
    }
}

/// Parameters of a hinged door (read-only, validated). Calibration: see [`super`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoorParams {
    /// Hinge axis position on the floor, `[x, y]` in W \[m\].
    pub hinge_m: [f64; 2],
    /// Yaw of the slab direction `u` (hinge to free edge) when closed, from +x \[rad\].
    pub closed_yaw_rad: f64,
    /// Slab width W, hinge to free edge \[m\].
    pub width_m: f64,
    /// Slab height \[m\].
    pub height_m: f64,
    /// Slab thickness \[m\]; the hinge axis is in the slab's mid-plane.
    pub thickness_m: f64,
    /// Height of the slab's lower edge above the floor \[m\].
    pub bottom_height_m: f64,
    /// Slab mass \[kg\] (kept for documentation and validation of the inertia).
    pub mass_kg: f64,
    /// Moment of inertia about the hinge axis \[kg m^2\]; between `m (W/2)^2` and `m W^2`.
    pub inertia_kg_m2: f64,
    /// Hinge Coulomb (sliding) friction `T_c` \[N m\].
    pub hinge_friction_n_m: f64,
    /// Break-away (static) hinge friction as a multiple of `T_c` (at least 1): a door at rest
    /// starts to turn once the applied hinge torque exceeds `hinge_breakaway_ratio * T_c`.
    pub hinge_breakaway_ratio: f64,
    /// Hinge viscous friction \[N m s/rad\].
    pub hinge_viscous_n_m_s_per_rad: f64,
    /// Closer spring stiffness about the closed angle \[N m/rad\] (0: no closer).
    pub closer_stiffness_n_m_per_rad: f64,
    /// Distance from the hinge axis to the pushing target along the slab \[m\] (0.95 or 0.85).
    pub lever_arm_m: f64,
    /// Height of the pushing target above the floor \[m\].
    pub push_height_m: f64,
    /// Initial opening angle \[rad\].
    pub angle_rad: f64,
    /// Half width of the stick band \[rad/s\].
    pub w_stick_rad_s: f64,
    /// Decay time constant of the residual rate while stuck \[s\].
    pub stick_time_constant_s: f64,
}

impl Default for DoorParams {
    /// The door of the paper's Fig. 5 (lever arm 0.95 m): hinge at (1.5, 0.95) m, the slab along -y
    /// when closed, so the pushing target is at (1.48, 0, 0.9) m, the face facing -x.
    fn default() -> Self {
        Self {
            hinge_m: [1.5, 0.95],
            closed_yaw_rad: -core::f64::consts::FRAC_PI_2,
            width_m: 1.2,
            height_m: 1.6,
            thickness_m: 0.04,
            bottom_height_m: 0.1,
            mass_kg: 11.0,
            inertia_kg_m2: 5.28,
            hinge_friction_n_m: 7.0,
            hinge_breakaway_ratio: 1.25,
            hinge_viscous_n_m_s_per_rad: 0.5,
            closer_stiffness_n_m_per_rad: 0.0,
            lever_arm_m: 0.95,
            push_height_m: 0.9,
            angle_rad: 0.0,
            w_stick_rad_s: 2.0e-3,
            stick_time_constant_s: 0.02,
        }
    }
}

impl DoorParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in [("hinge_m[0]", self.hinge_m[0]), ("hinge_m[1]", self.hinge_m[1])] {
            check_range(field, value, -1.0e3, 1.0e3, "finite, in [-1000, 1000] m")?;
        }
        check_range(
            "closed_yaw_rad",
            self.closed_yaw_rad,
            -10.0,
            10.0,
            "finite, in [-10, 10] rad",
        )?;
        check_range("width_m", self.width_m, 0.1, 10.0, "finite, in [0.1, 10] m")?;
        check_range("height_m", self.height_m, 0.1, 10.0, "finite, in [0.1, 10] m")?;
        check_range("thickness_m", self.thickness_m, 0.0, 0.5, "finite, in [0, 0.5] m")?;
        check_range("bottom_height_m", self.bottom_height_m, 0.0, 10.0, "finite, in [0, 10] m")?;
        check_range("mass_kg", self.mass_kg, 0.1, 1.0e3, "finite, in [0.1, 1000] kg")?;
        let w2 = self.width_m * self.width_m;
        check_range(
            "inertia_kg_m2",
            self.inertia_kg_m2,
            self.mass_kg * w2 / 4.0,
            self.mass_kg * w2,
            "finite, in [mass_kg width_m^2 / 4, mass_kg width_m^2] kg m^2 (a slab of that mass and width)",
        )?;
        check_range(
            "hinge_friction_n_m",
            self.hinge_friction_n_m,
            0.0,
            1.0e3,
            "finite, in [0, 1000] N m",
        )?;
        check_range(
            "hinge_breakaway_ratio",
            self.hinge_breakaway_ratio,
            1.0,
            3.0,
            "finite, in [1, 3] (static friction is at least the sliding friction)",
        )?;
        check_range(
            "hinge_viscous_n_m_s_per_rad",
            self.hinge_viscous_n_m_s_per_rad,
            0.0,
            1.0e3,
            "finite, in [0, 1000] N m s/rad",
        )?;
        check_range(
            "closer_stiffness_n_m_per_rad",
            self.closer_stiffness_n_m_per_rad,
            0.0,
            1.0e3,
            "finite, in [0, 1000] N m/rad",
        )?;
        check_range(
            "lever_arm_m",
            self.lever_arm_m,
            0.0,
            self.width_m,
            "finite, in [0, width_m] m",
        )?;
        check_range(
            "push_height_m",
            self.push_height_m,
            self.bottom_height_m,
            self.bottom_height_m + self.height_m,
            "finite, in [bottom_height_m, bottom_height_m + height_m] m",
        )?;
        check_range("angle_rad", self.angle_rad, -3.2, 3.2, "finite, in [-3.2, 3.2] rad")?;
        check_range(
            "w_stick_rad_s",
            self.w_stick_rad_s,
            1.0e-6,
            0.1,
            "finite, in [1e-6, 0.1] rad/s",
        )?;
        check_range(
            "stick_time_constant_s",
            self.stick_time_constant_s,
            1.0e-3,
            1.0,
            "finite, in [1e-3, 1] s (at least 0.4 physics steps; 20 recommended)",
        )
    }

    /// Break-away hinge torque `hinge_breakaway_ratio * T_c` \[N m\].
    pub fn hinge_breakaway_n_m(&self) -> f64 {
        self.hinge_breakaway_ratio * self.hinge_friction_n_m
    }

    /// At rest at the initial angle.
    pub fn initial_state(&self) -> StructureState {
        StructureState { q: [self.angle_rad, 0.0, 0.0], v: [0.0; 3] }
    }

    /// Yaw of the slab direction `u` (hinge to free edge) \[rad\].
    pub fn slab_yaw_rad(&self, s: &StructureState) -> f64 {
        self.closed_yaw_rad + s.q[0]
    }

    fn hinge_W(&self) -> Vector3<f64> {
        Vector3::new(self.hinge_m[0], self.hinge_m[1], 0.0)
    }

    /// Point on the pushed face at distance `along_m` from the hinge axis along the slab and height
    /// `height_m` above the floor.
    fn face_point_W(&self, s: &StructureState, along_m: f64, height_m: f64) -> Vector3<f64> {
        let u = horizontal(self.slab_yaw_rad(s));
        let n = u.cross(&Vector3::z());
        self.hinge_W() + u * along_m + n * (0.5 * self.thickness_m) + Vector3::z() * height_m
    }

    /// The pushed face, turning with the door.
    pub fn face(&self, s: &StructureState) -> Face {
        let u = horizontal(self.slab_yaw_rad(s));
        Face {
            center_W: self.face_point_W(
                s,
                0.5 * self.width_m,
                self.bottom_height_m + 0.5 * self.height_m,
            ),
            normal_W: u.cross(&Vector3::z()),
            tangent_W: u,
            half_width_m: 0.5 * self.width_m,
            half_height_m: 0.5 * self.height_m,
        }
    }

    /// The pushing target: the face point at the lever arm from the hinge, at `push_height_m` \[m, W\].
    pub fn push_target_W(&self, s: &StructureState) -> Vector3<f64> {
        self.face_point_W(s, self.lever_arm_m, self.push_height_m)
    }

    /// Velocity of the material point at `p_W`: `theta_dot z x (p - p_hinge)`.
    pub fn point_velocity(&self, s: &StructureState, p_W: &Vector3<f64>) -> Vector3<f64> {
        let r = p_W - self.hinge_W();
        Vector3::new(-r.y, r.x, 0.0) * s.v[0]
    }

    /// Hinge-rotation derivative under `force_W` at `point_W`.
    pub fn derivative(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> StructureStateDerivative {
        self.derivative_with_mode(s, force_W, point_W).0
    }

    /// [`Self::derivative`] and the hinge friction's mode
    /// ([`super::friction::StickSlip::force_2d_with_mode`]).
    pub fn derivative_with_mode(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> (StructureStateDerivative, u32) {
        let hinge = StickSlip {
            breakaway: self.hinge_breakaway_n_m(),
            kinetic: self.hinge_friction_n_m,
            viscous: self.hinge_viscous_n_m_s_per_rad,
            v_stick: self.w_stick_rad_s,
            tau: self.stick_time_constant_s,
            inertia: self.inertia_kg_m2,
        };
        let applied = moment_z(&(point_W - self.hinge_W()), force_W)
            - self.closer_stiffness_n_m_per_rad * s.q[0];
        let (friction, mode) = hinge.force_1d_with_mode(applied, s.v[0]);
        let d = StructureStateDerivative {
            dq: [s.v[0], 0.0, 0.0],
            dv: [(applied + friction) / self.inertia_kg_m2, 0.0, 0.0],
        };
        (d, mode)
    }

    /// Kinetic energy `I theta_dot^2 / 2` \[J\].
    pub fn kinetic_energy(&self, s: &StructureState) -> f64 {
        0.5 * self.inertia_kg_m2 * s.v[0].powi(2)
    }

    /// Energy stored in the closer spring, `k theta^2 / 2` \[J\].
    pub fn potential_energy(&self, s: &StructureState) -> f64 {
        0.5 * self.closer_stiffness_n_m_per_rad * s.q[0].powi(2)
    }
}
