//! A rolling cart: a planar rigid body (x, y, yaw) on the floor with stick-slip floor resistance.
//!
//! Equations of motion (centre of mass C, world frame W, planar):
//! `M a_C = F_h + f_floor`, `I_z yaw_ddot = ((p - p_C) x F)_z + tau_floor`, with `F_h` the
//! horizontal part of the applied force `F` at point `p`. The floor resistance is Karnopp
//! stick-slip ([`super::friction`]) with break-away `mu_s N` and rolling resistance `mu_k N + b v`
//! while moving, where the normal load `N = max(0, M g - F_z)` includes the vertical part of the
//! push. The yaw resistance uses the same levels times the friction radius `r_f`, the distance from
//! the centre to a corner caster (`r_f = sqrt(L^2 + W^2) / 2`), with `b r_f^2` as viscous term.
//! Translation and yaw resistance are independent (casters swivel). The yaw inertia is a uniform
//! box's, `I_z = M (L^2 + W^2) / 12`. Tipping is not modelled.
//!
//! The contact face is a vertical rectangle on the cart's rear side (body -x, the side facing a
//! vehicle that pushes the cart toward its +x), centred on the side's width. Calibration: see
//! [`super`].

#![allow(non_snake_case)]

use super::friction::StickSlip;
use super::section::{SectionError, finite, physics_over_defaults, positive_at_most};
use super::{GRAVITY_M_S2, StructureState, StructureStateDerivative, horizontal, moment_z};
use crate::contact::Face;
use crate::error::{ParamError, check_range};
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The scenario's `[structure]` section of a cart (`kind = "cart"`): a rolling cart on the floor,
/// its contact face on its -x side (towards the vehicle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartSection {
    /// Cart mass \[kg\] (the paper: 33 or 42).
    pub mass_kg: f64,
    /// Initial position of the cart's centre of mass on the floor, `[x, y]` in W \[m\].
    pub position_m: [f64; 2],
    /// Overrides of the shared calibration of this structure's physics (`[structure.physics]`):
    /// any field of [`CartParams`] (friction `mu_static`, `mu_rolling`, `viscous_n_s_per_m`;
    /// size `length_m`, `width_m`; face `face_center_height_m`, `face_half_width_m`,
    /// `face_half_height_m`; `yaw_rad`; stick band) except the ones set above. Absent: the shared
    /// calibration (the paper's five scenarios use none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<toml::Table>,
}

impl CartSection {
    /// The fields the section sets itself (not allowed in `physics`).
    pub const OWN: &'static [&'static str] = &["mass_kg", "position_m"];

    /// The section's own values: the mass in (0, 1000] kg.
    pub fn check_values(&self, errs: &mut Vec<SectionError>) {
        positive_at_most(errs, "mass_kg", self.mass_kg, 1000.0, "kg");
    }

    /// Whether the geometry is finite.
    pub fn geometry_is_finite(&self) -> bool {
        finite(&self.position_m)
    }

    /// The shared calibration with the section's mass and position and the `physics` overrides
    /// (not validated here: [`super::StructureSection::params`] does).
    pub fn params(&self, physics: &Option<toml::Table>) -> Result<CartParams, SectionError> {
        Ok(CartParams {
            mass_kg: self.mass_kg,
            position_m: self.position_m,
            ..physics_over_defaults(physics, Self::OWN)?
        })
    }
}

/// Parameters of a rolling cart (read-only, validated). Calibration: see [`super`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CartParams {
    /// Mass M \[kg\] (the paper: 33 or 42).
    pub mass_kg: f64,
    /// Break-away (static) floor friction coefficient mu_s \[-\].
    pub mu_static: f64,
    /// Rolling-resistance coefficient mu_k while moving \[-\].
    pub mu_rolling: f64,
    /// Viscous floor resistance b \[N s/m\].
    pub viscous_n_s_per_m: f64,
    /// Footprint length L along the body x axis (the push direction) \[m\].
    pub length_m: f64,
    /// Footprint width W along the body y axis \[m\].
    pub width_m: f64,
    /// Height of the contact face's centre above the floor \[m\].
    pub face_center_height_m: f64,
    /// Half width of the contact face (horizontal) \[m\]; at most `width_m / 2`.
    pub face_half_width_m: f64,
    /// Half height of the contact face \[m\]; the face stays above the floor.
    pub face_half_height_m: f64,
    /// Initial position of the centre of mass on the floor, `[x, y]` in W \[m\].
    pub position_m: [f64; 2],
    /// Initial yaw of the body x axis from +x \[rad\].
    pub yaw_rad: f64,
    /// Half width of the stick band, v_stick \[m/s\].
    pub v_stick_m_s: f64,
    /// Decay time constant of the residual velocity while stuck \[s\].
    pub stick_time_constant_s: f64,
    /// Gravity for the floor load \[m/s^2\]: the vehicle's (set by
    /// [`super::StructureParams::with_gravity`]), standard gravity by default; not read from files.
    #[serde(skip, default = "standard_gravity")]
    pub gravity_m_s2: f64,
}

fn standard_gravity() -> f64 {
    GRAVITY_M_S2
}

