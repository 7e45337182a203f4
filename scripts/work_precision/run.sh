#!/usr/bin/env bash
# Work-precision study (docs/ACCURACY.md, "The integrator: work-precision"): this simulator's integrators
# (uam_sim::integrator::Method: rk4, kutta3, ralston3, heun2, midpoint2, ralston2) at the 2 ms
# and 1 ms physics steps on cart-42kg, door-95cm and wall, each against the same method at 1/16 ms
# (same seed), shadowed across ties of the flight software's decisions, with the wall time per run
# (best of 3) and, at 2 ms, callgrind's instruction count
# of the 10 s cart-42kg run; and MuJoCo's cart anchor (Euler, RK4, implicitfast) at several steps
# against its own 1/16 ms run; and every shipped scenario at 2 ms with each method of ALL_METHODS
# (default: kutta3 ralston3 heun2 ralston2) against the same method at 1/16 ms, shadowed across
# ties of the flight software's decisions. Writes $OUT/ours.csv, $OUT/mujoco.csv,
# $OUT/all.csv, docs/figures/work-precision.png and the three CSVs beside it
# (docs/figures/work-precision-{ours,mujoco,all}.csv: the numbers docs/ACCURACY.md quotes).
#
#   scripts/work_precision/run.sh   (BUILD=0 skips the build; MUJOCO=0 reuses MuJoCo's stored points,
#                                    docs/figures/work-precision-mujoco.csv, and needs no MuJoCo run;
#                                    ALL_METHODS="" skips the every-scenario pass)
#
# VENV (default /tmp/venv-wp) gets mujoco==4.0.1, numpy and matplotlib; the Rust side is the
# release build of crates/uam-run/examples/{convergence,callgrind_run}.rs. Steps must be whole
# divisors of the 4 ms attitude and 10 ms position periods (`Scenario` validation), so 2 ms is the
# largest: RK4 at 4 ms cannot run these scenarios (10 ms is not a multiple of 4 ms).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="${VENV:-/tmp/venv-wp}"
OUT="${OUT:-$ROOT/target/work-precision}"
METHODS="${METHODS:-rk4 kutta3 ralston3 heun2 midpoint2 ralston2}"
MUJOCO="${MUJOCO:-1}"
ALL_METHODS="${ALL_METHODS-kutta3 ralston3 heun2 ralston2}"
FIG="$ROOT/docs/figures"
mkdir -p "$OUT"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q mujoco==4.0.1 numpy matplotlib
fi
cd "$ROOT"
[ "${BUILD:-1}" = 0 ] || nice -n 10 cargo build --release -q -p uam-run --example convergence --example callgrind_run
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples"
echo "sim,integrator,scenario,dt_s,ee_err_mm,structure_err_mm,att_err_deg,wall_s,instructions" \
  > "$OUT/ours.csv"
for m in $METHODS; do
  instr=""
  if command -v valgrind > /dev/null; then
    UAM_SIM_INTEGRATOR=$m valgrind --tool=callgrind --callgrind-out-file="$OUT/$m.cg" \
      --toggle-collect='*run_setup_with*' "$BIN/callgrind_run" cart-42kg > /dev/null 2> "$OUT/$m.cg.log"
    instr=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$OUT/$m.cg.log")
  fi
  # The errors: each method against itself at 1/16 ms, shadowed across ties of the flight
  # software's decisions (the example's --shadowed: scenario method dt direct_ee direct_att ee
  # structure attitude ties resolved ties_s); the wall time per run from the plain mode (its 10th
  # column, the fastest of 3).
  "$BIN/convergence" --repeat 3 --method "$m" scenarios/cart-42kg.toml scenarios/door-95cm.toml \
    scenarios/wall.toml -- 0.002 0.001 > "$OUT/plain-$m.txt"
  "$BIN/convergence" --method "$m" --shadowed 8 scenarios/cart-42kg.toml scenarios/door-95cm.toml \
    scenarios/wall.toml -- 0.002 0.001 \
    | awk -v i="$instr" 'NR == FNR {wall[$1 " " $3] = $10; next}
        $1 != "summary" {n = ($3 == 0.002 && $1 == "cart-42kg") ? i : "";
        print "uam," $2 "," $1 "," $3 "," $6 "," $7 "," $8 "," wall[$1 " " $3] "," n}' \
        "$OUT/plain-$m.txt" - >> "$OUT/ours.csv"
done
# Every shipped scenario at the 2 ms default, each against the same method at 1/16 ms, shadowed
# across ties of the flight software's decisions (docs/ACCURACY.md, "How the error is measured";
# the example's --shadowed: columns scenario method dt direct_ee direct_att ee structure attitude
# ties resolved ties_s).
echo "sim,integrator,scenario,dt_s,ee_err_mm,structure_err_mm,att_err_deg,ties,resolved" > "$OUT/all.csv"
for m in $ALL_METHODS; do
  "$BIN/convergence" --method "$m" --shadowed 8 scenarios/*.toml -- 0.002 \
    | awk '$1 != "summary" {print "uam," $2 "," $1 "," $3 "," $6 "," $7 "," $8 "," $9 "," $10}' >> "$OUT/all.csv"
done
if [ "$MUJOCO" = 1 ]; then
  "$VENV/bin/python" "$HERE/mujoco_wp.py" > "$OUT/mujoco.csv"
elif [ ! -s "$OUT/mujoco.csv" ]; then
  cp "$FIG/work-precision-mujoco.csv" "$OUT/mujoco.csv"
fi
"$VENV/bin/python" "$HERE/plot.py" "$OUT/ours.csv" "$OUT/mujoco.csv" "$FIG/work-precision.png"
cp "$OUT/ours.csv" "$FIG/work-precision-ours.csv"
cp "$OUT/mujoco.csv" "$FIG/work-precision-mujoco.csv"
[ -z "$ALL_METHODS" ] || cp "$OUT/all.csv" "$FIG/work-precision-all.csv"
cat "$OUT/ours.csv" "$OUT/mujoco.csv"
