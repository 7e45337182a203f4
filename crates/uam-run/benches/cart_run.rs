//! A 10 s cart run, cart-33kg and cart-42kg (the default 2 ms physics step and method, Heun's RK2,
//! with contact, sensors, both controller loops, logging): the goal is at least 1000x faster than
//! real time on one core (docs/PERFORMANCE.md). Beside it, one plant step of 1 ms (the default
//! method, two derivatives, with the pad pressed on the cart's face), to tell the loop's
//! cost from the plant's; and that step chained (each from the last one's result), to show the
//! run's dependent steps cost what independent ones do.
//!
//! `cargo bench -p uam-run --bench cart_run -- --warm-up-time 1 --measurement-time 2`

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;
use std::path::Path;
use uam_run::Scenario;
use uam_run::runner::{prepare, run_setup};
use uam_sim::structures::{CartParams, StructureParams};
use uam_sim::world::World;

fn cart_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    for name in ["cart-33kg", "cart-42kg"] {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
        let scenario = Scenario::from_file(&path).expect("scenario");
        let setup = prepare(&scenario).expect("setup");
        g.bench_function(format!("{name} 10 s"), |b| {
            b.iter(|| {
                let r = run_setup(black_box(&setup), &mut |_| {});
                black_box(r.log.rows.len())
            })
        });
    }
    g.finish();
}

fn plant_step(c: &mut Criterion) {
    let robot = uam_model::RobotParams::from_file(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/s500-2dof.toml"),
    )
    .expect("robot");
    let mut hovering = World::new(robot.clone(), StructureParams::default(), Default::default());
    let vehicle = hovering.vehicle_mut();
    let (v, u) = vehicle.hover(Vector3::new(0.0, 0.0, 1.0), 0.0, &[0.0; 2]).expect("hover");
    let pad = vehicle.end_effector(&v).p_WE;
    let cart = CartParams::default();
    // The cart's face 5 mm inside the pad: in contact, as while pushing.
    let face_x = pad.x + robot.end_effector().pad_radius_m - 0.005;
    let cart = CartParams { position_m: [face_x + cart.length_m / 2.0, pad.y], ..cart };
    let mut plant = World::new(robot, StructureParams::Cart(cart), Default::default());
    let mut x = plant.initial_state(v);
    x.vehicle.v[0] = 0.1;
    let contact = plant.contact_at(&x);
    assert!(contact.active);
    let mut out = x;
    c.bench_function("plant step in contact (1 ms)", |b| {
        b.iter(|| {
            plant.step_from_into(black_box(&x), &contact, &u, 1e-3, &mut out).expect("step");
            black_box(out.vehicle.q[0])
        })
    });
    // The same step chained, each from the last one's result as in a run (the steps above are
    // independent, so the CPU may overlap them); the input stays the same bits.
    let mut chained = x;
    c.bench_function("plant step in contact, chained", |b| {
        b.iter(|| {
            plant.step_from_into(&chained, &contact, &u, 1e-3, &mut out).expect("step");
            chained.vehicle.q[7] = depend(x.vehicle.q[7], out.vehicle.q[0]);
            black_box(chained.vehicle.q[7])
        })
    });
}

/// `value`, with a data dependency on `on` through an integer mask the compiler cannot see is 0
/// (a floating-point `value + 0 * on` could create subnormals, which are slow on x86).
fn depend(value: f64, on: f64) -> f64 {
    f64::from_bits(value.to_bits() | (on.to_bits() & black_box(0)))
}

criterion_group!(benches, cart_run, plant_step);
criterion_main!(benches);
