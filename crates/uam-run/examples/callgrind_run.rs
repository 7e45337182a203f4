//! A fixed workload for instruction counts (valgrind's callgrind): one 10 s `cart-33kg` run (or
//! the shipped scenario named by an argument, e.g. `cart-42kg`), the same as the `cart_run`
//! bench, without Criterion around it. A shared machine disturbs wall-clock
//! benches; instruction counts it does not.
//!
//! ```text
//! CARGO_PROFILE_RELEASE_DEBUG=1 cargo build --release -p uam-run --example callgrind_run
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/run.cg --toggle-collect='*run_setup_with*' \
//!     $CARGO_TARGET_DIR/release/examples/callgrind_run
//! callgrind_annotate /tmp/run.cg | head -40
//! ```
//! A numeric argument runs it that many times (for sampling profilers such as
//! `perf record -e cpu-clock`); any other argument names the scenario (`scenarios/NAME.toml`).
//! Prints the number of log rows and the final pad x, so the work cannot be optimized away.

use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.iter().find(|a| a.parse::<usize>().is_err()).map_or("cart-33kg", |a| a);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let scenario = uam_run::Scenario::from_file(&path).expect("the shipped scenario loads");
    let setup = uam_run::runner::prepare(&scenario).expect("the shipped scenario prepares");
    let runs: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(1);
    let run = || uam_run::runner::run_setup(std::hint::black_box(&setup), &mut |_| {});
    let r = (1..runs).fold(run(), |_, _| run());
    let last = r.log.rows.last().map_or(f64::NAN, |row| row.pe_x_m);
    println!("{} rows, final x {last:.6} m", r.log.rows.len());
}
