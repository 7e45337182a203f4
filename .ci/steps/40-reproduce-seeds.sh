# The paper's observations over 20 noise seeds (the scenarios' and 19 derived), each passing on
# every one of them (README.md: all 42 pass on 100 % of the seeds; docs/CLAIMS.md), and the structures that cannot be moved held safely as a
# property: 50 derived seeds of each of cart-overweight, door-locked, cart-90kg, cart-42kg-braked,
# door-locked-85cm and the wall at the default 2 ms, and 50 of cart-overweight and door-locked at
# 1/16 ms, every run safe (docs/SEEDS.md). The property runs through the release `uam` binary
# (`scripts/seeds.sh 0 50`: `uam run --seed`, the same checks as the ignored test
# `unmovable_structures_over_50_seeds_and_both_steps` in crates/uam-run/tests/unmovable.rs), so
# CI builds no second release binary for it. The release build of the CLI (a no-op after step 20)
# stays for running this step alone; the runs take about 2-4 minutes on 2 cores (mostly
# the 1/16 ms runs). Step 20 built the binary already; steps 50, 55 and 70 use it too.
step "release build of the CLI"
cargo build --release -p uam-cli

step "uam reproduce --seeds 20 (every observation on every seed set, as README.md states)"
target/release/uam reproduce --seeds 20 --min-pass-rate 1.0 --out out/ci-reproduce-seeds

step "unmovable structures: safe hold over 50 seeds, six structures, 2 ms and 1/16 ms"
UAM=target/release/uam scripts/seeds.sh 0 50 out/ci-unmovable > out/ci-unmovable.log || {
    grep -E "UNSAFE|safe;" out/ci-unmovable.log; exit 1; }
grep -E "safe;" out/ci-unmovable.log
step "step convergence: every shipped scenario at 2 ms within 1 mm and 0.2 deg of its 1/16 ms run at every row (shadowed across ties of the controller's decisions), on its shipped seed; cart-42kg, door-95cm, wall, door-85cm, box-straight on seeds 1-10 (release)"
cargo test --release -p uam-run --test convergence -- --ignored   # both ignored tests: every scenario (shipped seed), five over seeds 1-10
