//! Sweep throughput (docs/EXPERIMENTS.md, "Performance goals": 1000 cart runs of 10 s in under a minute on 2 cores).
//!
//! One iteration runs a batch of 16 full-length 10 s cart runs (42 kg cart, `dob-f`, which flies the
//! whole 10 s) through [`uam_sweep::execute`] on 2 threads, with the robustness sweep's
//! uncertainty draws; the time for 1000 runs is 1000/16 times the iteration time.
//! Run: `cargo bench -p uam-sweep --bench sweep -- --warm-up-time 1 --measurement-time 2`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::path::Path;
use uam_sweep::{Shard, SweepSpec, execute, run_planned};

const BATCH: u64 = 16;

fn spec() -> SweepSpec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = format!(
        r#"
scenario = "{}"
seed = 1
samples = {BATCH}
controllers = ["dob-f"]
[[param]]
path = "robot.base.mass_kg"
mode = "scale"
kind = "uniform"
low = 0.8
high = 1.2
[[param]]
path = "sensors.mocap.latency_s"
kind = "uniform"
low = 0.0
high = 0.02
"#,
        root.join("scenarios/cart-42kg.toml").display()
    );
    SweepSpec::from_str_at(&text, &root.join("scenarios/sweeps/bench.toml")).expect("bench sweep")
}

fn bench(c: &mut Criterion) {
    let spec = spec();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("16 cart runs of 10 s, 2 threads", |b| {
        b.iter(|| {
            let t = execute(&spec, Shard::ALL, 2, run_planned, &|| {}).expect("sweep");
            assert_eq!(t.rows.len() as u64, BATCH);
            t
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
