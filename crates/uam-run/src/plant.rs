//! The plant the runner integrates: the vehicle (`uam_sim::vehicle`, multibody + rotor speeds) and
//! the structure together, with the pad-on-face contact force computed inside the derivative (equal
//! and opposite on the structure, at the contact point), so one RK4 (RKMK4) step sees one smooth
//! right-hand side (`uam_sim::integrator`).
//!
//! Inputs are held over a step (zero-order hold): rotor thrust commands and servo references.

#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_model::ExternalForce;
use uam_sim::contact::{ContactParams, ContactResult, pad_contact_with};
use uam_sim::integrator::{LieState, Tangent, try_rk4_step_into};
use uam_sim::structures::{StructureParams, StructureState, StructureStateDerivative};
use uam_sim::vehicle::{PlantError, VehicleInput, VehiclePlant, VehicleState, VehicleTangent};

/// Vehicle and structure state, stepped together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// The aerial manipulator.
    pub vehicle: VehicleState,
    /// The structure.
    pub structure: StructureState,
}

/// Tangent of a [`PlantState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantTangent {
    /// Vehicle part.
    pub vehicle: VehicleTangent,
    /// Structure part.
    pub structure: StructureStateDerivative,
}

impl Tangent for PlantTangent {
    fn zero() -> Self {
        Self { vehicle: VehicleTangent::zero(), structure: StructureStateDerivative::default() }
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.vehicle.axpy(a, &x.vehicle);
        for i in 0..self.structure.dq.len() {
            self.structure.dq[i] += a * x.structure.dq[i];
            self.structure.dv[i] += a * x.structure.dv[i];
        }
    }
}

impl LieState for PlantState {
    type Tangent = PlantTangent;
    #[inline]
    fn retract(&self, d: &PlantTangent) -> Self {
        let mut out = *self;
        self.retract_into(d, &mut out);
        out
    }
    #[inline]
    fn retract_into(&self, d: &PlantTangent, out: &mut Self) {
        self.vehicle.retract_into(&d.vehicle, &mut out.vehicle);
        for i in 0..self.structure.q.len() {
            out.structure.q[i] = self.structure.q[i] + d.structure.dq[i];
            out.structure.v[i] = self.structure.v[i] + d.structure.dv[i];
        }
    }
    #[inline]
    fn dexp_inv(theta: &PlantTangent, rate: &PlantTangent) -> PlantTangent {
        let mut r = *rate;
        Self::dexp_inv_in_place(theta, &mut r);
        r
    }
    #[inline]
    fn dexp_inv_in_place(theta: &PlantTangent, rate: &mut PlantTangent) {
        VehicleState::dexp_inv_in_place(&theta.vehicle, &mut rate.vehicle);
    }
}

impl PlantState {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        // As the vehicle's check: `x * 0` is 0 for finite `x`, NaN otherwise.
        let s = &self.structure;
        let sum = s.q.iter().chain(s.v.iter()).fold(0.0, |a, x| a + x * 0.0);
        self.vehicle.is_finite() && sum == 0.0
    }
}

/// The composed plant: vehicle, structure, contact law (read-only parameters; the vehicle holds
/// its multibody workspace).
#[derive(Debug, Clone)]
pub struct Plant {
    /// The robot (true model; the same as the vehicle plant's).
    pub robot: uam_model::RobotParams,
    /// The vehicle plant (true robot model).
    pub vehicle: VehiclePlant,
    /// The structure.
    pub structure: StructureParams,
    /// The contact law.
    pub contact: ContactParams,
    /// The floor under the landing gear (`uam_sim::ground`); `None` (the runner's default) keeps
    /// the plant without ground, bit for bit as before.
    pub ground: Option<uam_sim::ground::GroundParams>,
}

impl Plant {
    /// The contact at a state (pad against the structure's face).
    pub fn contact_at(&mut self, x: &PlantState) -> ContactResult {
        // The velocity kinematics only when the pad touches the face.
        let p_WE = self.vehicle.pad_position_W(&x.vehicle);
        let face = self.structure.face(&x.structure);
        let pad_r = self.vehicle.robot().end_effector().pad_radius_m;
        pad_contact_with(&self.contact, &face, &p_WE, pad_r, |contact_point_W| {
            let v_WE = self.vehicle.pad_velocity_W(&x.vehicle);
            (v_WE, self.structure.point_velocity(&x.structure, contact_point_W))
        })
    }

