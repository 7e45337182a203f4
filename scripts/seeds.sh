#!/usr/bin/env bash
# The paper's observations beyond one seed, and the structures that cannot be moved.
#
#   scripts/seeds.sh [N_SEEDS] [N_UNMOVABLE] [OUT]     (defaults 30, 50, out/seeds)
#
# 1. `uam reproduce --seeds N --skip-shipped` at the default physics step and again at 1/16 ms:
#    each experiment over N derived noise seeds (none of them the shipped one); fails if any
#    observation passes on fewer than 95 % of the seeds (report.md in OUT/default, OUT/fine).
# 2. The structures that cannot be moved over N_UNMOVABLE seeds each (seeds 1..N_UNMOVABLE): the
#    shipped cart-overweight and door-locked, the variants nobody tuned for (cart-90kg,
#    cart-42kg-braked, door-locked-85cm) and the wall, at the default step; cart-overweight and
#    door-locked again at 1/16 ms. Every run must be safe: completed, the structure not moved, tilt
#    under 50 deg, the pad within 0.3 m of the face after first contact, a hold force above 5 N
#    reported. Prints the hold forces.
# N_SEEDS = 0 skips part 1 (CI step 40 runs `uam reproduce --seeds 20` itself).
# docs/SEEDS.md is then `scripts/seeds_md.py OUT > docs/SEEDS.md` (every number from OUT's files).
# Uses target/release/uam (built here with `cargo build --release -p uam-cli` if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-30}
NU=${2:-50}
OUT=${3:-out/seeds}
UAM=${UAM:-target/release/uam}
[ -x "$UAM" ] || cargo build --release -p uam-cli
mkdir -p "$OUT"
status=0
for step in default fine; do
    [ "$N" -gt 0 ] || break
    extra=()
    [ "$step" = fine ] && extra=(--physics-dt-s 0.0000625)
    echo "== reproduce over $N seeds, physics step: $step"
    if ! "$UAM" reproduce --seeds "$N" --skip-shipped "${extra[@]}" --out "$OUT/$step"; then status=1; fi
done
FINE_DIR="$OUT/fine-scenarios"
mkdir -p "$FINE_DIR"
for sc in cart-overweight door-locked; do
    # The same scenario at 1/16 ms (its robot path made absolute).
    sed "s#^robot = \"\.\./#robot = \"$PWD/#" "scenarios/$sc.toml" > "$FINE_DIR/$sc-fine.toml"
    printf '\n[timing]\nphysics_dt_s = 0.0000625\n' >> "$FINE_DIR/$sc-fine.toml"
done
for sc in cart-overweight door-locked cart-90kg cart-42kg-braked door-locked-85cm wall \
    cart-overweight-fine door-locked-fine; do
    file="scenarios/$sc.toml"
    [ -f "$file" ] || file="$FINE_DIR/$sc.toml"
    echo "== $sc over $NU seeds (safe hold expected)"
    seq 1 "$NU" | xargs -P "${JOBS:-2}" -I{} sh -c \
        "\"$UAM\" run \"$file\" --seed {} --out \"$OUT/$sc/seed-{}\" >/dev/null 2>&1 || true"
    python3 - "$OUT/$sc" "$NU" <<'PY' || status=1
import json, sys, os
d, n = sys.argv[1], int(sys.argv[2])
safe, forces, bad = 0, [], []
for s in range(1, n + 1):
    j = json.load(open(os.path.join(d, f"seed-{s}", "summary.json")))
    ok = (j["outcome_detail"]["kind"] == "completed" and not j["structure_moved"]
          and j["max_tilt_deg"] < 50.0 and (j["max_pad_distance_m"] or 9.9) < 0.3
          and (j["hold_force_n"] or 0.0) > 5.0)
    safe += ok
    if j["hold_force_n"] is not None:
        forces.append(j["hold_force_n"])
    if not ok:
        bad.append(f'seed {s}: {j["outcome"]}, moved {j["structure_moved"]}, tilt {j["max_tilt_deg"]:.1f} deg, pad {j["max_pad_distance_m"]}, hold {j["hold_force_n"]} N')
    print(f'seed {s:3d}: {j["outcome"]}; max tilt {j["max_tilt_deg"]:.1f} deg; max pad distance {j["max_pad_distance_m"] or float("nan"):.3f} m; hold force {j["hold_force_n"] or float("nan"):.1f} N')
forces.sort()
print(f"{os.path.basename(d)}: {safe}/{n} safe; hold force median {forces[len(forces)//2] if forces else float('nan'):.1f} N, range {forces[0] if forces else float('nan'):.1f}-{forces[-1] if forces else float('nan'):.1f} N")
for b in bad:
    print("UNSAFE", b)
sys.exit(0 if safe == n else 1)
PY
done
exit $status
