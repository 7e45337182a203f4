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

/// The tilt a run's controller lets the vehicle reach while it pushes \[rad\]: the attitude
/// reference stops at the tilt limit, but the push's safety envelope backs off only once the
/// MEASURED tilt exceeds the limit by `tilt_backoff_above_limit_deg` (the contact's pitching moment
/// tilts the vehicle past a reference held at the limit; `push_reference`, E2). Without the envelope,
/// the tilt limit. The measured pushes that moved a structure past `m g tan(tilt_limit)` tilted to
/// 41-44 deg at the calibration's 40 deg limit and 44 deg back-off.
pub fn pushing_tilt_rad(controller: &uam_control::ControllerParams) -> f64 {
    let backoff = controller.reference.envelope.tilt_backoff_rad;
    if backoff.is_finite() {
        backoff.max(controller.tilt_limit_rad)
    } else {
        controller.tilt_limit_rad
    }
}

/// Break-away force of `structure` against the vehicle's horizontal authority at tilt
/// `tilt_rad`; `None` for a wall (nothing to move).
///
/// The physics:
/// - **Vehicle.** Holding altitude at tilt `theta`, the collective thrust `T` carries the weight,
///   `T cos(theta) = m g`, and its horizontal part is `T sin(theta) = m g tan(theta)`. In a steady
///   push the pad passes that horizontal force to the structure, so the largest force the vehicle
///   can hold is `F_max = m g tan(theta)` with `m` the TRUE total mass (base and arm), `theta` the
///   tilt the controller lets it reach ([`pushing_tilt_rad`]), and no more than the rotors' total
///   thrust `T_max` allows: `theta <= acos(m g / T_max)`, i.e. `F_max <= sqrt(T_max^2 - (m g)^2)`.
///   (Neglected: the pad's vertical friction on the face, which the logs put under 1 N, and
///   transients that push harder for a moment.)
/// - **Cart.** Static floor friction: it starts to roll once the push exceeds `mu_s M g`.
/// - **Door.** The hinge breaks away once the torque about it exceeds `r T_c` (`r` the break-away
///   ratio, `T_c` the sliding friction), plus the closer's torque `k theta_0` at the initial opening
///   `theta_0`; a push at lever arm `l`, normal to the slab, gives torque `F l`, so the break-away
///   force is `(r T_c + k theta_0) / l`.
///
/// Both break-away forces are those of the simulator's dynamics (tests: the least push along the
/// face's normal at the push target that accelerates the structure).
pub fn push_feasibility(
    structure: &StructureParams,
    vehicle_mass_kg: f64,
    max_thrust_n: f64,
    tilt_rad: f64,
) -> Option<PushFeasibility> {
    let breakaway_n = structure.breakaway_force_n(G_M_S2)?;
    let weight_n = vehicle_mass_kg * G_M_S2;
    let thrust_bound_n = (max_thrust_n * max_thrust_n - weight_n * weight_n).max(0.0).sqrt();
    Some(PushFeasibility {
        breakaway_n,
        authority_n: (weight_n * tilt_rad.tan()).min(thrust_bound_n),
    })
}