    /// The state derivative under held input `u`, contact included.
    pub fn derivative(
        &mut self,
        x: &PlantState,
        u: &VehicleInput,
    ) -> Result<PlantTangent, PlantError> {
        let c = self.contact_at(x);
        self.derivative_with_contact(x, u, &c)
    }

    /// The state derivative with the contact at `x` already computed (by [`Plant::contact_at`]).
    pub fn derivative_with_contact(
        &mut self,
        x: &PlantState,
        u: &VehicleInput,
        c: &ContactResult,
    ) -> Result<PlantTangent, PlantError> {
        let mut d = PlantTangent::zero();
        self.derivative_into(x, u, c, &mut d)?;
        Ok(d)
    }

    /// [`Plant::derivative_with_contact`] written into `d` (every entry; on error unspecified).
    #[inline]
    fn derivative_into(
        &mut self,
        x: &PlantState,
        u: &VehicleInput,
        c: &ContactResult,
        d: &mut PlantTangent,
    ) -> Result<(), PlantError> {
        let link = self.vehicle.robot().end_effector().link;
        let ext = [ExternalForce::at_point(link, c.contact_point_W, c.force_on_pad_W)];
        let n_ext = usize::from(c.active);
        if let Some(g) = &self.ground {
            let ext = [ext[0], g.wrench_on(&x.vehicle).as_external_force(&x.vehicle.position_W())];
            let ext = if c.active { &ext[..] } else { &ext[1..] };
            self.vehicle.derivative_into(&x.vehicle, u, ext, &mut d.vehicle)?;
        } else {
            self.vehicle.derivative_into(&x.vehicle, u, &ext[..n_ext], &mut d.vehicle)?;
        }
        d.structure =
            self.structure.derivative(&x.structure, &(-c.force_on_pad_W), &c.contact_point_W);
        Ok(())
    }

    /// One RK4 step of `dt_s` under held input `u`.
    pub fn step(
        &mut self,
        x: &PlantState,
        u: &VehicleInput,
        dt_s: f64,
    ) -> Result<PlantState, PlantError> {
        let mut out = *x;
        try_rk4_step_into(x, dt_s, &mut out, |s, d| {
            let c = self.contact_at(s);
            self.derivative_into(s, u, &c, d)
        })?;
        Ok(out)
    }

    /// One RK4 step of `dt_s` from `x`, whose contact `c_x` the caller already computed (it is
    /// reused for the first stage instead of being computed again).
    pub fn step_from(
        &mut self,
        x: &PlantState,
        c_x: &ContactResult,
        u: &VehicleInput,
        dt_s: f64,
    ) -> Result<PlantState, PlantError> {
        let mut out = *x;
        self.step_from_into(x, c_x, u, dt_s, &mut out)?;
        Ok(out)
    }

    /// [`Plant::step_from`] written into `out` (no state copies; on error `out` is unspecified).
    #[inline]
    pub fn step_from_into(
        &mut self,
        x: &PlantState,
        c_x: &ContactResult,
        u: &VehicleInput,
        dt_s: f64,
        out: &mut PlantState,
    ) -> Result<(), PlantError> {
        let mut first = true;
        try_rk4_step_into(x, dt_s, out, |s, d| {
            if std::mem::take(&mut first) {
                self.derivative_into(s, u, c_x, d)
            } else {
                let c = self.contact_at(s);
                self.derivative_into(s, u, &c, d)
            }
        })
    }

