//! A sliding box: a planar rigid body (x, y, yaw) on the floor with Coulomb friction distributed
//! over its footprint, pushed on any of its four vertical sides.
//!
//! Equations of motion (centre of mass C, world frame W, planar):
//! `M a_C = F_h + F_floor`, `I_z yaw_ddot = ((p - p_C) x F)_z + tau_floor`, with `F_h` the
//! horizontal part of the applied force `F` at point `p` and `I_z = M (L^2 + W^2) / 12` (a uniform
//! box). The normal load `N = max(0, M g - F_z)` is spread uniformly over the footprint `L x W`,
//! discretized as a patch of `patch_nx x patch_ny` points at the centres of equal cells, each with
//! `N / (nx ny)` (the pressure distribution of the quasi-static pushing literature: M. T. Mason,
//! "Mechanics and planning of manipulator pushing operations", IJRR 1986; S. Goyal, A. Ruina,
//! J. Papadopoulos, "Planar sliding with dry friction", Wear 1991).
//!
//! Friction, stick-slip as the cart's and the door's ([`super::friction`], Karnopp), in the
//! generalized velocity `nu = (v_x, v_y, rho yaw_rate)` with `rho` the patch's mean distance of
//! its points from the centre (the friction radius: a patch spinning about its centre feels the
//! torque `mu N rho`), and the wrench `w = (F_x, F_y, tau / rho)` (so `w . nu` is the power):
//! - **Slip** (`|nu| >= v_stick`): every patch point `i` at `r_i` from C moves at
//!   `v_i = v_C + yaw_rate z x r_i` and feels `-mu_k N_i v_i / |v_i|` (Coulomb, kinetic); the sum of
//!   these forces and of their moments about C is the floor's wrench. This is the exact Coulomb
//!   law of the discretized patch: its friction force, torque and centre of rotation under a push
//!   are those of the literature's limit surface for that patch.
//! - **Stick band** (`|nu| < v_stick`): the floor holds the box with the wrench that cancels the
//!   applied one and lets the residual motion decay with time constant `tau`, as the cart's,
//!   limited to the static limit surface, here its ellipsoidal approximation (S. H. Lee,
//!   M. R. Cutkosky, "Fixture planning with friction", 1991; R. D. Howe, M. R. Cutkosky, "Practical
//!   force-motion models for sliding manipulation", IJRR 1996): `|F|^2 / (mu_s N)^2 +
//!   tau^2 / (mu_s N rho)^2 <= 1`, a sphere of radius `mu_s N` in the scaled wrench. The
//!   ellipsoid is exact for a pure force and a pure torque (break-away at `mu_s N` and at
//!   `mu_s N rho`); once the box breaks away, the slip law (the exact patch) takes over.
//!
//! Tipping is not modelled: the box stays flat on the floor (pushed at height `h_p`, a box tips
//! once `F h_p > M g L / 2`; the defaults need over 21 N at 0.9 m, beyond what the vehicle pushes).
//!
//! Faces: the four vertical sides, numbered 0 rear (body -x, facing a vehicle that pushes along
//! +x), 1 right (-y), 2 front (+x), 3 left (+y). The contact face is the one the pad is in front
//! of ([`BoxParams::face_toward`]: the largest signed distance of the pad from a side's plane).
//!
//! Calibration (this module's defaults, not from the paper: the box is the paper's future work):
//! a 5 kg box 0.8 m x 0.6 m x 1.0 m tall on a floor with `mu_s = 0.2`, `mu_k = 0.15` (cardboard or
//! a plastic crate on a smooth floor, static above kinetic as for any dry contact): it breaks away
//! at 9.8 N, about 21.7 deg of the robot file's vehicle's tilt (`m g tan(phi)`, 2.51 kg), and
//! slides at 7.4 N, both under the push budget at the 40 deg tilt limit (about 17.9 N). Stick band
//! 1 mm/s and residual time constant 0.02 s, as the cart's. Patch 12 x 9 points: its friction
//! radius is within 0.4 % of the continuous rectangle's (the test
//! `box_friction_torque_of_a_spinning_patch_is_the_closed_form`).

