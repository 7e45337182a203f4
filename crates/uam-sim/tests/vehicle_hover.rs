//! Hover: the rotor speeds and servo references from `VehiclePlant::hover` keep the default robot
//! still (drift under 1e-10 m, attitude under 1e-11 rad, joints under 1e-12 rad in 10 s: RK4's
//! round-off; measured at most 8.2e-11 m, 1.0e-12 rad, 2e-18 rad); the servo limits hold in the
//! plant.
#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_model::RobotParams;
use uam_sim::integrator::rk4_step;
use uam_sim::vehicle::VehiclePlant;

fn robot() -> RobotParams {
    RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
        .unwrap()
}

#[test]
fn hover_state_stays_still_for_ten_seconds() {
    let mut plant = VehiclePlant::new(robot());
    let p0 = Vector3::new(0.5, -0.2, 1.5);
    for joints in [[0.0, 0.0], [0.2, 0.6], [-0.3, -0.4]] {
        let (s0, u) = plant.hover(p0, 0.7, &joints).unwrap();
        // The thrusts are unequal (the arm moves the CoM forward) and sum to the weight.
        let total: f64 = u.rotor_thrust_cmd_n[..4].iter().sum();
        assert!((total - plant.robot().total_mass_kg() * 9.81).abs() < 1e-9);
        let d = plant.derivative(&s0, &u, &[]).unwrap();
        let acc = d.dv.norm() + d.d_rotor_speed_rad_s.iter().map(|x| x.abs()).sum::<f64>();
        println!(
            "joints {joints:?}: |derivative| at hover {acc:.2e}, thrusts {:?}",
            &u.rotor_thrust_cmd_n[..4]
        );
        assert!(acc < 1e-9);
        let mut s = s0;
        for _ in 0..10_000 {
            s = rk4_step(&s, 1e-3, |x| plant.derivative(x, &u, &[]).unwrap());
        }
        let drift = (s.position_W() - p0).norm();
        let tilt = s.attitude().angle_to(&s0.attitude());
        let dj = (s.q[7] - joints[0]).abs().max((s.q[8] - joints[1]).abs());
        println!(
            "joints {joints:?}: drift {drift:.2e} m, attitude {tilt:.2e} rad, joints {dj:.2e} rad"
        );
        assert!(
            drift < 1e-10 && tilt < 1e-11 && dj < 1e-12,
            "drift {drift}, tilt {tilt}, joints {dj}"
        );
    }
    // Without the arm-offset compensation (equal thrusts) the vehicle would pitch: check the
    // helper's moment balance matters.
    let (s0, mut u) = plant.hover(p0, 0.0, &[0.0, 0.0]).unwrap();
    let mean = u.rotor_thrust_cmd_n[..4].iter().sum::<f64>() / 4.0;
    u.rotor_thrust_cmd_n[..4].fill(mean);
    let mut s = s0;
    for r in 0..4 {
        s.rotor_speed_rad_s[r] =
            uam_sim::rotor::speed_for_thrust_rad_s(&plant.robot().rotors()[r], mean);
    }
    for _ in 0..1000 {
        s = rk4_step(&s, 1e-3, |x| plant.derivative(x, &u, &[]).unwrap());
    }
    assert!(s.attitude().angle_to(&s0.attitude()) > 1e-2);
}

#[test]
fn servo_limits_hold_in_the_plant() {
    let mut plant = VehiclePlant::new(robot());
    let (mut s, mut u) = plant.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0, 0.0]).unwrap();
    u.joint_pos_ref_rad[1] = 1.5; // a large step on joint 2
    let servo = plant.robot().servos()[1];
    let mut peak_rate: f64 = 0.0;
    for _ in 0..1000 {
        let e = plant.efforts(&s, &u);
        assert!(e.joint_torque_n_m[1].abs() <= servo.torque_limit_n_m);
        s = rk4_step(&s, 1e-3, |x| plant.derivative(x, &u, &[]).unwrap());
        peak_rate = peak_rate.max(s.v[7].abs());
    }
    // The speed limit caps the commanded rate; the joint's rate exceeds it only by what the load
    // torque (here gravity and the base's reaction) can push through the velocity gain.
    println!("peak joint-2 rate {peak_rate:.3} rad/s (limit {})", servo.speed_limit_rad_s);
    assert!(
        peak_rate < 1.25 * servo.speed_limit_rad_s && peak_rate > 0.8 * servo.speed_limit_rad_s,
        "{peak_rate}"
    );
    // The joint settles near its reference, offset by the gravity torque / (k_p k_v).
    assert!((s.q[8] - 1.5).abs() < 0.1, "{}", s.q[8]);
}
