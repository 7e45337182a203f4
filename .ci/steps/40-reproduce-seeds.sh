# Issue 11: the paper's observations over 20 noise seeds (the scenarios' and 19 derived), each
# passing on at least 95 % of them, and the structures that cannot be moved held safely as a
# property: the ignored test `unmovable_structures_over_50_seeds_and_both_steps`
# (crates/uam-run/tests/unmovable.rs): 50 derived seeds of each of cart-overweight, door-locked,
# cart-90kg, cart-42kg-braked, door-locked-85cm and the wall at the default 2 ms, and 50 of cart-overweight and
# door-locked at 1/16 ms, every run safe (docs/SEEDS.md). Release build; the reproduce runs take
# about 10 s, the unmovable test adds about 5 minutes on 2 cores (mostly the 1/16 ms runs).
step "release build of the CLI"
cargo build --release -p uam-cli

step "uam reproduce --seeds 20 (every observation >= 95 %)"
target/release/uam reproduce --seeds 20 --min-pass-rate 0.95 --out out/ci-reproduce-seeds

step "unmovable structures: safe hold over 50 seeds, six structures, 2 ms and 1/16 ms"
cargo test --release -p uam-run --test unmovable -- --include-ignored