impl Default for CartParams {
    /// The 33 kg cart of the paper's Fig. 3, 2 m ahead of the origin (its face at x = 1.6 m).
    fn default() -> Self {
        Self {
            mass_kg: 33.0,
            mu_static: 0.038,
            mu_rolling: 0.028,
            viscous_n_s_per_m: 2.0,
            length_m: 0.8,
            width_m: 0.6,
            face_center_height_m: 0.9,
            face_half_width_m: 0.3,
            face_half_height_m: 0.4,
            position_m: [2.0, 0.0],
            yaw_rad: 0.0,
            v_stick_m_s: 1.0e-3,
            stick_time_constant_s: 0.02,
            gravity_m_s2: GRAVITY_M_S2,
        }
    }
}

impl CartParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("mass_kg", self.mass_kg, 0.1, 1.0e4, "finite, in [0.1, 1e4] kg")?;
        check_range("mu_static", self.mu_static, 0.0, 1.0, "finite, in [0, 1]")?;
        check_range(
            "mu_rolling",
            self.mu_rolling,
            0.0,
            self.mu_static.max(0.0),
            "finite, in [0, mu_static]",
        )?;
        check_range(
            "viscous_n_s_per_m",
            self.viscous_n_s_per_m,
            0.0,
            1.0e4,
            "finite, in [0, 1e4] N s/m",
        )?;
        check_range("length_m", self.length_m, 0.05, 20.0, "finite, in [0.05, 20] m")?;
        check_range("width_m", self.width_m, 0.05, 20.0, "finite, in [0.05, 20] m")?;
        check_range(
            "face_half_width_m",
            self.face_half_width_m,
            0.005,
            self.width_m / 2.0,
            "finite, in [0.005, width_m / 2] m",
        )?;
        check_range(
            "face_half_height_m",
            self.face_half_height_m,
            0.005,
            50.0,
            "finite, in [0.005, 50] m",
        )?;
        check_range(
            "face_center_height_m",
            self.face_center_height_m,
            self.face_half_height_m,
            100.0,
            "finite, in [face_half_height_m, 100] m (face above the floor)",
        )?;
        check_range(
            "position_m[0]",
            self.position_m[0],
            -1.0e3,
            1.0e3,
            "finite, in [-1000, 1000] m",
        )?;
        check_range(
            "position_m[1]",
            self.position_m[1],
            -1.0e3,
            1.0e3,
            "finite, in [-1000, 1000] m",
        )?;
        check_range("yaw_rad", self.yaw_rad, -10.0, 10.0, "finite, in [-10, 10] rad")?;
        check_range("v_stick_m_s", self.v_stick_m_s, 1.0e-6, 0.05, "finite, in [1e-6, 0.05] m/s")?;
        check_range(
            "stick_time_constant_s",
            self.stick_time_constant_s,
            1.0e-3,
            1.0,
            "finite, in [1e-3, 1] s (at least 0.4 physics steps; 20 recommended)",
        )
    }

    /// Yaw moment of inertia about the centre of mass, a uniform box's `M (L^2 + W^2) / 12` \[kg m^2\].
    pub fn yaw_inertia_kg_m2(&self) -> f64 {
        self.mass_kg * (self.length_m.powi(2) + self.width_m.powi(2)) / 12.0
    }

    /// Friction radius for yaw resistance, centre to corner caster \[m\].
    pub fn friction_radius_m(&self) -> f64 {
        0.5 * (self.length_m.powi(2) + self.width_m.powi(2)).sqrt()
    }

    /// Break-away force on a level floor with no vertical push, `mu_s M g` \[N\].
    pub fn breakaway_force_n(&self) -> f64 {
        self.mu_static * self.mass_kg * self.gravity_m_s2
    }

    /// Rolling resistance at speed `speed_m_s > 0` with no vertical push, `mu_k M g + b v` \[N\].
    pub fn rolling_resistance_n(&self, speed_m_s: f64) -> f64 {
        self.mu_rolling * self.mass_kg * self.gravity_m_s2 + self.viscous_n_s_per_m * speed_m_s
    }

    /// At rest at the initial pose.
    pub fn initial_state(&self) -> StructureState {
        StructureState { q: [self.position_m[0], self.position_m[1], self.yaw_rad], v: [0.0; 3] }
    }

    /// The contact face: the rear side (body -x), turning with the cart's yaw.
    #[inline]
    pub fn face(&self, s: &StructureState) -> Face {
        let x_body = body_x_axis_W(s.q[2]);
        let normal_W = -x_body;
        Face {
            center_W: Vector3::new(s.q[0], s.q[1], self.face_center_height_m)
                - x_body * (0.5 * self.length_m),
            normal_W,
            tangent_W: Vector3::z().cross(&normal_W),
            half_width_m: self.face_half_width_m,
            half_height_m: self.face_half_height_m,
        }
    }

    /// Velocity of the material point at `p_W`: `v_C + yaw_rate z x (p - p_C)` (horizontal).
    #[inline]
    pub fn point_velocity(&self, s: &StructureState, p_W: &Vector3<f64>) -> Vector3<f64> {
        let r = p_W - Vector3::new(s.q[0], s.q[1], 0.0);
        let w = s.v[2];
        Vector3::new(s.v[0] - w * r.y, s.v[1] + w * r.x, 0.0)
    }

    /// Planar rigid-body derivative under `force_W` at `point_W`, with Karnopp floor resistance.
    pub fn derivative(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> StructureStateDerivative {
        self.derivative_with_mode(s, force_W, point_W).0
    }

    /// [`Self::derivative`] and the friction modes (translation, then rotation three bits higher;
    /// [`super::friction::StickSlip::force_2d_with_mode`]).
    #[inline]
    pub fn derivative_with_mode(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> (StructureStateDerivative, u32) {
        let m = self.mass_kg;
        let i_z = self.yaw_inertia_kg_m2();
        let r_f = self.friction_radius_m();
        let load_n = (m * self.gravity_m_s2 - force_W.z).max(0.0);
        let translation = StickSlip {
            breakaway: self.mu_static * load_n,
            kinetic: self.mu_rolling * load_n,
            viscous: self.viscous_n_s_per_m,
            v_stick: self.v_stick_m_s,
            tau: self.stick_time_constant_s,
            inertia: m,
        };
        let rotation = StickSlip {
            breakaway: translation.breakaway * r_f,
            kinetic: translation.kinetic * r_f,
            viscous: self.viscous_n_s_per_m * r_f * r_f,
            v_stick: self.v_stick_m_s / r_f,
            tau: self.stick_time_constant_s,
            inertia: i_z,
        };
        let f_h = Vector2::new(force_W.x, force_W.y);
        let v = Vector2::new(s.v[0], s.v[1]);
        let (f_floor, mode_t) = translation.force_2d_with_mode(&f_h, &v);
        let torque = moment_z(&(point_W - Vector3::new(s.q[0], s.q[1], 0.0)), force_W);
        let (torque_floor, mode_r) = rotation.force_1d_with_mode(torque, s.v[2]);
        let d = StructureStateDerivative {
            dq: s.v,
            dv: [(f_h.x + f_floor.x) / m, (f_h.y + f_floor.y) / m, (torque + torque_floor) / i_z],
        };
        (d, mode_t | (mode_r << 3))
    }

    /// Kinetic energy `M |v|^2 / 2 + I_z yaw_rate^2 / 2` \[J\].
    pub fn kinetic_energy(&self, s: &StructureState) -> f64 {
        0.5 * self.mass_kg * (s.v[0].powi(2) + s.v[1].powi(2))
            + 0.5 * self.yaw_inertia_kg_m2() * s.v[2].powi(2)
    }
}

/// Below this yaw \[rad\] [`body_x_axis_W`] uses the Taylor series (truncation below 1e-19).
const SERIES_YAW_RAD: f64 = 0.05;

/// The body x axis in W at `yaw_rad`, `(cos yaw, sin yaw, 0)`: by the Taylor series for the small
/// yaws of a cart pushed straight (no trigonometric call per RK4 stage), else by `sin_cos`.
#[inline]
pub(crate) fn body_x_axis_W(yaw_rad: f64) -> Vector3<f64> {
    if yaw_rad.abs() < SERIES_YAW_RAD {
        let x = yaw_rad * yaw_rad;
        // cos = 1 - x/2 + x^2/24 - x^3/720 + x^4/40320; sin / yaw = 1 - x/6 + x^2/120 - x^3/5040 + x^4/362880.
        let c = 1.0 + x * (-0.5 + x * (1.0 / 24.0 + x * (-1.0 / 720.0 + x * (1.0 / 40320.0))));
        let s = yaw_rad
            * (1.0
                + x * (-1.0 / 6.0
                    + x * (1.0 / 120.0 + x * (-1.0 / 5040.0 + x * (1.0 / 362_880.0)))));
        Vector3::new(c, s, 0.0)
    } else {
        horizontal(yaw_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series axis equals `(cos, sin)` to round-off on both sides of the switch, is a unit
    /// vector, and the face it gives turns with the yaw as the closed form's does.
    #[test]
    fn body_x_axis_matches_cos_sin() {
        for yaw in [0.0, 1e-9, -1e-4, 0.003, -0.02, 0.049_999, -0.05, 0.05, 0.3, -2.0, 3.1] {
            let a = body_x_axis_W(yaw);
            let (s, c) = f64::sin_cos(yaw);
            assert!((a.x - c).abs() <= 2.0 * f64::EPSILON, "cos at {yaw}: {} vs {c}", a.x);
            assert!((a.y - s).abs() <= 2.0 * f64::EPSILON * s.abs().max(1e-300), "sin at {yaw}");
            assert!((a.norm() - 1.0).abs() < 4e-16 && a.z == 0.0);
        }
        let cart = CartParams::default();
        let s = StructureState { q: [1.0, 0.2, 0.01], v: [0.0; 3] };
        let f = cart.face(&s);
        let want = -Vector3::new(0.01_f64.cos(), 0.01_f64.sin(), 0.0);
        assert!((f.normal_W - want).norm() < 1e-16);
    }
}
