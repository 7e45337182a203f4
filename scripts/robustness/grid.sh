#!/usr/bin/env bash
# The lag x latency grid (docs/ROBUSTNESS.md): cart-42kg and door-95cm with the TRUE rotor time
# constant and motion-capture latency changed (scenarios/sweeps/lag-latency-{cart,door}.toml), the
# robot file unchanged, every controller of the sweep file over many noise seeds; prints the success
# table (the RESULTS criteria) per point and controller, and fails (exit 1) if the recommended `dob`
# succeeds on fewer than MIN_RATE of the seeds at any point the requirement covers (rotors 20-60 ms
# alone, latency 0-25 ms alone, both together up to 45 ms + 15 ms).
#
#     scripts/robustness/grid.sh                 # 32 seeds per point (sweep seed 100), release build
#     SAMPLES=8 SEED=1 scripts/robustness/grid.sh   # the tuning seeds, faster
#
# Environment: OUT (default out/robustness/grid), SAMPLES (seeds per point, default the files' 32),
# SEED (the sweeps' seed, default the files' 100), JOBS (threads), MIN_RATE (default 0.95),
# CARGO_TARGET_DIR.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT="${OUT:-out/robustness/grid}"
MIN_RATE="${MIN_RATE:-0.95}"
cargo build --release -p uam-cli >&2
UAM="${CARGO_TARGET_DIR:-target}/release/uam"
jobs_arg=()
if [ -n "${JOBS:-}" ]; then jobs_arg=(--jobs "$JOBS"); fi
mkdir -p "$OUT"
for s in cart door; do
  spec="scenarios/sweeps/lag-latency-$s.toml"
  if [ -n "${SAMPLES:-}${SEED:-}" ]; then
    # A copy with the seed count or the sweep seed changed (same folder: relative paths hold).
    tmp="scenarios/sweeps/.lag-latency-$s-tmp.toml"
    sed -e "s/^samples = .*/samples = ${SAMPLES:-32}/" -e "s/^seed = .*/seed = ${SEED:-100}/" "$spec" > "$tmp"
    spec="$tmp"
  fi
  "$UAM" sweep "$spec" --out "$OUT/$s" "${jobs_arg[@]}" > "$OUT/$s.log" 2>&1 || true
  rm -f "scenarios/sweeps/.lag-latency-$s-tmp.toml"
done
python3 - "$OUT" "$MIN_RATE" <<'PY'
import csv, sys
out, min_rate = sys.argv[1], float(sys.argv[2])
required = {"20ms/0", "30ms/0", "40ms/0", "50ms/0", "60ms/0", "30ms/7ms", "30ms/15ms", "30ms/20ms",
            "30ms/25ms", "40ms/10ms", "45ms/15ms"}
ok = True
for s in ["cart", "door"]:
    rows = {}
    ctrls, points = [], []
    for r in csv.DictReader(open(f"{out}/{s}/summary.csv")):
        key = (r["truth"], r["controller"])
        if key in rows:
            continue
        rows[key] = (float(r["success_rate"]), int(r["runs"]))
        if r["controller"] not in ctrls: ctrls.append(r["controller"])
        if r["truth"] not in points: points.append(r["truth"])
    print(f"\n{s} (true rotor time constant / mocap latency; success over noise seeds)")
    print("| point | " + " | ".join(ctrls) + " |")
    print("|---|" + "---|" * len(ctrls))
    for p in points:
        cells = []
        for c in ctrls:
            rate, n = rows[(p, c)]
            cells.append(f"{round(rate * n)}/{n}")
            if c == "dob" and p in required and rate < min_rate:
                ok = False
        print(f"| {p} | " + " | ".join(cells) + " |")
print("\nrequirement (dob >= %.0f %% at every required point): %s" % (100 * min_rate, "PASS" if ok else "FAIL"))
sys.exit(0 if ok else 1)
PY
