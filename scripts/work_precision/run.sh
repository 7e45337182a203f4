#!/usr/bin/env bash
# Work-precision study (docs/ACCURACY.md): this simulator's cart-42kg run at several physics steps
# and MuJoCo's cart anchor (Euler, RK4, implicitfast) at several steps, each against its own
# 1/16 ms reference; writes $OUT/ours.csv, $OUT/mujoco.csv and docs/figures/work-precision.png.
# VENV (default /tmp/venv-wp) gets mujoco==4.0.1, numpy and matplotlib; the Rust side is the
# release build of crates/uam-run/examples/convergence.rs (best of 3 runs per step).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="${VENV:-/tmp/venv-wp}"
OUT="${OUT:-$ROOT/target/work-precision}"
mkdir -p "$OUT"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q mujoco==4.0.1 numpy matplotlib
fi
cd "$ROOT"
nice -n 10 cargo build --release -q -p uam-run --example convergence
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/convergence"
echo "sim,integrator,dt_s,ee_err_mm,structure_err_mm,att_err_deg,wall_s" > "$OUT/ours.csv"
"$BIN" --repeat 3 scenarios/cart-42kg.toml -- 0.002 0.001 0.0005 0.00025 0.000125 \
  | awk '{print "uam,RK4+events," $2 "," $3 "," $4 "," $5 "," $9}' >> "$OUT/ours.csv"
"$VENV/bin/python" "$HERE/mujoco_wp.py" > "$OUT/mujoco.csv"
"$VENV/bin/python" "$HERE/plot.py" "$OUT/ours.csv" "$OUT/mujoco.csv" "$ROOT/docs/figures/work-precision.png"
cat "$OUT/ours.csv" "$OUT/mujoco.csv"
