#!/usr/bin/env bash
# Regenerates controllers/*.toml (and their .history.csv): `uam tune` of pd, pid, dob-f and dob with
# the same budget, on the same training set (the paper's nominal experiments, training noise seeds
# derived from the tune seed, never the scenarios' own) and the same objective
# (crates/uam-sweep/src/tune.rs, docs/TUNING.md). From the repository root:
#
#     scripts/tune.sh
#
# Environment: BUDGET (runs per controller, default 1000), SEEDS (training seeds per scenario,
# default 2), SEED (default 1), JOBS (threads, default all cores), CARGO_TARGET_DIR (as for cargo).
set -euo pipefail
cd "$(dirname "$0")/.."
BUDGET="${BUDGET:-1000}"
SEEDS="${SEEDS:-2}"
SEED="${SEED:-1}"
JOBS="${JOBS:-0}"
cargo build --release -p uam-cli
UAM="${CARGO_TARGET_DIR:-target}/release/uam"
jobs_arg=()
if [ "$JOBS" != "0" ]; then jobs_arg=(--jobs "$JOBS"); fi
mkdir -p controllers
training=(scenarios/wall.toml scenarios/cart-33kg.toml scenarios/cart-42kg.toml
          scenarios/door-95cm.toml scenarios/door-85cm.toml)
for c in pd pid dob-f dob; do
  "$UAM" tune "${training[@]}" --controller "$c" --budget "$BUDGET" --seeds "$SEEDS" \
    --seed "$SEED" "${jobs_arg[@]}" --out "controllers/$c.toml"
done
