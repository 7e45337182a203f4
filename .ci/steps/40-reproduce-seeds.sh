# Issue 11: the paper's observations over 20 noise seeds (the scenarios' and 19 derived), each
# passing on at least 95 % of them, and the structures that cannot be moved held safely over 20
# seeds each (scripts/seeds.sh's second part). Release build (the runs are then about 10 s).
step "release build of the CLI"
cargo build --release -p uam-cli

step "uam reproduce --seeds 20 (every observation >= 95 %)"
target/release/uam reproduce --seeds 20 --min-pass-rate 0.95 --out out/ci-reproduce-seeds

step "unmovable structures: safe hold over 20 seeds"
UAM=target/release/uam bash -c 'set -euo pipefail
for sc in cart-overweight door-locked; do
    for s in $(seq 1 20); do
        "$UAM" run "scenarios/$sc.toml" --seed "$s" --out "out/ci-unmovable/$sc/seed-$s" >/dev/null 2>&1 || true
    done
done'
python3 - <<'PY'
import json, os, sys
bad = []
for sc in ["cart-overweight", "door-locked"]:
    for s in range(1, 21):
        j = json.load(open(f"out/ci-unmovable/{sc}/seed-{s}/summary.json"))
        ok = (j["outcome_detail"]["kind"] == "completed" and not j["structure_moved"]
              and j["max_tilt_deg"] < 50.0 and (j["max_pad_distance_m"] or 9.9) <= 0.3)
        if not ok:
            bad.append(f'{sc} seed {s}: {j["outcome"]}, tilt {j["max_tilt_deg"]:.1f}, pad {j["max_pad_distance_m"]}')
print("\n".join(bad) or "40 of 40 unmovable runs safe")
sys.exit(1 if bad else 0)
PY