    /// Position of the whole-system centre of mass [m, W].
    pub fn com_W(&mut self, x: &PlantState) -> Vector3<f64> {
        let data = self.vehicle.kinematics(&x.vehicle);
        uam_model::com_position_W(&self.robot, data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_model::MAX_ROTORS;
    use uam_sim::structures::{CartParams, StructureParams};

    fn plant() -> Plant {
        let robot = uam_model::RobotParams::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap();
        Plant {
            robot: robot.clone(),
            vehicle: VehiclePlant::new(robot),
            structure: StructureParams::Cart(CartParams {
                position_m: [0.82, 0.0],
                ..CartParams::default()
            }),
            contact: ContactParams::default(),
            ground: None,
        }
    }

    /// Reusing the first stage's contact gives the same step, bit for bit.
    #[test]
    fn step_from_equals_step() {
        let mut p = plant();
        let (v, u) = p.vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let pad = p.vehicle.end_effector(&v).p_WE;
        let r = p.robot.end_effector().pad_radius_m;
        let cart = CartParams::default();
        p.structure = StructureParams::Cart(CartParams {
            position_m: [pad.x + r - 0.005 + cart.length_m / 2.0, pad.y],
            ..cart
        });
        let mut x = PlantState { vehicle: v, structure: p.structure.initial_state() };
        x.vehicle.v[0] = 0.3; // moving into the face
        let c = p.contact_at(&x);
        assert!(c.active);
        let a = p.step(&x, &u, 1e-3).unwrap();
        let b = p.step_from(&x, &c, &u, 1e-3).unwrap();
        assert_eq!(a, b);
    }

    /// The lazy contact (velocities only when touching) equals the full law on the full
    /// end-effector state, bit for bit, touching or not, moving cart and vehicle.
    #[test]
    fn contact_at_equals_the_full_contact_law() {
        let mut p = plant();
        let (v, _) = p.vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.1, &[0.1, -0.2]).unwrap();
        let pad = p.vehicle.end_effector(&v).p_WE;
        let r = p.robot.end_effector().pad_radius_m;
        let cart = CartParams::default();
        let mut active = 0;
        for k in 0..40 {
            let gap = -0.02 + 0.001 * k as f64; // pressed 2 cm in .. 2 cm away
            p.structure = StructureParams::Cart(CartParams {
                position_m: [pad.x + r - gap + cart.length_m / 2.0, pad.y + 0.01],
                yaw_rad: 0.05,
                ..cart.clone()
            });
            let mut x = PlantState { vehicle: v, structure: p.structure.initial_state() };
            x.vehicle.v[0] = 0.3;
            x.vehicle.v[4] = -0.2;
            x.vehicle.v[7] = 0.4;
            x.structure.v = [0.05, -0.01, 0.02];
            let c = p.contact_at(&x);
            let ee = p.vehicle.end_effector(&x.vehicle);
            let face = p.structure.face(&x.structure);
            let v_face = p.structure.point_velocity(&x.structure, &face.project(&ee.p_WE));
            let want =
                uam_sim::contact::pad_contact(&p.contact, &face, &ee.p_WE, &ee.v_WE, &v_face, r);
            assert_eq!(c, want, "gap {gap}");
            active += usize::from(c.active);
        }
        assert!(active > 5 && active < 35, "both cases covered: {active} active");
    }

    /// The branch-free finiteness check flags a NaN or an infinity in any single entry (vehicle
    /// configuration, velocity, rotor speeds, structure), and passes finite states, huge or tiny.
    #[test]
    fn is_finite_flags_every_entry() {
        let mut p = plant();
        let (v, _) = p.vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let x = PlantState { vehicle: v, structure: p.structure.initial_state() };
        assert!(x.is_finite());
        let mut big = x;
        big.vehicle.v[0] = 1e300;
        big.structure.v[1] = -1e-310;
        assert!(big.is_finite());
        let n = x.vehicle.q.len() + x.vehicle.v.len() + x.vehicle.rotor_speed_radps.len() + 6;
        for i in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut y = x;
                let (nq, nv, nr) = (y.vehicle.q.len(), y.vehicle.v.len(), MAX_ROTORS);
                match i {
                    i if i < nq => y.vehicle.q[i] = bad,
                    i if i < nq + nv => y.vehicle.v[i - nq] = bad,
                    i if i < nq + nv + nr => y.vehicle.rotor_speed_radps[i - nq - nv] = bad,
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
        let (v, u) = p.vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        let pad = p.vehicle.end_effector(&v).p_WE;
        let r = p.robot.end_effector().pad_radius_m;
        let cart = CartParams::default();
        // Face (the cart's rear side) 1 cm inside the pad's front surface.
        let face_x = pad.x + r - 0.01;
        p.structure = StructureParams::Cart(CartParams {
            position_m: [face_x + cart.length_m / 2.0, pad.y],
            ..cart
        });
        let x = PlantState { vehicle: v, structure: p.structure.initial_state() };
        let c = p.contact_at(&x);
        assert!(c.active, "{c:?}");
        let k = p.contact.stiffness_n_per_m;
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