#![allow(non_snake_case)]

use super::section::{SectionError, finite, physics_over_defaults, positive_at_most};
use super::{GRAVITY_M_S2, StructureState, StructureStateDerivative, horizontal, moment_z};
use crate::contact::Face;
use crate::error::{ParamError, check_range};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The scenario's `[structure]` section of a sliding box (`kind = "box"`): a box on the floor
/// that slides and turns in the plane, pushed on any side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    /// Box mass \[kg\].
    pub mass_kg: f64,
    /// Initial position of the box's centre on the floor, `[x, y]` in W \[m\].
    pub position_m: [f64; 2],
    /// Overrides of the shared calibration (`[structure.physics]`): any field of [`BoxParams`]
    /// (friction `mu_static`, `mu_kinetic`; size `length_m`, `width_m`, `height_m`; `yaw_rad`;
    /// `push_height_m`; patch `patch_nx`, `patch_ny`; stick band) except the ones set above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<toml::Table>,
}

impl BoxSection {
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
    pub fn params(&self, physics: &Option<toml::Table>) -> Result<BoxParams, SectionError> {
        Ok(BoxParams {
            mass_kg: self.mass_kg,
            position_m: self.position_m,
            ..physics_over_defaults(physics, Self::OWN)?
        })
    }
}

/// Largest number of patch points along one side.
pub const MAX_PATCH_POINTS: u32 = 64;

/// Parameters of a sliding box (read-only, validated). Calibration: see the module.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoxParams {
    /// Mass M \[kg\].
    pub mass_kg: f64,
    /// Static (break-away) floor friction coefficient mu_s \[-\].
    pub mu_static: f64,
    /// Kinetic (sliding) floor friction coefficient mu_k \[-\], at most mu_s.
    pub mu_kinetic: f64,
    /// Footprint length L along the body x axis \[m\].
    pub length_m: f64,
    /// Footprint width W along the body y axis \[m\].
    pub width_m: f64,
    /// Height of the box (its sides are the contact faces, floor to top) \[m\].
    pub height_m: f64,
    /// Height above the floor of the point the vehicle pushes \[m\], in (0, height_m).
    pub push_height_m: f64,
    /// Initial position of the centre on the floor, `[x, y]` in W \[m\].
    pub position_m: [f64; 2],
    /// Initial yaw of the body x axis from +x \[rad\].
    pub yaw_rad: f64,
    /// Patch points along the length (body x).
    pub patch_nx: u32,
    /// Patch points along the width (body y).
    pub patch_ny: u32,
    /// Half width of the stick band in the generalized speed `|(v, rho yaw_rate)|` \[m/s\].
    pub v_stick_m_s: f64,
    /// Decay time constant of the residual motion while stuck \[s\].
    pub stick_time_constant_s: f64,
    /// Gravity for the floor load \[m/s^2\]: the vehicle's (set by
    /// [`super::StructureParams::with_gravity`]), standard gravity by default; not read from files.
    #[serde(skip, default = "standard_gravity")]
    pub gravity_m_s2: f64,
}

fn standard_gravity() -> f64 {
    GRAVITY_M_S2
}

impl Default for BoxParams {
    /// A 5 kg box 0.8 x 0.6 x 1.0 m, 2 m ahead of the origin (its rear side at x = 1.6 m).
    fn default() -> Self {
        Self {
            mass_kg: 5.0,
            mu_static: 0.17,
            mu_kinetic: 0.15,
            length_m: 0.8,
            width_m: 0.6,
            height_m: 1.0,
            push_height_m: 0.9,
            position_m: [2.0, 0.0],
            yaw_rad: 0.0,
            patch_nx: 12,
            patch_ny: 9,
            v_stick_m_s: 1.0e-3,
            stick_time_constant_s: 0.02,
            gravity_m_s2: GRAVITY_M_S2,
        }
    }
}

