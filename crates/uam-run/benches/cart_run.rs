//! A 10 s cart run (1 ms RK4 physics with contact, sensors, both controller loops, logging):
//! the goal is at least 1000x faster than real time on one core (EXPERIMENTS.md).
//!
//! `cargo bench -p uam-run --bench cart_run -- --warm-up-time 1 --measurement-time 2`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use uam_run::Scenario;
use uam_run::runner::{prepare, run_setup};

fn cart_run(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cart-33kg.toml");
    let scenario = Scenario::from_file(&path).expect("scenario");
    let setup = prepare(&scenario).expect("setup");
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("cart-33kg 10 s", |b| {
        b.iter(|| {
            let r = run_setup(black_box(&setup), &mut |_| {});
            black_box(r.log.rows.len())
        })
    });
    g.finish();
}

criterion_group!(benches, cart_run);
criterion_main!(benches);
