//! One full controller tick: a position-loop tick (velocity estimate, reference generator, horizontal
//! and altitude DOBs) plus an attitude-loop tick (P-PID, attitude DOB, allocation).
//!
//! `dob` (the recommended design: rotor-lag models, delay lines, measured tilt, gyro rate) beside
//! `dob-paper` (the printed design) and `pd` (no observers) price what the observers and the robust
//! nominal models cost per tick.
//!
//! Two input sets, both held constant (the bench has no plant):
//! - `hover`: at rest at the reference, level, so every observer is quiet (the common case);
//! - `blocked`: pushing a surface that does not move while the attitude never changes, so the
//!   observers wind up into their saturations and the allocation clips (the slowest paths: tanh,
//!   full allocation with priorities).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    SurfaceMeasurement, Variant, VehicleNominal,
};

fn setup(
    variant: Variant,
    blocked: bool,
) -> (Controller, PositionMeasurement, AttitudeMeasurement) {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), variant)
            .unwrap();
    let mut c = Controller::new(params);
    let e = if blocked { [0.01, 0.2, 0.0] } else { [0.0; 3] };
    let pm = PositionMeasurement {
        t_s: 0.0,
        p_WC: [0.0, 0.0, 1.0],
        p_WE: [0.45, 0.0, 0.95],
        euler_rad: e,
        surface: blocked.then_some(SurfaceMeasurement { p_WS: [0.46, 0.0, 0.95], yaw_s_rad: 0.0 }),
    };
    let am =
        AttitudeMeasurement { euler_rad: e, omega_B_rad_s: [0.0; 3], joint_rad: [-e[0], -e[1]] };
    for _ in 0..1000 {
        c.position_tick(&pm);
        c.attitude_tick(&am);
    }
    (c, pm, am)
}

fn bench(cr: &mut Criterion) {
    for blocked in [false, true] {
        for variant in [Variant::Dob, Variant::DobPaper, Variant::Pd] {
            let (mut c, pm, am) = setup(variant, blocked);
            let name = format!("full_tick_{variant}_{}", if blocked { "blocked" } else { "hover" });
            cr.bench_function(&name, |b| {
                b.iter(|| {
                    let p = c.position_tick(black_box(&pm));
                    let a = c.attitude_tick(black_box(&am));
                    black_box((p.thrust_n, a.rotor_thrust_n))
                })
            });
        }
    }
    let (mut c, pm, am) = setup(Variant::Dob, false);
    cr.bench_function("position_tick_dob_hover", |b| {
        b.iter(|| black_box(c.position_tick(black_box(&pm)).thrust_n))
    });
    cr.bench_function("attitude_tick_dob_hover", |b| {
        b.iter(|| black_box(c.attitude_tick(black_box(&am)).rotor_thrust_n))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