/// Friction modes of the box (logged as the structure's mode bits): slipping, stuck (holding),
/// stuck at the break-away limit (flag), stuck with the holding wrench's part along the motion
/// removed.
pub const MODE_SLIP: u32 = super::friction::MODE_SLIP;
/// See [`MODE_SLIP`].
pub const MODE_STICK: u32 = super::friction::MODE_STICK;
/// See [`MODE_SLIP`].
pub const MODE_BREAKAWAY: u32 = super::friction::MODE_BREAKAWAY;
/// See [`MODE_SLIP`].
pub const MODE_STICK_BRAKED: u32 = super::friction::MODE_STICK_BRAKED;

impl BoxParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("mass_kg", self.mass_kg, 0.1, 1.0e4, "finite, in [0.1, 1e4] kg")?;
        check_range("mu_static", self.mu_static, 0.0, 2.0, "finite, in [0, 2]")?;
        check_range(
            "mu_kinetic",
            self.mu_kinetic,
            0.0,
            self.mu_static.max(0.0),
            "finite, in [0, mu_static]",
        )?;
        check_range("length_m", self.length_m, 0.05, 20.0, "finite, in [0.05, 20] m")?;
        check_range("width_m", self.width_m, 0.05, 20.0, "finite, in [0.05, 20] m")?;
        check_range("height_m", self.height_m, 0.05, 20.0, "finite, in [0.05, 20] m")?;
        check_range(
            "push_height_m",
            self.push_height_m,
            0.01,
            self.height_m - 0.01,
            "finite, in [0.01, height_m - 0.01] m",
        )?;
        for (f, v) in [("position_m[0]", self.position_m[0]), ("position_m[1]", self.position_m[1])]
        {
            check_range(f, v, -1.0e3, 1.0e3, "finite, in [-1000, 1000] m")?;
        }
        check_range("yaw_rad", self.yaw_rad, -10.0, 10.0, "finite, in [-10, 10] rad")?;
        let max = f64::from(MAX_PATCH_POINTS);
        check_range("patch_nx", f64::from(self.patch_nx), 1.0, max, "an integer in [1, 64]")?;
        check_range("patch_ny", f64::from(self.patch_ny), 1.0, max, "an integer in [1, 64]")?;
        check_range("v_stick_m_s", self.v_stick_m_s, 1.0e-6, 0.05, "finite, in [1e-6, 0.05] m/s")?;
        check_range(
            "stick_time_constant_s",
            self.stick_time_constant_s,
            1.0e-3,
            1.0,
            "finite, in [1e-3, 1] s (at least 0.4 physics steps; 20 recommended)",
        )
    }

    /// Yaw moment of inertia about the centre, a uniform box's `M (L^2 + W^2) / 12` \[kg m^2\].
    pub fn yaw_inertia_kg_m2(&self) -> f64 {
        self.mass_kg * (self.length_m.powi(2) + self.width_m.powi(2)) / 12.0
    }

    /// The patch point `(i, j)` in the body frame \[m\]: the centre of cell `(i, j)` of the
    /// footprint divided into `patch_nx x patch_ny` equal cells.
    pub fn patch_point_B(&self, i: u32, j: u32) -> [f64; 2] {
        let (nx, ny) = (f64::from(self.patch_nx), f64::from(self.patch_ny));
        [
            ((f64::from(i) + 0.5) / nx - 0.5) * self.length_m,
            ((f64::from(j) + 0.5) / ny - 0.5) * self.width_m,
        ]
    }

    /// Friction radius rho \[m\]: the mean distance of the patch points from the centre (the
    /// torque of the patch spinning about its centre is `mu N rho`).
    pub fn friction_radius_m(&self) -> f64 {
        let mut sum = 0.0;
        for i in 0..self.patch_nx {
            for j in 0..self.patch_ny {
                let r = self.patch_point_B(i, j);
                sum += r[0].hypot(r[1]);
            }
        }
        sum / f64::from(self.patch_nx * self.patch_ny)
    }

    /// Break-away force on a level floor with no vertical push, `mu_s M g` \[N\].
    pub fn breakaway_force_n(&self) -> f64 {
        self.mu_static * self.mass_kg * self.gravity_m_s2
    }

    /// At rest at the initial pose.
    pub fn initial_state(&self) -> StructureState {
        StructureState { q: [self.position_m[0], self.position_m[1], self.yaw_rad], v: [0.0; 3] }
    }

    /// Side `k` (0 rear, 1 right, 2 front, 3 left; taken modulo 4) in state `s`: the vertical
    /// rectangle from the floor to the top, its outward normal at yaw `yaw + pi + k pi / 2`.
    pub fn side(&self, s: &StructureState, k: usize) -> Face {
        let k = k % 4;
        let yaw_n = s.q[2] + core::f64::consts::PI + k as f64 * core::f64::consts::FRAC_PI_2;
        let normal_W = horizontal(yaw_n);
        let (depth, half_width) = if k.is_multiple_of(2) {
            (0.5 * self.length_m, 0.5 * self.width_m)
        } else {
            (0.5 * self.width_m, 0.5 * self.length_m)
        };
        Face {
            center_W: Vector3::new(s.q[0], s.q[1], 0.5 * self.height_m) + normal_W * depth,
            normal_W,
            tangent_W: Vector3::z().cross(&normal_W),
            half_width_m: half_width,
            half_height_m: 0.5 * self.height_m,
        }
    }

    /// The default contact face: the rear side (body -x).
    pub fn face(&self, s: &StructureState) -> Face {
        self.side(s, 0)
    }

    /// The side the point `p_W` is in front of: the largest signed distance from a side's plane
    /// (for a point outside the box, the side it faces; at a corner, the nearer plane's).
    pub fn face_toward(&self, s: &StructureState, p_W: &Vector3<f64>) -> Face {
        (1..4).map(|k| self.side(s, k)).fold(self.side(s, 0), |best, f| {
            if f.signed_distance_m(p_W) > best.signed_distance_m(p_W) { f } else { best }
        })
    }

    /// The point the vehicle pushes by default: the rear side's centre at `push_height_m`.
    pub fn push_target_W(&self, s: &StructureState) -> Vector3<f64> {
        let f = self.face(s);
        Vector3::new(f.center_W.x, f.center_W.y, self.push_height_m)
    }

    /// Velocity of the material point at `p_W`: `v_C + yaw_rate z x (p - p_C)` (horizontal).
    pub fn point_velocity(&self, s: &StructureState, p_W: &Vector3<f64>) -> Vector3<f64> {
        let r = p_W - Vector3::new(s.q[0], s.q[1], 0.0);
        let w = s.v[2];
        Vector3::new(s.v[0] - w * r.y, s.v[1] + w * r.x, 0.0)
    }

    /// The floor's Coulomb wrench on the slipping patch under the normal load `load_n` \[N\] with
    /// coefficient `mu`: `(F_x, F_y)` in W \[N\] and the moment about the centre \[N m\]. A patch point
    /// at rest (the centre of rotation exactly on it) feels no force.
    pub fn patch_wrench(&self, s: &StructureState, mu: f64, load_n: f64) -> ([f64; 2], f64) {
        let (sn, cs) = s.q[2].sin_cos();
        // Velocity of the centre and the rate in the body frame.
        let (vx, vy) = (cs * s.v[0] + sn * s.v[1], -sn * s.v[0] + cs * s.v[1]);
        let w = s.v[2];
        let f_i = mu * load_n / f64::from(self.patch_nx * self.patch_ny);
        let (mut fx, mut fy, mut tau) = (0.0, 0.0, 0.0);
        for i in 0..self.patch_nx {
            for j in 0..self.patch_ny {
                let r = self.patch_point_B(i, j);
                let (ux, uy) = (vx - w * r[1], vy + w * r[0]);
                let speed = ux.hypot(uy);
                if speed > 0.0 {
                    let (gx, gy) = (-f_i * ux / speed, -f_i * uy / speed);
                    fx += gx;
                    fy += gy;
                    tau += r[0] * gy - r[1] * gx;
                }
            }
        }
        ([cs * fx - sn * fy, sn * fx + cs * fy], tau)
    }

    /// Planar rigid-body derivative under `force_W` at `point_W`, with the floor's stick-slip
    /// friction (module docs).
    pub fn derivative(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> StructureStateDerivative {
        self.derivative_with_mode(s, force_W, point_W).0
    }

    /// The floor's wrench `(F_x, F_y, tau)` \[N, N, N m\] under the applied horizontal force
    /// `(f_x, f_y)` and moment `tau_applied` about the centre, with the normal load `load_n`, and
    /// its mode ([`MODE_SLIP`], ...).
    pub fn floor_wrench(
        &self,
        s: &StructureState,
        applied: [f64; 3],
        load_n: f64,
    ) -> ([f64; 3], u32) {
        let rho = self.friction_radius_m();
        let nu = Vector3::new(s.v[0], s.v[1], rho * s.v[2]);
        if nu.norm() >= self.v_stick_m_s {
            let (f, tau) = self.patch_wrench(s, self.mu_kinetic, load_n);
            return ([f[0], f[1], tau], MODE_SLIP);
        }
        // Karnopp's stick band in the scaled wrench (F_x, F_y, tau / rho), generalized mass
        // diag(M, M, I_z / rho^2).
        let m_gen =
            Vector3::new(self.mass_kg, self.mass_kg, self.yaw_inertia_kg_m2() / (rho * rho));
        let tau_s = self.stick_time_constant_s;
        let mut w = -Vector3::new(applied[0], applied[1], applied[2] / rho)
            - m_gen.component_mul(&nu) / tau_s;
        let along = w.dot(&nu);
        let nu2 = nu.norm_squared();
        let mut mode = MODE_STICK;
        // (`nu2` can underflow to zero while `along` does not, for a residual motion decayed to
        // 1e-250 m/s: then there is nothing to remove.)
        if along > 0.0 && nu2 > f64::MIN_POSITIVE {
            w -= nu * (along / nu2);
            mode = MODE_STICK_BRAKED;
        }
        let limit = self.mu_static * load_n;
        let magnitude = w.norm();
        if magnitude > limit {
            w *= limit / magnitude;
            mode |= MODE_BREAKAWAY;
        }
        ([w.x, w.y, w.z * rho], mode)
    }

    /// [`Self::derivative`] and the friction mode.
    pub fn derivative_with_mode(
        &self,
        s: &StructureState,
        force_W: &Vector3<f64>,
        point_W: &Vector3<f64>,
    ) -> (StructureStateDerivative, u32) {
        let m = self.mass_kg;
        let load_n = (m * self.gravity_m_s2 - force_W.z).max(0.0);
        let torque = moment_z(&(point_W - Vector3::new(s.q[0], s.q[1], 0.0)), force_W);
        let (w, mode) = self.floor_wrench(s, [force_W.x, force_W.y, torque], load_n);
        let d = StructureStateDerivative {
            dq: s.v,
            dv: [
                (force_W.x + w[0]) / m,
                (force_W.y + w[1]) / m,
                (torque + w[2]) / self.yaw_inertia_kg_m2(),
            ],
        };
        (d, mode)
    }

    /// Kinetic energy `M |v|^2 / 2 + I_z yaw_rate^2 / 2` \[J\].
    pub fn kinetic_energy(&self, s: &StructureState) -> f64 {
        0.5 * self.mass_kg * (s.v[0].powi(2) + s.v[1].powi(2))
            + 0.5 * self.yaw_inertia_kg_m2() * s.v[2].powi(2)
    }
}