/// Whether the push of a run set up as `setup` is feasible: its (drawn) structure, the TRUE
/// robot's total mass and rotor thrust, and the tilt its controller lets it reach
/// ([`push_feasibility`], [`pushing_tilt_rad`]).
pub fn setup_feasible(setup: &uam_run::runner::Setup) -> Option<bool> {
    let max_thrust_n: f64 = setup.robot.rotors().iter().map(|r| r.thrust_max_n).sum();
    push_feasibility(
        &setup.structure,
        setup.robot.total_mass_kg(),
        max_thrust_n,
        pushing_tilt_rad(&setup.controller),
    )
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
        let f = push_feasibility(&cart, 2.7, 80.0, 40f64.to_radians()).unwrap();
        assert!((f.breakaway_n - 15.65676).abs() < 1e-4, "{f:?}");
        assert!((f.authority_n - 22.22523).abs() < 1e-4, "{f:?}");
        assert!(f.feasible());
        // Three times the friction: 46.97 N > 22.23 N.
        let sticky = StructureParams::Cart(CartParams {
            mass_kg: 42.0,
            mu_static: 0.114,
            ..Default::default()
        });
        assert!(!push_feasibility(&sticky, 2.7, 80.0, 40f64.to_radians()).unwrap().feasible());
        // At 30 deg the same vehicle gives 26.487 * 0.577350 = 15.292 N < 15.657 N: the 42 kg cart
        // needs atan(15.657 / 26.487) = 30.6 deg at 2.7 kg.
        let f30 = push_feasibility(&cart, 2.7, 80.0, 30f64.to_radians()).unwrap();
        assert!((f30.authority_n - 15.29227).abs() < 1e-4 && !f30.feasible(), "{f30:?}");
        // Door: T_c 7 N m, ratio 1.25, lever 0.95 m, no closer: 8.75 / 0.95 = 9.2105 N.
        let door = DoorParams {
            hinge_friction_n_m: 7.0,
            hinge_breakaway_ratio: 1.25,
            lever_arm_m: 0.95,
            closer_stiffness_n_m_per_rad: 0.0,
            ..Default::default()
        };
        let f =
            push_feasibility(&StructureParams::Door(door.clone()), 2.7, 80.0, 40f64.to_radians())
                .unwrap();
        assert!((f.breakaway_n - 9.210526).abs() < 1e-5 && f.feasible(), "{f:?}");
        // With a closer of 20 N m/rad held open at 0.5 rad: (8.75 + 10) / 0.95 = 19.7368 N.
        let closer = DoorParams { closer_stiffness_n_m_per_rad: 20.0, angle_rad: 0.5, ..door };
        let f = push_feasibility(&StructureParams::Door(closer), 2.7, 80.0, 40f64.to_radians())
            .unwrap();
        assert!((f.breakaway_n - 19.736842).abs() < 1e-5, "{f:?}");
        assert_eq!(
            push_feasibility(&StructureParams::Wall(WallParams::default()), 2.7, 80.0, 0.7),
            None
        );
    }

    /// The least push along the face's inward normal, at the push target, under which the
    /// simulator's structure dynamics accelerate the structure from its initial state (bisection).
    fn breakaway_in_the_dynamics(p: &StructureParams) -> f64 {
        let s = p.initial_state();
        let face = p.face(&s);
        let at = p.push_target_W(&s);
        let moves =
            |f: f64| p.derivative(&s, &(-face.normal_W * f), &at).dv.iter().any(|a| *a != 0.0);
        let (mut lo, mut hi) = (0.0, 500.0);
        assert!(!moves(lo) && moves(hi));
        while hi - lo > 1e-9 {
            let mid = 0.5 * (lo + hi);
            if moves(mid) { hi = mid } else { lo = mid }
        }
        hi
    }

    #[test]
    fn breakaway_forces_are_the_dynamics_thresholds() {
        // Carts over the sweep's masses and frictions, doors over its lever arms and hinge
        // frictions, with and without a closer holding the door open.
        for (m, mu) in [(20.0, 0.019), (42.0, 0.038), (60.0, 0.057), (33.0, 0.05)] {
            let cart = StructureParams::Cart(CartParams {
                mass_kg: m,
                mu_static: mu,
                mu_rolling: 0.5 * mu,
                ..Default::default()
            });
            let f = cart.breakaway_force_n(G_M_S2).unwrap();
            let d = breakaway_in_the_dynamics(&cart);
            assert!((f - d).abs() < 1e-6 * f, "cart {m} kg mu {mu}: {f} vs dynamics {d}");
        }
        for (l, t_c, k, a0) in [
            (0.8, 3.5, 0.0, 0.0),
            (0.95, 7.0, 0.0, 0.0),
            (1.0, 10.5, 0.0, 0.0),
            (0.85, 7.0, 4.0, 0.3),
        ] {
            let door = StructureParams::Door(DoorParams {
                lever_arm_m: l,
                hinge_friction_n_m: t_c,
                closer_stiffness_n_m_per_rad: k,
                angle_rad: a0,
                ..Default::default()
            });
            let f = door.breakaway_force_n(G_M_S2).unwrap();
            let d = breakaway_in_the_dynamics(&door);
            assert!((f - d).abs() < 1e-6 * f, "door l {l} T_c {t_c}: {f} vs dynamics {d}");
        }
    }

    #[test]
    fn the_thrust_bounds_the_authority() {
        // 2.7 kg (26.487 N) with 30 N of rotor thrust: at most sqrt(30^2 - 26.487^2) = 14.09 N
        // whatever the tilt (acos(26.487 / 30) = 28.0 deg); with 80 N the tilt bounds it.
        let cart = StructureParams::Cart(CartParams { mass_kg: 30.0, ..Default::default() });
        let weak = push_feasibility(&cart, 2.7, 30.0, 44f64.to_radians()).unwrap();
        let w = 2.7 * G_M_S2;
        assert!((weak.authority_n - (900.0 - w * w).sqrt()).abs() < 1e-9, "{weak:?}");
        let strong = push_feasibility(&cart, 2.7, 80.0, 44f64.to_radians()).unwrap();
        assert!((strong.authority_n - w * 44f64.to_radians().tan()).abs() < 1e-9, "{strong:?}");
    }

    #[test]
    fn the_pushing_tilt_is_the_envelopes_back_off_tilt() {
        use uam_control::{ControllerParams, VehicleNominal};
        let robot = VehicleNominal::s500();
        let mut cfg = uam_run::calibration::controller_config();
        let p = ControllerParams::new(cfg, robot, uam_control::Variant::Dob).unwrap();
        let limit = cfg.limits.tilt_limit_deg;
        let above = cfg.reference.envelope.tilt_backoff_above_limit_deg;
        assert!((pushing_tilt_rad(&p).to_degrees() - (limit + above)).abs() < 1e-9);
        cfg.reference.envelope.enabled = false;
        let p = ControllerParams::new(cfg, robot, uam_control::Variant::Dob).unwrap();
        assert!((pushing_tilt_rad(&p).to_degrees() - limit).abs() < 1e-9);
    }
}
