//! Ground contact: a flat floor that holds the vehicle on its landing gear (opt-in).
//!
//! The runner's plant has no ground (a run ends with a floor-crash check instead), so every existing
//! run stays bit-identical; `uam sitl` turns the floor on, since a PX4 vehicle starts disarmed on
//! the ground, takes off from it, lands on it and disarms there.
//!
//! Model: penalty contact at each landing-gear point `r_i` (fixed in B), against the plane
//! `z = height_m` of W (ENU, up is +z):
//! - penetration `d_i = height - z_i` with `p_i = p_WB + R_WB r_i`; no force while `d_i <= 0`;
//! - normal force `F_n = max(0, k d_i - c v_z,i)` (spring-damper that never pulls);
//! - friction `F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_s^2)` (regularized Coulomb, as the pad's
//!   contact in [`crate::contact`]): its power `F_t . v_t` is never positive, and a sliding foot
//!   feels `mu F_n` once it moves much faster than `v_s`.
//!
//! The forces add up to one wrench on the base (force, and torque about the base origin, in W),
//! which is what [`GroundParams::wrench`] returns and the multibody takes as one
//! [`uam_model::ExternalForce`].
//!
//! ```
//! use nalgebra::{UnitQuaternion, Vector3};
//! use uam_sim::ground::GroundParams;
//! let g = GroundParams::default();
//! // Level, 1 mm into the floor, at rest: each of the four feet pushes k * 1 mm up.
//! let z = -g.gear_points_B_m[0][2] - 0.001;
//! let w = g.wrench(&Vector3::new(0.0, 0.0, z), &UnitQuaternion::identity(), &Vector3::zeros(), &Vector3::zeros());
//! assert_eq!(w.n_contacts, 4);
//! assert!((w.force_W.z - 4.0 * g.stiffness_n_per_m * 0.001).abs() < 1e-9);
//! ```

// Frame-annotated names (`p_WB`, `R_WB`) are the house style.
#![allow(non_snake_case)]

use crate::error::{ParamError, check_range};
use nalgebra::{UnitQuaternion, Vector3};
use uam_model::ExternalForce;

/// The floor and the landing gear (read-only, validated by [`GroundParams::validate`]).
///
/// Defaults: an S500-class frame on four skid feet 0.20 m below the centre of mass, 0.15 m out on
/// each axis (a 0.30 m square, inside the 0.34 m rotor square, and below the arm's pad, which
/// hangs 0.05 m below the centre of mass at zero joint angles); 2e4 N/m per foot (a stiff rubber
/// foot: the 2.7 kg vehicle sinks about 0.33 mm at rest, and the bounce frequency
/// `sqrt(4 k / m) = 170 rad/s` stays well inside the stable range of the default 2 ms RK4 step:
/// `omega h = 0.34` against RK4's limit of about 2.8);
/// 150 N s/m per foot (about 0.7 of critical damping per foot); friction 0.6 (rubber on concrete
/// or wood), slip velocity 0.01 m/s.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundParams {
    /// Height of the floor plane \[m\] in W.
    pub height_m: f64,
    /// Landing-gear contact points \[m\] in B (FLU, about the base origin).
    pub gear_points_B_m: [[f64; 3]; 4],
    /// Normal stiffness per point \[N/m\].
    pub stiffness_n_per_m: f64,
    /// Normal damping per point \[N s/m\].
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient \[-\].
    pub friction_coefficient: f64,
    /// Regularization of friction \[m/s\].
    pub slip_velocity_m_s: f64,
}

impl Default for GroundParams {
    fn default() -> Self {
        let (a, h) = (0.15, -0.20);
        Self {
            height_m: 0.0,
            gear_points_B_m: [[a, a, h], [a, -a, h], [-a, a, h], [-a, -a, h]],
            stiffness_n_per_m: 2.0e4,
            damping_n_s_per_m: 150.0,
            friction_coefficient: 0.6,
            slip_velocity_m_s: 0.01,
        }
    }
}

