//! Speed of the multibody algorithms on the default 8-DoF robot (goal: forward dynamics <= 0.5 us).
//! Run: `cargo bench -p uam-model --bench dynamics -- --warm-up-time 1 --measurement-time 2`.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use uam_model::*;

fn state() -> (RobotParams, ConfigVector, VelocityVector, VelocityVector) {
    let robot =
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .unwrap();
    let mut q = ConfigVector::zeros();
    let quat = nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7);
    q[0] = 0.3;
    q[2] = 1.2;
    q[3] = quat.coords.x;
    q[4] = quat.coords.y;
    q[5] = quat.coords.z;
    q[6] = quat.coords.w;
    q[7] = 0.3;
    q[8] = -0.5;
    let mut v = VelocityVector::zeros();
    v.as_mut_slice()[..8].copy_from_slice(&[0.3, -0.1, 0.2, 0.5, -0.4, 0.3, 1.0, -0.7]);
    let mut tau = VelocityVector::zeros();
    tau[2] = 25.0;
    tau[6] = 0.1;
    (robot, q, v, tau)
}

fn bench(c: &mut Criterion) {
    let (robot, q, v, tau) = state();
    let mut data = Data::new();
    let ext = [ExternalForce::at_point(
        2,
        nalgebra::Vector3::new(0.7, 0.0, 1.1),
        nalgebra::Vector3::new(-5.0, 0.0, 0.0),
    )];
    c.bench_function("forward_dynamics (written-out pass), 8 DoF", |b| {
        b.iter(|| {
            forward_dynamics(&robot, &mut data, black_box(&q), black_box(&v), black_box(&tau), &[])
        })
    });
    // The reference path the base-frame pass replaced: CRBA, RNEA (each computing the kinematics)
    // and the dense 8x8 LDL^T.
    c.bench_function("reference forward dynamics (CRBA + RNEA + LDLt), 8 DoF", |b| {
        b.iter(|| {
            let m = mass_matrix(&robot, &mut data, black_box(&q));
            let h = bias(&robot, &mut data, black_box(&q), black_box(&v));
            uam_model::forward_dynamics::ldlt_solve(&m, &(black_box(tau) - h), 8)
        })
    });
    c.bench_function("forward_dynamics with a pad contact force, 8 DoF", |b| {
        b.iter(|| {
            forward_dynamics(
                &robot,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&tau),
                black_box(&ext),
            )
        })
    });
    // Chained calls (each input depends on the last output, as in an integrator's stages): the
    // latency of one call rather than the throughput of overlapped ones.
    let mut q_chain = q;
    c.bench_function("forward_dynamics, 8 DoF, chained", |b| {
        b.iter(|| {
            let a = forward_dynamics(&robot, &mut data, &q_chain, &v, &tau, &[]).expect("fd");
            q_chain[7] = depend(q[7], a[0]);
            black_box(q_chain[7])
        })
    });
    c.bench_function("forward_kinematics, 8 DoF", |b| {
        b.iter(|| forward_kinematics(&robot, &mut data, black_box(&q)))
    });
    let m = mass_matrix(&robot, &mut data, &q);
    c.bench_function("ldlt_solve 8x8", |b| {
        b.iter(|| uam_model::forward_dynamics::ldlt_solve(black_box(&m), black_box(&tau), 8))
    });
    c.bench_function("mass_matrix (CRBA), 8 DoF", |b| {
        b.iter(|| mass_matrix(&robot, &mut data, black_box(&q)))
    });
    c.bench_function("bias (RNEA), 8 DoF", |b| {
        b.iter(|| bias(&robot, &mut data, black_box(&q), black_box(&v)))
    });
}

/// `value`, with a data dependency on `on` through an integer mask the compiler cannot see is 0
/// (a floating-point `value + 0 * on` could create subnormals, which are slow on x86).
fn depend(value: f64, on: f64) -> f64 {
    f64::from_bits(value.to_bits() | (on.to_bits() & black_box(0)))
}

criterion_group!(benches, bench);
criterion_main!(benches);
