#!/usr/bin/env bash
# Which of the recommended DOB's four changes carries which case (docs/ROBUSTNESS.md, "Ablation"):
# the `dob` controller with each change switched off in turn (`dob.model_rotor_lag`,
# `dob.horizontal_measured_tilt`, `dob.position_delay_s`, `dob.attitude_rate_from_gyro`; all off is
# the printed design), at the hard
# points of the lag x latency grid, on cart-42kg and door-95cm; prints the success table.
#
#     scripts/robustness/ablation.sh            # 8 seeds per point (sweep seed 100)
#
# Environment: OUT (default out/robustness/ablation), SAMPLES (default 8), SEED (default 100), JOBS.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT="${OUT:-out/robustness/ablation}"
cargo build --release -p uam-cli >&2
UAM="${CARGO_TARGET_DIR:-target}/release/uam"
jobs_arg=()
if [ -n "${JOBS:-}" ]; then jobs_arg=(--jobs "$JOBS"); fi
mkdir -p "$OUT"
for s in cart door; do
  if [ $s = cart ]; then sc=cart-42kg; else sc=door-95cm; fi
  spec="scenarios/sweeps/.ablation-$s-tmp.toml"
  cat > "$spec" <<TOML
name = "ablation-$s"
scenario = "../$sc.toml"
seed = ${SEED:-100}
samples = ${SAMPLES:-8}
controllers = ["dob"]

[[grid]]
name = "truth"
paths = ["robot.rotors.0.time_constant_s", "robot.rotors.1.time_constant_s", "robot.rotors.2.time_constant_s", "robot.rotors.3.time_constant_s", "sensors.mocap.latency_s"]
values = [[0.03, 0.03, 0.03, 0.03, 0.007], [0.06, 0.06, 0.06, 0.06, 0.0], [0.03, 0.03, 0.03, 0.03, 0.025], [0.045, 0.045, 0.045, 0.045, 0.015]]
labels = ["30ms/7ms", "60ms/0", "30ms/25ms", "45ms/15ms"]

[[grid]]
name = "change_off"
paths = ["controller_config.dob.model_rotor_lag", "controller_config.dob.horizontal_measured_tilt", "controller_config.dob.position_delay_s", "controller_config.dob.attitude_rate_from_gyro"]
values = [[true, true, 0.011, true], [false, true, 0.011, true], [true, false, 0.011, true], [true, true, 0.0, true], [true, true, 0.011, false], [false, false, 0.0, false]]
labels = ["none", "rotor_lag", "measured_tilt", "position_delay", "gyro_rate", "all"]
TOML
  "$UAM" sweep "$spec" --out "$OUT/$s" "${jobs_arg[@]}" > "$OUT/$s.log" 2>&1 || true
  rm -f "$spec"
done
python3 - "$OUT" <<'PY'
import csv, sys
out = sys.argv[1]
for s in ["cart", "door"]:
    rows, pts, offs = {}, [], []
    for r in csv.DictReader(open(f"{out}/{s}/summary.csv")):
        k = (r["truth"], r["change_off"])
        if k not in rows:
            rows[k] = (float(r["success_rate"]), int(r["runs"]))
        if r["truth"] not in pts: pts.append(r["truth"])
        if r["change_off"] not in offs: offs.append(r["change_off"])
    print(f"\n{s}: dob with one change switched off (success over noise seeds)")
    print("| point | " + " | ".join(f"off: {o}" for o in offs) + " |")
    print("|---|" + "---|" * len(offs))
    for p in pts:
        print(f"| {p} | " + " | ".join(f"{round(rows[(p, o)][0] * rows[(p, o)][1])}/{rows[(p, o)][1]}" for o in offs) + " |")
PY
