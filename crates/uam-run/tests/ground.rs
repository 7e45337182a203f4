//! The opt-in floor (`uam_sim::ground`) in the full plant: the vehicle dropped on it settles at the
//! static deflection `m g / (4 k)` with the feet carrying its weight; a vehicle sliding on it
//! decelerates at about `mu g`; held by a part of its hover thrust, it carries the rest; and
//! with the floor off the plant is unchanged.
#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_sim::ground::GroundParams;
use uam_sim::structures::{CartParams, StructureParams};
use uam_sim::vehicle::VehicleInput;
use uam_sim::world::{World, WorldState};

fn plant(ground: Option<GroundParams>) -> World {
    let robot = uam_model::RobotParams::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/s500-2dof.toml"
    ))
    .unwrap();
    // The cart far away: no pad contact.
    let cart =
        StructureParams::Cart(CartParams { position_m: [20.0, 0.0], ..CartParams::default() });
    let world = World::new(robot, cart, Default::default());
    match ground {
        Some(g) => world.with_ground(g),
        None => world,
    }
}

/// The vehicle at rest `dz_m` above touchdown, rotors stopped, servos holding the arm.
fn on_floor(p: &mut World, dz_m: f64) -> (WorldState, VehicleInput) {
    let g = p.ground().cloned().unwrap_or_default();
    let z = g.touchdown_height_m() + dz_m;
    let (mut v, mut u) = p.vehicle_mut().hover(Vector3::new(0.0, 0.0, z), 0.3, &[0.0; 2]).unwrap();
    v.rotor_speed_rad_s = [0.0; uam_model::MAX_ROTORS];
    u.rotor_thrust_cmd_n = [0.0; uam_model::MAX_ROTORS];
    (p.initial_state(v), u)
}

fn simulate(p: &mut World, mut x: WorldState, u: &VehicleInput, t_s: f64, dt: f64) -> WorldState {
    for _ in 0..(t_s / dt).round() as usize {
        x = p.step(&x, u, dt).unwrap();
        assert!(x.is_finite());
    }
    x
}

#[test]
fn dropped_vehicle_settles_at_the_static_deflection() {
    let g = GroundParams::default();
    let mut p = plant(Some(g.clone()));
    let (x0, u) = on_floor(&mut p, 0.05);
    let x = simulate(&mut p, x0, &u, 3.0, 1e-3);
    let m = p.robot().total_mass_kg();
    // The arm's CoM is ahead of the base: the front feet carry more, but the mean sinking is
    // m g / (4 k) and the total normal force is m g.
    let w = g.wrench_on(&x.vehicle);
    assert_eq!(w.n_contacts, 4);
    let mg = m * uam_model::GRAVITY_M_S2;
    assert!((w.normal_force_n - mg).abs() < 1e-3 * mg, "{} vs {mg}", w.normal_force_n);
    let sink = g.touchdown_height_m() - x.vehicle.q[2];
    let want = mg / (4.0 * g.stiffness_n_per_m);
    assert!((sink - want).abs() < 0.15 * want, "sank {sink} m, m g / 4k = {want} m");
    let speed = Vector3::new(x.vehicle.v[0], x.vehicle.v[1], x.vehicle.v[2]).norm();
    assert!(speed < 1e-4, "at rest: {speed} m/s");
    // Nearly level and the yaw kept.
    let e = x.vehicle.attitude().euler_angles();
    assert!(e.0.abs() < 0.01 && e.1.abs() < 0.01, "{e:?}");
    assert!((e.2 - 0.3).abs() < 1e-3, "{e:?}");
}

/// The same drop at a 4x finer step ends at the same place (the contact is resolved, not an
/// artefact of the step).
#[test]
fn the_rest_state_does_not_depend_on_the_step() {
    let mut p = plant(Some(GroundParams::default()));
    let (x0, u) = on_floor(&mut p, 0.02);
    let a = simulate(&mut p, x0, &u, 2.0, 1e-3);
    let b = simulate(&mut p, x0, &u, 2.0, 0.25e-3);
    assert!(
        (a.vehicle.q[2] - b.vehicle.q[2]).abs() < 1e-6,
        "{} {}",
        a.vehicle.q[2],
        b.vehicle.q[2]
    );
}

/// Sliding at 1 m/s on the floor: the feet's friction decelerates the vehicle at about mu g.
#[test]
fn sliding_decelerates_at_mu_g() {
    let g = GroundParams::default();
    let mut p = plant(Some(g.clone()));
    let (x0, u) = on_floor(&mut p, -0.00035);
    let mut x = simulate(&mut p, x0, &u, 0.5, 1e-3);
    // Give it 1 m/s along x of W (the base twist is in B: rotate).
    let v_B = x.vehicle.attitude().inverse() * Vector3::new(1.0, 0.0, 0.0);
    for k in 0..3 {
        x.vehicle.v[k] = v_B[k];
    }
    let dt = 1e-3;
    let x1 = simulate(&mut p, x, &u, 0.05, dt);
    let v1 =
        (x1.vehicle.attitude() * Vector3::new(x1.vehicle.v[0], x1.vehicle.v[1], x1.vehicle.v[2])).x;
    let decel = (1.0 - v1) / 0.05;
    let want = g.friction_coefficient * uam_model::GRAVITY_M_S2;
    assert!((decel - want).abs() < 0.1 * want, "deceleration {decel} m/s^2, mu g = {want}");
    // And it stops, and stays stopped (no creep).
    let x2 = simulate(&mut p, x1, &u, 1.0, dt);
    let v2 = Vector3::new(x2.vehicle.v[0], x2.vehicle.v[1], x2.vehicle.v[2]).norm();
    assert!(v2 < 1e-3, "{v2}");
}

/// With the floor off the plant steps exactly as before (the vehicle falls through z = 0).
#[test]
fn off_by_default_is_unchanged() {
    let mut p = plant(None);
    let (x0, u) = on_floor(&mut p, 0.0);
    let x = simulate(&mut p, x0, &u, 0.5, 1e-3);
    // Free fall: the centre of mass drops by g t^2 / 2 (internal servo forces move the base
    // relative to it, not the centre of mass).
    let drop = p.com_W(&x0).z - p.com_W(&x).z;
    let want = 0.5 * uam_model::GRAVITY_M_S2 * 0.25;
    assert!((drop - want).abs() < 1e-6, "{drop} {want}");
}
