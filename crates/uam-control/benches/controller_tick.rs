//! One full controller tick: a position-loop tick (velocity estimate, reference generator, horizontal
//! and altitude DOBs) plus an attitude-loop tick (P-PID, attitude DOB, allocation), `dob` variant,
//! in the push phase. Also each loop alone, and the `pd` variant for comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    SurfaceMeasurement, Variant, VehicleNominal,
};

fn pushing_controller(variant: Variant) -> (Controller, PositionMeasurement, AttitudeMeasurement) {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), variant)
            .unwrap();
    let mut c = Controller::new(params);
    let pm = PositionMeasurement {
        t_s: 0.0,
        p_c_W: [0.0, 0.0, 1.0],
        p_e_W: [0.45, 0.0, 0.95],
        euler_rad: [0.01, 0.2, 0.0],
        surface: Some(SurfaceMeasurement { p_s_W: [0.46, 0.0, 0.95], yaw_s_rad: 0.0 }),
    };
    let am = AttitudeMeasurement {
        euler_rad: [0.01, 0.2, 0.0],
        omega_B_rad_s: [0.05, -0.1, 0.02],
        joint_rad: [-0.01, -0.2],
    };
    for _ in 0..100 {
        c.position_tick(&pm);
        c.attitude_tick(&am);
    }
    (c, pm, am)
}

fn bench(cr: &mut Criterion) {
    for variant in [Variant::Dob, Variant::Pd] {
        let (mut c, pm, am) = pushing_controller(variant);
        cr.bench_function(&format!("full_tick_{variant}"), |b| {
            b.iter(|| {
                let p = c.position_tick(black_box(&pm));
                let a = c.attitude_tick(black_box(&am));
                black_box((p.thrust_n, a.rotor_thrust_n))
            })
        });
    }
    let (mut c, pm, am) = pushing_controller(Variant::Dob);
    cr.bench_function("position_tick_dob", |b| {
        b.iter(|| black_box(c.position_tick(black_box(&pm)).thrust_n))
    });
    cr.bench_function("attitude_tick_dob", |b| {
        b.iter(|| black_box(c.attitude_tick(black_box(&am)).rotor_thrust_n))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
