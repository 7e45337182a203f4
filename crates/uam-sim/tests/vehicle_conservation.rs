//! Conservation along trajectories of the vehicle plant's multibody under RK4 (RKMK4):
//! no gravity and no input: linear and angular momentum; gravity, no input, no damping: energy,
//! with the 4th-order fall of the error when the step halves; a constant external force changes
//! the linear momentum at exactly that rate.
#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_model::{ExternalForce, MAX_ROTORS, RobotParams, VelocityVector};
use uam_sim::integrator::rk4_step;
use uam_sim::vehicle::{VehiclePlant, VehicleState};

fn robot() -> RobotParams {
    RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
        .unwrap()
}

/// A tumbling start: base spinning about all axes, arm joints swinging fast.
fn tumbling() -> VehicleState {
    let mut s = VehicleState {
        q: Default::default(),
        v: VelocityVector::zeros(),
        rotor_speed_rad_s: [0.0; MAX_ROTORS],
    };
    s.q[0] = 0.3;
    s.q[2] = 2.0;
    s.q[6] = 1.0;
    s.q[7] = 0.4;
    s.q[8] = -0.7;
    let v = [0.5, -0.3, 1.0, 1.0, -2.0, 1.5, 3.0, -4.0];
    s.v.as_mut_slice()[..8].copy_from_slice(&v);
    s
}

fn momentum(plant: &mut VehiclePlant, s: &VehicleState) -> (Vector3<f64>, Vector3<f64>) {
    let robot = plant.robot().clone();
    uam_model::momentum_W(&robot, plant.kinematics(s))
}

fn simulate(plant: &mut VehiclePlant, s0: &VehicleState, dt: f64, t_end: f64) -> VehicleState {
    let n = (t_end / dt).round() as usize;
    let mut s = *s0;
    let tau = VelocityVector::zeros();
    for _ in 0..n {
        s = rk4_step(&s, dt, |x| plant.multibody_derivative(x, &tau, &[]).unwrap());
    }
    s
}

#[test]
fn momentum_is_conserved_without_gravity_or_input() {
    let mut plant = VehiclePlant::new(robot()).with_gravity(0.0);
    let s0 = tumbling();
    let (p0, l0) = momentum(&mut plant, &s0);
    let s = simulate(&mut plant, &s0, 1e-3, 10.0);
    let (p1, l1) = momentum(&mut plant, &s);
    let ep = (p1 - p0).norm() / p0.norm();
    let el = (l1 - l0).norm() / l0.norm();
    println!("relative momentum error over 10 s: linear {ep:.2e}, angular {el:.2e}");
    assert!(ep < 1e-9 && el < 1e-9, "linear {ep:.3e}, angular {el:.3e}");
    // The quaternion stays unit.
    let qn = (s.q[3] * s.q[3] + s.q[4] * s.q[4] + s.q[5] * s.q[5] + s.q[6] * s.q[6]).sqrt();
    assert!((qn - 1.0).abs() < 1e-14);
}

#[test]
fn energy_drift_is_small_and_falls_sixteenfold_per_halved_step() {
    let mut plant = VehiclePlant::new(robot());
    let s0 = tumbling();
    let e0 = plant.energy_J(&s0);
    let drift = |plant: &mut VehiclePlant, dt: f64| {
        let s = simulate(plant, &s0, dt, 10.0);
        let robot = plant.robot().clone();
        let t_end = uam_model::kinetic_energy_J(&robot, plant.kinematics(&s));
        // Relative to the largest energy exchanged (the kinetic energy at the end of the fall).
        ((plant.energy_J(&s) - e0) / t_end, t_end)
    };
    let (d1, scale) = drift(&mut plant, 1e-3);
    println!("relative energy drift over 10 s at 1 ms: {d1:.3e} (scale {scale:.1} J)");
    assert!(d1.abs() < 1e-6, "{d1:.3e}");
    let (d4, _) = drift(&mut plant, 4e-3);
    let (d2, _) = drift(&mut plant, 2e-3);
    let r = d4 / d2;
    println!("energy error 4 ms {d4:.3e}, 2 ms {d2:.3e}, ratio {r:.2}");
    assert!((12.0..20.0).contains(&r), "ratio {r}");
}

#[test]
fn constant_external_force_on_the_pad_changes_linear_momentum_at_its_rate() {
    // A contact-like force at the moving pad centre (recomputed at every RK stage, as the runner
    // does): the linear momentum grows by exactly F t, whatever the rotation it causes.
    let mut plant = VehiclePlant::new(robot()).with_gravity(0.0);
    let s0 = tumbling();
    let (p0, _) = momentum(&mut plant, &s0);
    let f = Vector3::new(2.0, -1.0, 0.5);
    let tau = VelocityVector::zeros();
    let mut s = s0;
    for _ in 0..2000 {
        s = rk4_step(&s, 1e-3, |x| {
            let pad = plant.end_effector(x).p_WE;
            let ext = [ExternalForce::at_point(2, pad, f)];
            plant.multibody_derivative(x, &tau, &ext).unwrap()
        });
    }
    let (p1, _) = momentum(&mut plant, &s);
    let err = (p1 - p0 - f * 2.0).norm() / (f * 2.0).norm();
    assert!(err < 1e-9, "{err:.3e}: {}", p1 - p0);
}
