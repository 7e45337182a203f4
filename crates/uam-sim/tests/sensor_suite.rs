//! The sensor suite: the same samples, at the same instants, as each sensor fed by hand on its own
//! stream (what the runner did before the suite), over a pushed cart's steps, so a run's logs do
//! not change; and each sensor's samples do not depend on the others.

#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_model::RobotParams;
use uam_sim::contact::ContactParams;
use uam_sim::noise::{
    NoiseRng, STREAM_ENCODER_0, STREAM_GYRO, STREAM_MOCAP_STRUCTURE, STREAM_MOCAP_VEHICLE,
};
use uam_sim::sensor_suite::{Sample, SensorSuite, StepTruth};
use uam_sim::sensors::{Encoder, Gyro, GyroMeasurement, MocapChannel, SensorParams, step_fraction};
use uam_sim::structures::{CartParams, StructureParams};
use uam_sim::world::{StepExtras, World, WorldState};

/// The sensors fed by hand over a step of `h` from `x0` at `t` to `x1` (the runner's code before
/// the suite): motion capture at its due instants, then the gyro's samples into `want`.
#[allow(clippy::too_many_arguments)]
fn by_hand(
    mv: &mut MocapChannel,
    ms: &mut MocapChannel,
    gyro: &mut Gyro,
    w: &World,
    (x0, x1): (&WorldState, &WorldState),
    extras: &StepExtras,
    (t, h): (f64, f64),
    want: &mut Vec<GyroMeasurement>,
) {
    while mv.next_due_s() <= t + h + 1e-9 {
        let (p, q, _) = w.poses_between(x0, x1, h, step_fraction(mv.next_due_s(), t, h));
        mv.capture_due(&p, &q);
    }
    while ms.next_due_s() <= t + h + 1e-9 {
        let (_, _, (p, q)) = w.poses_between(x0, x1, h, step_fraction(ms.next_due_s(), t, h));
        ms.capture_due(&p, &q);
    }
    gyro.sample_due_in(t, h, |s| World::body_rate_between(x0, x1, extras, h, s), |g| want.push(g));
}

fn robot() -> RobotParams {
    RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
        .unwrap()
}

/// The suite against the sensors fed one by one, bit for bit, over 400 steps of a vehicle
/// hovering with a tilt command (so the rates are not zero) in front of a cart, at two physics
/// steps (2 ms: two gyro samples per step; 0.3 ms: one every few steps) and three seeds, with the
/// default sensors (both bodies captured at the same instants: one interpolation serves both) and
/// with the structure captured at another rate and noisy encoders.
#[test]
fn suite_equals_the_sensors_fed_one_by_one() {
    for (dt, seed, other) in [
        (0.002, 1u64, false),
        (0.0003, 7, false),
        (0.002, 12345, false),
        (0.002, 3, true),
        (0.0003, 5, true),
    ] {
        let mut w = World::new(
            robot(),
            StructureParams::Cart(CartParams { position_m: [0.9, 0.0], ..Default::default() }),
            ContactParams::default(),
        );
        let (v0, mut u) =
            w.vehicle_mut().hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).unwrap();
        u.rotor_thrust_cmd_n[0] *= 1.02;
        u.rotor_thrust_cmd_n[1] *= 0.99;
        let mut params = SensorParams::default();
        if other {
            params.mocap_structure.rate_hz = 100.0;
            params.encoder.noise_rad = 1e-3;
        }
        let mut suite = SensorSuite::new(&params, seed);
        let mut mv =
            MocapChannel::new(&params.mocap_vehicle, NoiseRng::new(seed, STREAM_MOCAP_VEHICLE));
        let mut ms =
            MocapChannel::new(&params.mocap_structure, NoiseRng::new(seed, STREAM_MOCAP_STRUCTURE));
        let mut gyro = Gyro::new(&params.gyro, NoiseRng::new(seed, STREAM_GYRO));
        let mut enc = [
            Encoder::new(&params.encoder, NoiseRng::new(seed, STREAM_ENCODER_0)),
            Encoder::new(&params.encoder, NoiseRng::new(seed, STREAM_ENCODER_0 + 1)),
        ];
        let mut x = w.initial_state(v0);
        let mut x1 = x;
        let mut extras = StepExtras::default();
        let (mut got, mut want): (Vec<GyroMeasurement>, Vec<GyroMeasurement>) = (vec![], vec![]);
        let truth = StepTruth { world: &w, x0: &x, x1: &x, extras: &extras, t_s: 0.0, h_s: 0.0 };
        suite.observe(&truth, |s| {
            if let Sample::Gyro(g) = s {
                got.push(g)
            }
        });
        by_hand(&mut mv, &mut ms, &mut gyro, &w, (&x, &x), &extras, (0.0, 0.0), &mut want);
        for k in 0..400u32 {
            let t = f64::from(k) * dt;
            let c = w.contact_at(&x);
            w.step_from_into_with_rates(&x, &c, &u, dt, &mut x1, &mut extras).unwrap();
            let truth = StepTruth { world: &w, x0: &x, x1: &x1, extras: &extras, t_s: t, h_s: dt };
            suite.observe(&truth, |s| {
                if let Sample::Gyro(g) = s {
                    got.push(g)
                }
            });
            by_hand(&mut mv, &mut ms, &mut gyro, &w, (&x, &x1), &extras, (t, dt), &mut want);
            std::mem::swap(&mut x, &mut x1);
            let t1 = t + dt;
            assert_eq!(suite.mocap_vehicle(t1), mv.latest(t1), "seed {seed}, step {k}");
            assert_eq!(suite.mocap_structure(t1), ms.latest(t1), "seed {seed}, step {k}");
            if k % 5 == 0 {
                let j = suite.joint_angles_rad(&x.vehicle);
                let jw = [enc[0].measure(x.vehicle.q[7]), enc[1].measure(x.vehicle.q[8])];
                assert_eq!(j.map(f64::to_bits), jw.map(f64::to_bits), "seed {seed}, step {k}");
            }
        }
        assert!(got.len() as f64 >= 400.0 * dt * 1000.0, "{} gyro samples", got.len());
        assert_eq!(got, want, "seed {seed}, dt {dt}");
        assert!(
            suite.mocap_vehicle(400.0 * dt).is_some()
                && suite.mocap_structure(400.0 * dt).is_some()
        );
    }
}
