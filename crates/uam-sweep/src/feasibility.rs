//! Whether a push can move the structure at all, from the physics alone: the
//! force the structure needs to break away against the most horizontal force the vehicle can give
//! within its tilt limit. A sweep draw where the break-away force exceeds that authority is beyond
//! every controller; there the right answer is a safe hold, not a success.

use uam_sim::structures::StructureParams;

/// Gravity \[m/s^2\], the plant's.
pub const G_M_S2: f64 = uam_model::GRAVITY_M_S2;

/// The two forces that decide whether a push is feasible \[N\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushFeasibility {
    /// Horizontal force at the pad that starts the structure moving \[N\].
    pub breakaway_n: f64,
    /// Largest steady horizontal force the vehicle can exert at its tilt limit \[N\].
    pub authority_n: f64,
}

impl PushFeasibility {
    /// Whether the vehicle can exceed the break-away force (strictly).
    pub fn feasible(&self) -> bool {
        self.authority_n > self.breakaway_n
    }
}

/// Break-away force of `structure` against the vehicle's horizontal authority at its tilt limit;
/// `None` for a wall (nothing to move).
///
/// The physics:
/// - **Vehicle.** Holding altitude at tilt `theta`, the collective thrust `T` carries the weight,
///   `T cos(theta) = m g`, and its horizontal part is `T sin(theta) = m g tan(theta)`. In a steady
///   push the pad passes that horizontal force to the structure, so the largest force the vehicle
///   can hold is `F_max = m g tan(theta_max)` with `m` the TRUE total mass (base and arm) and
///   `theta_max` the tilt limit of the controller the run uses. (Neglected: the arm's small
///   reaction moments, vertical friction at the pad, and transients that push harder for a moment.)
/// - **Cart.** Static floor friction: it starts to roll once the push exceeds `mu_s M g`.
/// - **Door.** The hinge breaks away once the torque about it exceeds `r T_c` (`r` the break-away
///   ratio, `T_c` the sliding friction), plus the closer's torque `k theta_0` at the initial opening
///   `theta_0`; a push at lever arm `l`, normal to the slab, gives torque `F l`, so the break-away
///   force is `(r T_c + k theta_0) / l`.
pub fn push_feasibility(
    structure: &StructureParams,
    vehicle_mass_kg: f64,
    tilt_limit_rad: f64,
) -> Option<PushFeasibility> {
    let breakaway_n = structure.breakaway_force_n(G_M_S2)?;
    Some(PushFeasibility {
        breakaway_n,
        authority_n: vehicle_mass_kg * G_M_S2 * tilt_limit_rad.tan(),
    })
}

/// Whether the push of a run set up as `setup` is feasible: its (drawn) structure, the TRUE
/// robot's total mass and the tilt limit of the controller it runs ([`push_feasibility`]).
pub fn setup_feasible(setup: &uam_run::runner::Setup) -> Option<bool> {
    push_feasibility(&setup.structure, setup.robot.total_mass_kg(), setup.controller.tilt_limit_rad)
        .map(|f| f.feasible())
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_sim::structures::{CartParams, DoorParams, WallParams};

    #[test]
    fn hand_computed_cart_door_and_wall() {
        // Cart: mu_s 0.038, 42 kg: 0.038 * 42 * 9.81 = 15.657 N. Vehicle 2.7 kg at 40 deg:
        // 2.7 * 9.81 * tan(40 deg) = 26.487 * 0.839100 = 22.225 N: feasible.
        let cart = StructureParams::Cart(CartParams {
            mass_kg: 42.0,
            mu_static: 0.038,
            ..Default::default()
        });
        let f = push_feasibility(&cart, 2.7, 40f64.to_radians()).unwrap();
        assert!((f.breakaway_n - 15.65676).abs() < 1e-4, "{f:?}");
        assert!((f.authority_n - 22.22523).abs() < 1e-4, "{f:?}");
        assert!(f.feasible());
        // Three times the friction: 46.97 N > 22.23 N.
        let sticky = StructureParams::Cart(CartParams {
            mass_kg: 42.0,
            mu_static: 0.114,
            ..Default::default()
        });
        assert!(!push_feasibility(&sticky, 2.7, 40f64.to_radians()).unwrap().feasible());
        // At 30 deg the same vehicle gives 26.487 * 0.577350 = 15.292 N < 15.657 N: the 42 kg cart
        // needs atan(15.657 / 26.487) = 30.6 deg at 2.7 kg.
        let f30 = push_feasibility(&cart, 2.7, 30f64.to_radians()).unwrap();
        assert!((f30.authority_n - 15.29227).abs() < 1e-4 && !f30.feasible(), "{f30:?}");
        // Door: T_c 7 N m, ratio 1.25, lever 0.95 m, no closer: 8.75 / 0.95 = 9.2105 N.
        let door = DoorParams {
            hinge_friction_n_m: 7.0,
            hinge_breakaway_ratio: 1.25,
            lever_arm_m: 0.95,
            closer_stiffness_n_m_per_rad: 0.0,
            ..Default::default()
        };
        let f = push_feasibility(&StructureParams::Door(door.clone()), 2.7, 40f64.to_radians())
            .unwrap();
        assert!((f.breakaway_n - 9.210526).abs() < 1e-5 && f.feasible(), "{f:?}");
        // With a closer of 20 N m/rad held open at 0.5 rad: (8.75 + 10) / 0.95 = 19.7368 N.
        let closer = DoorParams { closer_stiffness_n_m_per_rad: 20.0, angle_rad: 0.5, ..door };
        let f = push_feasibility(&StructureParams::Door(closer), 2.7, 40f64.to_radians()).unwrap();
        assert!((f.breakaway_n - 19.736842).abs() < 1e-5, "{f:?}");
        assert_eq!(push_feasibility(&StructureParams::Wall(WallParams::default()), 2.7, 0.7), None);
    }
}