/// The floor's wrench on the vehicle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundWrench {
    /// Total force \[N\] in W.
    pub force_W: Vector3<f64>,
    /// Total torque about the base origin \[N m\] in W.
    pub torque_W: Vector3<f64>,
    /// Sum of the normal forces \[N\].
    pub normal_force_n: f64,
    /// Power of the friction forces on the feet's sliding \[W\] (never positive).
    pub friction_power_w: f64,
    /// Number of feet touching the floor.
    pub n_contacts: usize,
}

impl GroundWrench {
    /// The wrench as an external force on the base (link 0), applied at the base origin `p_WB`.
    pub fn as_external_force(&self, p_WB: &Vector3<f64>) -> ExternalForce {
        ExternalForce { link: 0, point_W: *p_WB, force_W: self.force_W, torque_W: self.torque_W }
    }
}

impl GroundParams {
    /// Checks every parameter (finite, physical ranges); the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("height_m", self.height_m, -1e3, 1e3, "finite, in [-1000, 1000] m")?;
        for p in &self.gear_points_B_m {
            for &c in p {
                check_range("gear_points_B_m", c, -2.0, 2.0, "finite, in [-2, 2] m")?;
            }
        }
        check_range(
            "stiffness_n_per_m",
            self.stiffness_n_per_m,
            1e2,
            1e6,
            "finite, in [100, 1e6] N/m",
        )?;
        check_range(
            "damping_n_s_per_m",
            self.damping_n_s_per_m,
            0.0,
            1e4,
            "finite, in [0, 1e4] N s/m",
        )?;
        check_range("friction_coefficient", self.friction_coefficient, 0.0, 3.0, "in [0, 3]")?;
        check_range(
            "slip_velocity_m_s",
            self.slip_velocity_m_s,
            1e-4,
            1.0,
            "finite, in [1e-4, 1] m/s",
        )
    }

    /// The base height \[m\] at which the level vehicle just touches the floor (no load).
    pub fn touchdown_height_m(&self) -> f64 {
        let lowest = self.gear_points_B_m.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        self.height_m - lowest
    }

    /// The floor's wrench on a vehicle state's base (its pose and base twist).
    pub fn wrench_on(&self, s: &crate::vehicle::VehicleState) -> GroundWrench {
        let v = &s.v;
        self.wrench(
            &s.position_W(),
            &s.attitude(),
            &Vector3::new(v[0], v[1], v[2]),
            &Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// The floor's wrench on the base at pose `(p_WB, R_WB)` with the base twist in B (`v_B`
    /// linear, `w_B` angular), as the multibody's velocity vector holds it.
    pub fn wrench(
        &self,
        p_WB: &Vector3<f64>,
        R_WB: &UnitQuaternion<f64>,
        v_B: &Vector3<f64>,
        w_B: &Vector3<f64>,
    ) -> GroundWrench {
        let mut w = GroundWrench {
            force_W: Vector3::zeros(),
            torque_W: Vector3::zeros(),
            normal_force_n: 0.0,
            friction_power_w: 0.0,
            n_contacts: 0,
        };
        // Cheap exit: no foot can touch while the base is higher than the gear's reach.
        let reach: f64 = self
            .gear_points_B_m
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
            .fold(0.0, f64::max);
        if p_WB.z - reach > self.height_m {
            return w;
        }
        let R = R_WB.to_rotation_matrix();
        for r in &self.gear_points_B_m {
            let r_B = Vector3::new(r[0], r[1], r[2]);
            let r_W = R * r_B;
            let p = p_WB + r_W;
            let d = self.height_m - p.z;
            if d <= 0.0 {
                continue;
            }
            let v = R * (v_B + w_B.cross(&r_B));
            let f_n = (self.stiffness_n_per_m * d - self.damping_n_s_per_m * v.z).max(0.0);
            let v_t = Vector3::new(v.x, v.y, 0.0);
            let s = (v_t.norm_squared() + self.slip_velocity_m_s * self.slip_velocity_m_s).sqrt();
            let f_t = v_t * (-self.friction_coefficient * f_n / s);
            let f = Vector3::new(f_t.x, f_t.y, f_n);
            w.force_W += f;
            w.torque_W += r_W.cross(&f);
            w.normal_force_n += f_n;
            w.friction_power_w += f_t.dot(&v_t);
            w.n_contacts += 1;
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn defaults_validate_and_bad_values_name_their_field() {
        GroundParams::default().validate().unwrap();
        let bad = GroundParams { stiffness_n_per_m: f64::NAN, ..GroundParams::default() };
        assert_eq!(bad.validate().unwrap_err().field, "stiffness_n_per_m");
        let bad = GroundParams { friction_coefficient: -0.1, ..GroundParams::default() };
        assert_eq!(bad.validate().unwrap_err().field, "friction_coefficient");
    }

    #[test]
    fn no_force_above_the_floor() {
        let g = GroundParams::default();
        let z = g.touchdown_height_m() + 1e-6;
        let w = g.wrench(
            &Vector3::new(0.3, -2.0, z),
            &UnitQuaternion::identity(),
            &Vector3::new(0.0, 0.0, -1.0),
            &Vector3::zeros(),
        );
        assert_eq!(w.n_contacts, 0);
        assert_eq!(w.force_W, Vector3::zeros());
    }

    /// A foot pressed down at a corner gives the torque `r x F` that rolls and pitches the body
    /// away from it.
    #[test]
    fn one_foot_gives_the_lever_arm_torque() {
        let g = GroundParams::default();
        // Rolled 0.1 rad about x: the -y feet (right) go down.
        let q = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0);
        let z_right = |z: f64| z + (q * Vector3::new(0.15, -0.15, -0.20)).z;
        let z = g.height_m - z_right(0.0) - 0.001; // right feet 1 mm in
        let w = g.wrench(&Vector3::new(0.0, 0.0, z), &q, &Vector3::zeros(), &Vector3::zeros());
        assert_eq!(w.n_contacts, 2);
        let f = 2.0 * g.stiffness_n_per_m * 0.001;
        assert!((w.force_W.z - f).abs() < 1e-9 * f.max(1.0), "{w:?}");
        assert!(
            w.torque_W.x < 0.0,
            "pushes the right side up: negative roll torque, restoring {w:?}"
        );
        assert!(w.torque_W.y.abs() < 1e-12, "symmetric in x: {w:?}");
    }

    proptest! {
        /// Never pulls, friction never does positive work, and the force is finite, over random
        /// poses and twists near the floor.
        #[test]
        fn never_pulls_and_friction_dissipates(
            z in -0.1f64..0.4, roll in -0.5f64..0.5, pitch in -0.5f64..0.5, yaw in -3.0f64..3.0,
            vx in -3.0f64..3.0, vy in -3.0f64..3.0, vz in -3.0f64..3.0,
            wx in -5.0f64..5.0, wy in -5.0f64..5.0, wz in -5.0f64..5.0,
        ) {
            let g = GroundParams::default();
            let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
            let w = g.wrench(&Vector3::new(0.0, 0.0, z), &q, &Vector3::new(vx, vy, vz),
                &Vector3::new(wx, wy, wz));
            prop_assert!(w.force_W.z >= 0.0);
            prop_assert!(w.normal_force_n >= 0.0);
            prop_assert!(w.friction_power_w <= 0.0);
            let t = w.force_W.x.hypot(w.force_W.y);
            prop_assert!(t <= g.friction_coefficient * w.normal_force_n * (1.0 + 1e-12) + 1e-12);
            prop_assert!(w.force_W.iter().chain(w.torque_W.iter()).all(|x| x.is_finite()));
        }
    }
}
