//! The run's sensors together (docs/ARCHITECTURE.md, "Add a sensor"): built once from the
//! scenario's [`SensorParams`] and seed, each sensor on its own noise stream ([`crate::noise`]),
//! fed the truth once per physics step by [`SensorSuite::observe`].
//!
//! Every sample is taken at its exact due time `k / rate_hz` from the truth interpolated inside
//! the physics step ([`World::poses_between`], [`World::body_rate_between`]; docs/ACCURACY.md), so
//! what the controller receives and when does not depend on the physics step. Within a step the
//! sensors are read in a fixed order (motion capture of the vehicle, of the structure, the gyro);
//! each draws its noise from its own stream, so adding a sensor changes no other's samples.
//!
//! What the suite hands out:
//! - samples with no latency (the gyro) go to the caller's sink as [`Sample`]s, in time order;
//! - motion capture is delivered after its latency: [`SensorSuite::mocap_vehicle`] and
//!   [`SensorSuite::mocap_structure`] give the newest sample delivered by a time;
//! - the joint encoders are read when the flight software asks ([`SensorSuite::joint_angles_rad`]).

#![allow(non_snake_case)]

use crate::noise::{
    NoiseRng, STREAM_ENCODER_0, STREAM_GYRO, STREAM_MOCAP_STRUCTURE, STREAM_MOCAP_VEHICLE,
};
use crate::sensors::{
    Encoder, Gyro, GyroMeasurement, MocapChannel, PoseMeasurement, SensorParams, step_fraction,
};
use crate::vehicle::VehicleState;
use crate::world::{StepExtras, World, WorldState};

/// Tolerance of the due-time comparisons \[s\] (the sensors' own).
const TIME_EPS_S: f64 = 1.0e-9;

/// The truth over one physics step of `h_s` from `t_s`: the states at its two ends and what the
/// step computed besides (the body's angular acceleration at its RK4 stages). At the run's start,
/// `h_s = 0` and `x0 = x1`: the samples due at `t_s` itself.
#[derive(Debug, Clone, Copy)]
pub struct StepTruth<'a> {
    /// The world (for the poses between the two states).
    pub world: &'a World,
    /// The state at `t_s`.
    pub x0: &'a WorldState,
    /// The state at `t_s + h_s`.
    pub x1: &'a WorldState,
    /// What the step computed besides its end state.
    pub extras: &'a StepExtras,
    /// Start of the step \[s\].
    pub t_s: f64,
    /// Length of the step \[s\] (0 at the start).
    pub h_s: f64,
}

/// A sample handed out as soon as it is taken (a sensor without latency).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Sample {
    /// A gyro sample.
    Gyro(GyroMeasurement),
}

/// Every sensor of a run.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    mocap_vehicle: MocapChannel,
    mocap_structure: MocapChannel,
    gyro: Gyro,
    encoders: [Encoder; 2],
}

impl SensorSuite {
    /// The sensors of validated `params`, each drawing from its own stream of `seed`.
    pub fn new(params: &SensorParams, seed: u64) -> Self {
        let p = params;
        Self {
            mocap_vehicle: MocapChannel::new(
                &p.mocap_vehicle,
                NoiseRng::new(seed, STREAM_MOCAP_VEHICLE),
            ),
            mocap_structure: MocapChannel::new(
                &p.mocap_structure,
                NoiseRng::new(seed, STREAM_MOCAP_STRUCTURE),
            ),
            gyro: Gyro::new(&p.gyro, NoiseRng::new(seed, STREAM_GYRO)),
            encoders: [
                Encoder::new(&p.encoder, NoiseRng::new(seed, STREAM_ENCODER_0)),
                Encoder::new(&p.encoder, NoiseRng::new(seed, STREAM_ENCODER_0 + 1)),
            ],
        }
    }

    /// Every sample due in `(t_s, t_s + h_s]` of the step `truth` (at `t_s` itself when `h_s` is
    /// 0, the first call), each taken at its exact instant: motion capture into its latency
    /// buffers, then the gyro's samples to `sink` in time order. Call once per physics step, times
    /// increasing.
    pub fn observe(&mut self, truth: &StepTruth<'_>, mut sink: impl FnMut(Sample)) {
        let StepTruth { world, x0, x1, extras, t_s, h_s } = *truth;
        let due = |next_due_s: f64| next_due_s <= t_s + h_s + TIME_EPS_S;
        // The poses at the last instant interpolated: the two bodies' captures share their
        // instants at equal rates (the default), and the interpolation gives both bodies' poses,
        // so a structure sample at the vehicle's last instant takes the same numbers without
        // interpolating again (`poses_between` is a function of its arguments alone).
        let mut last = None;
        let mut poses_at = |s: f64| match last {
            Some((s0, poses)) if f64::to_bits(s0) == s.to_bits() => poses,
            _ => {
                let poses = world.poses_between(x0, x1, h_s, s);
                last = Some((s, poses));
                poses
            }
        };
        while due(self.mocap_vehicle.next_due_s()) {
            let s = step_fraction(self.mocap_vehicle.next_due_s(), t_s, h_s);
            let (p, q, _) = poses_at(s);
            self.mocap_vehicle.capture_due(&p, &q);
        }
        while due(self.mocap_structure.next_due_s()) {
            let s = step_fraction(self.mocap_structure.next_due_s(), t_s, h_s);
            let (_, _, (p, q)) = poses_at(s);
            self.mocap_structure.capture_due(&p, &q);
        }
        self.gyro.sample_due_in(
            t_s,
            h_s,
            |s| World::body_rate_between(x0, x1, extras, h_s, s),
            |g| sink(Sample::Gyro(g)),
        );
    }

    /// The newest motion-capture sample of the vehicle delivered by `t_s` (captured at or before
    /// `t_s - latency_s`), `None` before the first delivery.
    pub fn mocap_vehicle(&self, t_s: f64) -> Option<PoseMeasurement> {
        self.mocap_vehicle.latest(t_s)
    }

    /// The newest motion-capture sample of the structure delivered by `t_s`.
    pub fn mocap_structure(&self, t_s: f64) -> Option<PoseMeasurement> {
        self.mocap_structure.latest(t_s)
    }

    /// The encoders' readings of the arm's two joint angles \[rad\] in the vehicle state `x` (one
    /// noise draw each, on its own stream).
    pub fn joint_angles_rad(&mut self, x: &VehicleState) -> [f64; 2] {
        [self.encoders[0].measure(x.q[7]), self.encoders[1].measure(x.q[8])]
    }
}
