#!/usr/bin/env bash
# Regenerates docs/RESULTS.md and docs/figures/ from scratch: the controller comparison on every
# experiment, the two robustness sweeps (cart, door; 500 draws x 5 controllers each) and the
# Theorem-1 sweep. One command, from the repository root:
#
#     scripts/results.sh            # about 5-10 minutes on 2 cores
#
# With the tuned gains of controllers/*.toml (scripts/tune.sh makes them): the comparison again
# with each baseline tuned, the paper's experiments over HELDOUT held-out noise seeds at the shared
# calibration and tuned, and the robustness sweeps again with the tuned gains (the same draws).
#
# Environment: OUT (work folder, default out/results), JOBS (threads, default all cores),
# HELDOUT (held-out seeds per experiment, default 8), SAMPLES (the robustness sweeps' first N draws
# only, the same draws for the shared and the tuned gains; default: all 500), THROUGHPUT (0: skip
# the throughput sweep), CARGO_TARGET_DIR (as for cargo). Needs cargo and python3 (for the text
# of RESULTS.md only).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-out/results}"
JOBS="${JOBS:-0}"
HELDOUT="${HELDOUT:-8}"
SAMPLES="${SAMPLES:-}"
THROUGHPUT="${THROUGHPUT:-1}"
# RESUME=1 keeps OUT and does not rerun the shared-calibration runs already there; SHARED_ONLY=1
# stops after them (the tuned runs and the text need controllers/*.toml).
RESUME="${RESUME:-0}"
SHARED_ONLY="${SHARED_ONLY:-0}"
# The sweep file to run: the shipped one, or for SAMPLES=N a copy of a robustness sweep with its
# first N draws (a draw depends only on the sweep seed and its index, so these are the full
# sweep's first N).
sweep_file() {
  if [ -n "$SAMPLES" ] && [[ $1 == robustness-* ]]; then
    mkdir -p "$OUT/sweep-files"
    sed -e "s|^samples = .*|samples = $SAMPLES|" \
        -e "s|^scenario = \"\.\./|scenario = \"$PWD/scenarios/|" \
        "scenarios/sweeps/$1.toml" > "$OUT/sweep-files/$1.toml"
    echo "$OUT/sweep-files/$1.toml"
  else
    echo "scenarios/sweeps/$1.toml"
  fi
}
# UAM: a uam binary to use instead of building one.
if [ -z "${UAM:-}" ]; then
  cargo build --release -p uam-cli
  UAM="${CARGO_TARGET_DIR:-target}/release/uam"
fi
jobs_arg=()
if [ "$JOBS" != "0" ]; then jobs_arg=(--jobs "$JOBS"); fi
# Only the figures this script writes (docs/figures/work-precision.png is scripts/work_precision's).
if [ "$RESUME" != 1 ]; then
  rm -rf "$OUT"
  rm -f docs/figures/compare-*.png docs/figures/robustness-*-success.png docs/figures/theorem1*.png
  if [ "$THROUGHPUT" != 0 ]; then rm -f docs/figures/throughput-cart-success.png; fi
fi
mkdir -p "$OUT" docs/figures
# THROUGHPUT=0 quotes the previous measurement (with its commit) instead of measuring again.
if [ ! -f "$OUT/RESULTS.previous.md" ]; then cp docs/RESULTS.md "$OUT/RESULTS.previous.md" 2>/dev/null || true; fi

for s in wall cart-33kg cart-42kg door-95cm door-85cm; do
  if [ "$RESUME" = 1 ] && [ -f "$OUT/compare/$s/compare.csv" ]; then continue; fi
  "$UAM" compare "scenarios/$s.toml" --out "$OUT/compare/$s" > /dev/null
  cp "$OUT/compare/$s/overlay.png" "docs/figures/compare-$s.png"
done

for sw in throughput-cart robustness-cart robustness-door theorem1 theorem1-attitude; do
  if [ "$sw" = throughput-cart ] && [ "$THROUGHPUT" = 0 ]; then continue; fi
  if [ "$RESUME" = 1 ] && [ -f "$OUT/sweeps/$sw/wall_s.txt" ]; then continue; fi
  start=$(date +%s.%N)
  "$UAM" sweep "$(sweep_file "$sw")" --out "$OUT/sweeps/$sw" "${jobs_arg[@]}" || true
  end=$(date +%s.%N)
  python3 -c "print(f'{$end - $start:.1f}')" > "$OUT/sweeps/$sw/wall_s.txt"
  cp "$OUT/sweeps/$sw/success.png" "docs/figures/$sw-success.png"
  if [ -f "$OUT/sweeps/$sw/plot.png" ]; then cp "$OUT/sweeps/$sw/plot.png" "docs/figures/$sw.png"; fi
done
if [ "$SHARED_ONLY" = 1 ]; then echo "shared-calibration runs done in $OUT"; exit 0; fi

# The tuned gains: one file per tuned controller, each applied to the runs of its controller only.
tuned=(pd pid dob-f dob)
files=()
for c in "${tuned[@]}"; do files+=(--controller-file "controllers/$c.toml"); done
for s in wall cart-33kg cart-42kg door-95cm door-85cm; do
  "$UAM" compare "scenarios/$s.toml" --controllers pd,pid,dob-f,dob "${files[@]}" \
    --out "$OUT/compare-tuned/$s" > /dev/null
  # Held-out noise seeds: a sweep without parameters draws only the noise seed of each sample
  # (from the sweep seed 7919, not the tune's training seeds nor the scenario's own).
  mkdir -p "$OUT/heldout"
  printf 'name = "heldout-%s"\nscenario = "%s"\nseed = 7919\nsamples = %s\ncontrollers = ["pd", "pid", "dob-f", "dob-paper", "dob"]\n' \
    "$s" "$PWD/scenarios/$s.toml" "$HELDOUT" > "$OUT/heldout/$s.toml"
  "$UAM" sweep "$OUT/heldout/$s.toml" --out "$OUT/heldout/shared/$s" "${jobs_arg[@]}" > /dev/null 2>&1 || true
  "$UAM" sweep "$OUT/heldout/$s.toml" --out "$OUT/heldout/tuned/$s" "${files[@]}" "${jobs_arg[@]}" > /dev/null 2>&1 || true
done
for sw in robustness-cart robustness-door; do
  start=$(date +%s.%N)
  "$UAM" sweep "$(sweep_file "$sw")" --out "$OUT/sweeps-tuned/$sw" "${files[@]}" "${jobs_arg[@]}" || true
  end=$(date +%s.%N)
  python3 -c "print(f'{$end - $start:.1f}')" > "$OUT/sweeps-tuned/$sw/wall_s.txt"
done


python3 - "$OUT" "$SAMPLES" > docs/RESULTS.md <<'PY'
import csv, json, sys, os, subprocess, tomllib
out = sys.argv[1]
samples = sys.argv[2]
reduced = (f" (its first {samples} draws: `SAMPLES={samples} scripts/results.sh`; the shipped file has 500)"
           if samples else "")
def read(p): return open(p).read()
def rows(p): return list(csv.DictReader(open(p)))
commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
print("# Results: evidence beyond the paper\n")
env = " ".join(x for x in [f"SAMPLES={samples}" if samples else "",
                            "THROUGHPUT=0" if not os.path.exists(f"{out}/sweeps/throughput-cart/runs.csv") else ""] if x)
print(f"Generated by `{env + ' ' if env else ''}scripts/results.sh` (commit `{commit}`); every number and figure below comes from "
      "that one command, from seeded runs (same commit and seed, same numbers). Figures are in "
      "`docs/figures/`; the raw tables (`runs.csv` per sweep, `compare.csv` per experiment) are in the "
      f"script's work folder (`{out}`).\n")
print("Controllers (docs/CONTROLLER.md): `pd` (outer loops only), `pid` (PX4-style cascade with integral action), "
      "`dob-f` (DOB on the fully-actuated part only), `dob-paper` (the paper's printed design: both DOBs), `dob` "
      "(the recommended: both DOBs with the rotor lag, the position delay and the measured tilt in their nominal models "
      "and the gyro rate in the attitude DOB, docs/ROBUSTNESS.md). "
      "A run **succeeds** when "
      "it flies the whole duration, its tilt stays under 50 deg, the pad stays in contact at least 80 % of the "
      "pushing phase, the pad never goes more than 0.5 m from the push target after first contact, and the "
      "structure moves (cart >= 0.3 m, door >= 15 deg).\n")

print("## 1. Controller comparison on the paper's experiments\n")
print("Same scenario and seed for every controller (`uam compare scenarios/<id>.toml`). "
      "`tracking_rms_m` includes the reference's intended penetration into the surface while pushing; "
      "`theorem1_deviation_m` is sup_t |q_u - q_u_bar| against the nominal closed loop (7).\n")
wins = []
for s in ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"]:
    p = f"{out}/compare/{s}/compare.md"
    md = read(p).split("\n", 2)[2]
    print(f"### `{s}`\n\n{md}\n![{s}](figures/compare-{s}.png)\n")
    r = {x["controller"]: x for x in rows(f"{out}/compare/{s}/compare.csv")}
    wins.append((s, [c for c in r if r[c]["success"] == "yes"]))
print("Successful controllers per experiment: " + "; ".join(
    f"`{s}`: {', '.join(w) if w else 'none'}" for s, w in wins) + ".\n")

# ---- Tuned baselines ------------------------------------------------------------------------
EXPS = ["wall", "cart-33kg", "cart-42kg", "door-95cm", "door-85cm"]
TUNED = ["pd", "pid", "dob-f", "dob"]
ALLC = ["pd", "pid", "dob-f", "dob-paper", "dob"]
files = {c: tomllib.load(open(f"controllers/{c}.toml", "rb")) for c in TUNED}
hist = {c: rows(f"controllers/{c}.history.csv") for c in TUNED}
t0 = files["pid"]["tuned"]
print("## 1b. Every baseline tuned: equal terms\n")
print("**The same reference generator and safety envelope.** Every variant runs the same position tick "
      "(`crates/uam-control/src/controller.rs`): the approach, Algorithm 1, the safety envelope and the push "
      "budget (`push_reference.rs`) come before the variant's outer loop and observers, with the same "
      "`[reference]` and `[reference.envelope]` settings and the same tilt limit. None of the five is by "
      "definition without them. The one difference is the push budget's force estimate: the larger of the "
      "horizontal DOB's estimate and the applied horizontal command for `dob-paper` and `dob`, the applied "
      "command alone for `pd`, `pid` and `dob-f`, which have no horizontal DOB.\n")
print(f"**The same tuning effort.** `scripts/tune.sh` runs `uam tune` (docs/TUNING.md) for each of "
      f"{', '.join(f'`{c}`' for c in TUNED)} with the same budget of {t0['budget_runs']} runs on the same "
      f"training set ({', '.join(t0['scenarios'])}; {t0['seeds_per_scenario']} training noise seeds each, "
      f"derived from the tune seed {t0['seed']}: never a scenario's own seed, and the held-out seeds below come from another seed) and the "
      f"same objective: {t0['objective']}. Search: {t0['optimizer']}. Each controller's searched gains, "
      "bounds and reasons are in docs/TUNING.md; the reference generator, the envelope and the tilt limit are "
      "not searched. `dob-paper`, the printed design, keeps the shared calibration.\n")
print("| controller | gains searched | candidates | training successes, shared calibration | training successes, tuned | training runs ended by the tilt, shared / tuned |")
print("|---|---|---|---|---|---|")
for c in TUNED:
    t = files[c]["tuned"]
    b, k = t["best"], t["calibration"]
    print(f"| {c} | {len(t['bounds'])} | {len(hist[c])} | {k['successes']}/{k['runs']} | {b['successes']}/{b['runs']} | "
          f"{k['tilt_ended']} / {b['tilt_ended']} |")
print()
print("Each experiment at its scenario's own seed (held out: not a training seed), every controller at the "
      "shared calibration and tuned (`uam compare scenarios/<id>.toml --controller-file controllers/<c>.toml ...`):\n")
def crow(x):
    f = lambda k, d=3: (f"{float(x[k]):.{d}f}" if x[k] not in ("", None) else "-")
    moved = f("structure_displacement_m") if x["structure_displacement_m"] else f("door_angle_deg", 1)
    return f"{x['outcome']} | {x['success']} | {f('tracking_rms_m')} | {f('max_tilt_deg', 1)} | {moved}"
for s in EXPS:
    sh = {x["controller"]: x for x in rows(f"{out}/compare/{s}/compare.csv")}
    tu = {x["controller"]: x for x in rows(f"{out}/compare-tuned/{s}/compare.csv")}
    print(f"### `{s}`: shared calibration and tuned\n")
    print("| controller | gains | outcome | success | tracking_rms_m | max_tilt_deg | cart moved m / door deg |\n|---|---|---|---|---|---|---|")
    for c in ALLC:
        if c in sh:
            print(f"| {c} | shared | {crow(sh[c])} |")
        if c in tu:
            print(f"| {c} | tuned | {crow(tu[c])} |")
    print()
print("### Held-out noise seeds\n")
def held(kind, s):
    p = f"{out}/heldout/{kind}/{s}/runs.csv"
    return rows(p) if os.path.exists(p) else []
n_held = len({x["sample_index"] for x in held("shared", EXPS[0])})
print(f"Each experiment over {n_held} noise seeds nobody tuned on (a sweep without parameters, seed 7919: only "
      "the sensors' noise differs between its runs): successes, and in brackets the runs that reached the "
      "run-ending tilt (70 deg). Shared calibration / tuned (`dob-paper`: shared only).\n")
print("| experiment | " + " | ".join(f"`{c}`" for c in ALLC) + " |\n|---|" + "---|" * len(ALLC))
held_tab = {}
for s in EXPS:
    cells = []
    for c in ALLC:
        parts = []
        for kind in (["shared", "tuned"] if c in TUNED else ["shared"]):
            rs = [x for x in held(kind, s) if x["controller"] == c]
            ok = sum(x["success"] == "1" for x in rs)
            tilt = sum(x["outcome"].startswith("tilt") for x in rs)
            held_tab[(s, c, kind)] = (ok, tilt, len(rs))
            parts.append(f"{ok}/{len(rs)} ({tilt})")
        cells.append(" / ".join(parts))
    print(f"| `{s}` | " + " | ".join(cells) + " |")
print()
carts = ["cart-33kg", "cart-42kg"]
pid_tilt = sum(held_tab.get((s, "pid", "tuned"), (0, 0, 0))[1] for s in carts)
pid_n = sum(held_tab.get((s, "pid", "tuned"), (0, 0, 0))[2] for s in carts)
pid_ok = sum(held_tab.get((s, "pid", "tuned"), (0, 0, 0))[0] for s in carts)
pid_sh_tilt = sum(held_tab.get((s, "pid", "shared"), (0, 0, 0))[1] for s in carts)
print(f"**`pid` on the paper's carts:** at the shared calibration {pid_sh_tilt} of {pid_n} held-out runs reached the "
      f"run-ending tilt; tuned, {pid_tilt} of {pid_n} did, and {pid_ok} of {pid_n} succeeded.", end=" ")
h = hist["pid"]
cols = [k for k in h[0] if k.endswith(":tilt_ended")]
cart_cols = [k for k in cols if k.split(":")[0] in carts]
free = [x for x in h if all(x[k] == "0" for k in cart_cols)]
print(f"In the search history (`controllers/pid.history.csv`, {len(h)} candidates), {len(free)} candidates "
      f"kept every training cart run under the run-ending tilt" +
      (f"; the first at step {free[0]['step']}." if free else "; none did.") + "\n")

def tercile_cuts(samples, prm):
    """Boundaries of the low, middle and high third of a sampled value: third k is
    cuts[k] <= v < cuts[k + 1]."""
    vals = sorted(float(x[prm]) for x in samples)
    return [float("-inf"), vals[len(vals) // 3], vals[2 * len(vals) // 3], float("inf")]

def tercile(v, cuts):
    return 0 if v < cuts[1] else (1 if v < cuts[2] else 2)

def where_it_breaks(runs, controllers, rate):
    """Success rate by tercile of each sampled parameter, for `dob` and the best baseline; returns
    the parameter `dob` is most sensitive to (or None)."""
    cols = list(runs[0].keys())
    params = cols[cols.index("seed") + 1:cols.index("outcome")]
    base = max((c for c in controllers if c != "dob"), key=lambda c: rate[c][0], default=None)
    shown = [c for c in ["dob", base] if c in controllers]
    by_sample = {}
    for x in runs:
        by_sample.setdefault(x["sample_index"], x)
    samples = list(by_sample.values())
    print(f"Where it breaks: the success rate in the low, middle and high third of each sampled value "
          f"({len(samples)} draws; every controller meets the same draws), for `dob` and the best baseline "
          f"`{base}`. A large spread between thirds names what the controller is sensitive to.\n")
    print("| parameter | range | " + " | ".join(f"`{c}` low / mid / high" for c in shown) + " |")
    print("|---|---|" + "---|" * len(shown))
    spread = []
    for prm in params:
        vals = sorted(float(x[prm]) for x in samples)
        if vals[0] == vals[-1]:
            continue
        cuts = tercile_cuts(samples, prm)
        cells = []
        for c in shown:
            n, ok = [0, 0, 0], [0, 0, 0]
            for x in runs:
                if x["controller"] == c:
                    k = tercile(float(x[prm]), cuts)
                    n[k] += 1
                    ok[k] += x["success"] == "1"
            r = [100.0 * ok[k] / max(n[k], 1) for k in range(3)]
            cells.append(" / ".join(f"{v:.0f} %" for v in r))
            if c == "dob":
                spread.append((max(r) - min(r), prm, r))
        print(f"| `{prm}` | {vals[0]:.4g} to {vals[-1]:.4g} | " + " | ".join(cells) + " |")
    print()
    spread.sort(reverse=True)
    if spread:
        print("`dob` is most sensitive to " + "; ".join(
            f"`{p}` ({r[0]:.0f} % / {r[1]:.0f} % / {r[2]:.0f} %)" for _, p, r in spread[:3]) + ".\n")
        _, prm, r = spread[0]
        best = max(range(3), key=lambda k: r[k])
        cuts = tercile_cuts(samples, prm)
        inside = [x for x in runs if tercile(float(x[prm]), cuts) == best]
        lo = min(float(x[prm]) for x in inside)
        hi = max(float(x[prm]) for x in inside)
        rates = []
        for c in controllers:
            rs = [x for x in inside if x["controller"] == c]
            rates.append(f"`{c}` {100.0 * sum(x['success'] == '1' for x in rs) / max(len(rs), 1):.1f} %")
        print(f"In `dob`'s best third of `{prm}` ({lo:.4g} to {hi:.4g}), every controller on the same draws: "
              + ", ".join(rates) + ".\n")
        return prm
    return None

def sweep_section(name, title):
    d = f"{out}/sweeps/{name}"
    meta = json.load(open(f"{d}/sweep.json"))
    runs = rows(f"{d}/runs.csv")
    wall = read(f"{d}/wall_s.txt").strip()
    print(f"## {title}\n")
    print(f"`uam sweep scenarios/sweeps/{name}.toml`{reduced}: {len(runs)} runs ({meta['total_runs']} planned) in {wall} s "
          "wall-clock on this 2-core machine. Every controller meets the same draws and noise seeds.\n")
    rate = {}
    for c in meta["controllers"]:
        rs = [x for x in runs if x["controller"] == c]
        ok = sum(x["success"] == "1" for x in rs)
        rate[c] = (ok, len(rs))
    # The feasibility split: rates computed by `uam sweep` (summary.csv), draws counted here.
    split = {}
    for x in rows(f"{d}/summary.csv"):
        split.setdefault(x["controller"], (x["feasible_success_rate"], x["infeasible_safe_hold_rate"]))
    def cell(r, n):
        return f"{100.0 * float(r):.1f} % ({round(float(r) * n)}/{n})" if r and n else "- (0 draws)"
    print("| controller | runs | successes | success rate | success on feasible draws | safe hold on infeasible draws |\n|---|---|---|---|---|---|")
    for c, (ok, n) in rate.items():
        rs = [x for x in runs if x["controller"] == c]
        nf = sum(x["feasible"] == "1" for x in rs)
        ni = sum(x["feasible"] == "0" for x in rs)
        fs, sh = split.get(c, ("", ""))
        print(f"| {c} | {n} | {ok} | {100.0 * ok / max(n, 1):.1f} % | {cell(fs, nf)} | {cell(sh, ni)} |")
    print()
    draws = {x["sample_index"]: x["feasible"] for x in runs}
    print(f"**Physics apart from control.** A draw is *feasible* when the structure's break-away force "
          f"(cart: mu_s M g; door: hinge break-away torque over the lever arm, plus the closer's; both the "
          f"thresholds of the simulator's dynamics) is below the vehicle's horizontal authority m g tan(theta) "
          f"with the drawn true total mass, at the tilt theta the controller lets the vehicle reach while it "
          f"pushes (the push's envelope backs off once the measured tilt exceeds the 40 deg tilt limit by 4 deg: "
          f"44 deg) and within the rotors' total thrust (`crates/uam-sweep/src/feasibility.rs`): "
          f"{sum(v == '1' for v in draws.values())} of "
          f"{len(draws)} draws are feasible. On an infeasible draw no controller can succeed while it keeps to that tilt; a *safe hold* "
          "there is a run that completed (no crash, no loss of control) with its tilt under 50 deg and the pad "
          "within 0.3 m of the surface.\n")
    beyond = [x for x in runs if x["feasible"] == "0" and x["success"] == "1"]
    if beyond:
        tilts = sorted(float(x["max_tilt_deg"]) for x in beyond)
        by = {}
        for x in beyond:
            by[x["controller"]] = by.get(x["controller"], 0) + 1
        print(f"{len(beyond)} runs on infeasible draws moved the structure anyway (" +
              ", ".join(f"`{c}` {k}" for c, k in by.items()) +
              f"), tilting {tilts[0]:.1f} to {tilts[-1]:.1f} deg: past the tilt the feasibility test assumes, "
              "on draws whose break-away force is just above the authority.\n")
    # The same split by thirds of the rotors' time constant (the sweep's strongest sensitivity):
    # how much of the unsafe holds is the motor lag, how much the push.
    lag = "robot.rotors.0.time_constant_s"
    if runs and lag in runs[0]:
        vals = sorted(float(x[lag]) for x in runs)
        t1, t2 = vals[len(vals) // 3], vals[2 * len(vals) // 3]
        def third(x):
            v = float(x[lag])
            return 0 if v < t1 else (1 if v < t2 else 2)
        def safe(x):
            tilt = float(x["max_tilt_deg"]) if x["max_tilt_deg"] else None
            pad = float(x["max_pad_distance_m"]) if x["max_pad_distance_m"] else None
            return (x["outcome"] == "completed" and x["success"] != "1" and tilt is not None
                    and tilt < 50.0 and pad is not None and pad < 0.3)
        def frac(rs, f):
            return f"{100.0 * sum(map(f, rs)) / len(rs):.0f} % ({sum(map(f, rs))}/{len(rs)})" if rs else "-"
        print(f"By the rotors' time constant (`{lag}`, thirds: below {1000 * t1:.1f} ms, "
              f"{1000 * t1:.1f}-{1000 * t2:.1f} ms, above {1000 * t2:.1f} ms):\n")
        print("| controller | success on feasible draws, low / mid / high lag | safe hold on infeasible draws, low / mid / high lag |\n|---|---|---|")
        for c in rate:
            rs = [x for x in runs if x["controller"] == c]
            fe = [" / ".join(frac([x for x in rs if x["feasible"] == "1" and third(x) == k], lambda x: x["success"] == "1") for k in range(3))]
            sh = [" / ".join(frac([x for x in rs if x["feasible"] == "0" and third(x) == k], safe) for k in range(3))]
            print(f"| {c} | {fe[0]} | {sh[0]} |")
        print()
    why = {}
    for x in runs:
        if x["success"] != "1":
            o = x["outcome"]
            key = o.split(" at t")[0].split(" (")[0]
            key = "tilt over the run-ending limit" if key.startswith("tilt") else key
            key = key.split(":")[0] if key.startswith(("heading lost", "left the surface")) else key
            if o == "completed":
                key = "completed but missed a criterion (structure not moved enough, tilt >= 50 deg or contact < 80 %)"
            why.setdefault(x["controller"], {}).setdefault(key, 0)
            why[x["controller"]][key] += 1
    if why:
        print("Why runs failed:\n")
        for c in meta["controllers"]:
            if c in why:
                print(f"- `{c}`: " + "; ".join(f"{k}: {v}" for k, v in sorted(why[c].items(), key=lambda kv: -kv[1])))
        print()
    top = where_it_breaks(runs, meta["controllers"], rate)
    body = read(f"{d}/summary.md").split("\n", 2)[2]
    print("Metric distributions (median [5 %, 95 %] over all runs of a controller, failures included):\n")
    print(body)
    print(f"![{name}](figures/{name}-success.png)\n")
    dob = rate.get("dob", (0, 1))
    better = [c for c in rate if c != "dob" and rate[c][0] >= dob[0]]
    if better:
        print(f"**The paper's controller does not beat every baseline here:** "
              + ", ".join(f"`{c}` ({100.0*rate[c][0]/max(rate[c][1],1):.1f} %)" for c in better)
              + f" did at least as well as `dob` ({100.0*dob[0]/max(dob[1],1):.1f} %).\n")
    else:
        best = max((c for c in rate if c != "dob"), key=lambda c: rate[c][0], default=None)
        if best:
            print(f"`dob` has the highest success rate ({100.0*dob[0]/max(dob[1],1):.1f} %; best baseline `{best}` "
                  f"{100.0*rate[best][0]/max(rate[best][1],1):.1f} %).\n")
    return top

print("## 2. Throughput\n")
d = f"{out}/sweeps/throughput-cart"
if not os.path.exists(f"{d}/runs.csv"):
    import re
    prev = read(f"{out}/RESULTS.previous.md") if os.path.exists(f"{out}/RESULTS.previous.md") else ""
    m = re.search(r"\*\*1000 runs of the 10 s cart push in ([0-9.]+) s\*\*", prev)
    c = re.search(r"commit `([0-9a-f]+)`", prev)
    if m and c:
        print(f"Not measured again in this run (`THROUGHPUT=0 scripts/results.sh`, on a loaded machine); the "
              f"previous generation of this file (commit `{c.group(1)}`) measured `uam sweep "
              f"scenarios/sweeps/throughput-cart.toml`: **1000 runs of the 10 s cart push in {m.group(1)} s** "
              "wall-clock (goal: under 60 s).\n")
    else:
        print("Not measured in this run (`THROUGHPUT=0 scripts/results.sh`).\n")
runs = rows(f"{d}/runs.csv") if os.path.exists(f"{d}/runs.csv") else []
sim = sum(float(x["sim_time_s"]) for x in runs if x["sim_time_s"])
full = sum(1 for x in runs if x["sim_time_s"] and float(x["sim_time_s"]) >= 10.0 - 1e-9)
if runs:
    wall = float(read(d + "/wall_s.txt"))
    print(f"`uam sweep scenarios/sweeps/throughput-cart.toml` (release build, all cores of this 2-core machine): "
          f"**{len(runs)} runs of the 10 s cart push in {wall:.1f} s** wall-clock (goal: under 60 s); "
          f"{full} of them flew the full 10 s, {sim:.0f} s simulated in all ({sim / max(wall, 1e-9):.0f}x real time). "
          "The Criterion bench `cargo bench -p uam-sweep --bench sweep` measures the same on 16 full-length runs per "
          "iteration.\n")

print("## 3. Robustness (Monte Carlo)\n")
print("Uncertainties (docs/EXPERIMENTS.md), drawn per run: the TRUE robot's base mass +-20 % and inertia +-30 % and a "
      "centre-of-mass offset of +-1.5 cm in x and y (the controller keeps the nominal model of the robot file), "
      "motor lag 20-60 ms, motion-capture rate 100-240 Hz, latency 0-20 ms, position and attitude noise, gyro noise; "
      "cart mass 20-60 kg and friction +-50 %; door lever arm 0.80-1.00 m and hinge friction +-50 %.\n")
top_sensitivity = [sweep_section("robustness-cart", "3a. Cart (10 s per run)"),
                   sweep_section("robustness-door", "3b. Door (30 s per run)")]

def tuned_sweep_section(name, title):
    d = f"{out}/sweeps-tuned/{name}"
    if not os.path.exists(f"{d}/runs.csv"):
        return
    tr = rows(f"{d}/runs.csv")
    cal = rows(f"{out}/sweeps/{name}/runs.csv")
    draws = {x["sample_index"] for x in tr}
    cal = [x for x in cal if x["sample_index"] in draws]
    wall = read(f"{d}/wall_s.txt").strip()
    print(f"## {title}\n")
    print(f"`uam sweep scenarios/sweeps/{name}.toml --controller-file controllers/<c>.toml ...`{reduced} "
          f"({len(tr)} runs in {wall} s): the same {len(draws)} draws and noise seeds as section 3, with the tuned gains of "
          + ", ".join(f"`{c}`" for c in TUNED) + ", beside the shared calibration's runs of the same draws "
          "(from section 3). The draws are the sweep's, not the tune's: other masses, friction, lags, latencies "
          "and noise seeds than the training set.\n")
    print("| controller | success, shared | success, tuned | on feasible draws, shared | on feasible draws, tuned | run-ending tilt, shared / tuned |\n|---|---|---|---|---|---|")
    def rate(rs, f=lambda x: True):
        rs = [x for x in rs if f(x)]
        ok = sum(x["success"] == "1" for x in rs)
        return f"{100.0 * ok / len(rs):.1f} % ({ok}/{len(rs)})" if rs else "-"
    feas = lambda x: x["feasible"] != "0"
    for c in ALLC:
        a = [x for x in cal if x["controller"] == c]
        b = [x for x in tr if x["controller"] == c]
        ta = sum(x["outcome"].startswith("tilt") for x in a)
        tb = sum(x["outcome"].startswith("tilt") for x in b)
        tuned_cells = (rate(b), rate(b, feas)) if c in TUNED else ("(not tuned)", "(not tuned)")
        print(f"| {c} | {rate(a)} | {tuned_cells[0]} | {rate(a, feas)} | {tuned_cells[1]} | {ta} / {tb if c in TUNED else '-'} |")
    print()
    why = {}
    for x in tr:
        if x["success"] != "1" and x["controller"] in TUNED:
            o = x["outcome"]
            key = o.split(" at t")[0].split(" (")[0]
            key = "tilt over the run-ending limit" if key.startswith("tilt") else key
            key = key.split(":")[0] if key.startswith(("heading lost", "left the surface")) else key
            if o == "completed":
                key = "completed but missed a criterion"
            why.setdefault(x["controller"], {}).setdefault(key, 0)
            why[x["controller"]][key] += 1
    if why:
        print("Why tuned runs failed:\n")
        for c in TUNED:
            if c in why:
                print(f"- `{c}`: " + "; ".join(f"{k}: {v}" for k, v in sorted(why[c].items(), key=lambda kv: -kv[1])))
        print()

tuned_sweep_section("robustness-cart", "3c. Cart sweep with the tuned gains")
tuned_sweep_section("robustness-door", "3d. Door sweep with the tuned gains")

print("## 4. Theorem 1: deviation from the nominal closed loop against eps_u\n")
d = f"{out}/sweeps/theorem1"
runs = rows(f"{d}/runs.csv")
print(f"`uam sweep scenarios/sweeps/theorem1.toml`: the 33 kg cart push (10 s), eps_u in "
      "{0.02, 0.05, 0.1, 0.2, 0.4, 0.8} s, position loop at 50, 100 and 200 Hz, sensors ideal or with "
      f"noise and 10 ms latency, 3 seeds each, `dob-paper` (the printed design the theorem is about), `dob` and `dob-f` (which has no horizontal DOB: eps_u does nothing, "
      f"its line is the reference); {len(runs)} runs in {read(d + '/wall_s.txt').strip()} s. The deviation is "
      "sup_t |q_u(t) - q_u_bar(t)|, where q_u_bar is the nominal closed loop (7) simulated beside the run with the "
      "same outer loop, sampling and reference history (from the log). A run that ended early has no deviation "
      "(it left the set where the theorem applies); the table gives how many of the 3 completed.\n")
import statistics
groups = {}
for x in runs:
    groups.setdefault((x["rate"], x["sensors"], x["controller"]), {}).setdefault(float(x["eps_u_s"]), []).append(x)
epss = sorted({float(x["eps_u_s"]) for x in runs})
print("| rate | sensors | controller | " + " | ".join(f"eps_u = {e}" for e in epss) + " |")
print("|---|---|---|" + "---|" * len(epss))
trend = []
for (rate, sens, c), by in groups.items():
    cells = []
    meds = []
    for e in epss:
        rs = by.get(e, [])
        dev = [float(x["theorem1_deviation_m"]) for x in rs if x["theorem1_deviation_m"]]
        if dev:
            m = statistics.median(dev)
            meds.append((e, m))
            cells.append(f"{m:.4f} m ({len(dev)}/{len(rs)})")
        else:
            cells.append(f"- (0/{len(rs)})")
    print(f"| {rate} | {sens} | {c} | " + " | ".join(cells) + " |")
    if c == "dob-paper" and len(meds) >= 2:
        best = min(meds, key=lambda t: t[1])
        trend.append((rate, sens, best, meds))
print()
print("![theorem1](figures/theorem1.png)\n")
print("Median deviation per eps_u (lower is closer to the nominal closed loop). For `dob-paper`, the eps_u with the "
      "smallest deviation, and whether the deviation shrank as eps_u decreased down to it:\n")
for rate, sens, best, meds in trend:
    above = [m for e, m in meds if e >= best[0]]
    mono = all(above[i] <= above[i + 1] + 1e-12 for i in range(len(above) - 1))
    smaller = [e for e, _ in meds if e < best[0]]
    tail = (f"; below it (eps_u = {', '.join(str(e) for e in smaller)}) the deviation grows again "
            "(section 4b: the attitude loop's lag)") if smaller else "; no smaller eps_u completed or it kept shrinking"
    print(f"- {rate}, {sens}: smallest at eps_u = {best[0]} s ({best[1]:.4f} m); "
          f"{'monotone' if mono else 'not monotone'} from 0.8 s down to it{tail}.")
print()
print("## 4b. What sets the smallest useful eps_u: the attitude loop\n")
d = f"{out}/sweeps/theorem1-attitude"
runs = rows(f"{d}/runs.csv")
print("The printed horizontal DOB's input (`dob-paper`) is the attitude REFERENCE, so the attitude loop's lag is part of the lumped "
      "disturbance Delta_u = G_u (Phi - Phi_r) + delta_u (docs/CONTROLLER.md (3)/(4)); Theorem 1's singular-perturbation "
      "argument takes that loop as fast. Once 1/eps_u approaches the roll/pitch loop's bandwidth (attitude P "
      "6 1/s, rate P 20 1/s), the DOB fights the lag and the vehicle falls into a limit cycle (pitch reference "
      "swinging to the tilt limit while it approaches the cart), which is what the non-monotone points of "
      f"section 4 are. `uam sweep scenarios/sweeps/theorem1-attitude.toml` ({len(runs)} runs, 100 Hz, ideal "
      "sensors, `dob-paper`) repeats the sweep with the shared roll/pitch gains and with a faster attitude loop (attitude P doubled, rate P 1.5x):\n")
epss = sorted({float(x["eps_u_s"]) for x in runs})
print("| roll/pitch gains (attitude P, rate P) | " + " | ".join(f"eps_u = {e}" for e in epss) + " |")
print("|---|" + "---|" * len(epss))
for lab in dict.fromkeys(x["attitude"] for x in runs):
    cells = []
    for e in epss:
        dev = [float(x["theorem1_deviation_m"]) for x in runs
               if x["attitude"] == lab and float(x["eps_u_s"]) == e and x["theorem1_deviation_m"]]
        cells.append(f"{statistics.median(dev):.3f} m" if dev else "-")
    print(f"| {lab} | " + " | ".join(cells) + " |")
print()
print("![theorem1-attitude](figures/theorem1-attitude.png)\n")
print("With the faster attitude loop the deviation keeps shrinking down to a smaller eps_u: the attitude "
      "loop, more than the 100 Hz sampling, bounds how far the DOB can be sped up. The shipped calibration "
      "keeps eps_u = 0.2 s, inside the 0.1-0.3 s of docs/CONTROLLER.md. The recommended `dob` feeds its "
      "horizontal DOB the measured tilt instead, which takes the attitude loop's lag out of its lumped "
      "disturbance (docs/ROBUSTNESS.md); it does not aim at the nominal closed loop (7) through the attitude "
      "loop, so its deviation in section 4 need not shrink with eps_u.\n")
# ---- What the observers buy, on equal terms -------------------------------------------------
sweep_rates = {}
print("## What the observers buy, on equal terms\n")
print("Every baseline tuned with the same budget and judged where it was not tuned (held-out seeds of "
      "section 1b, the sweeps' draws of sections 3c and 3d). `dob-f` adds the fully-actuated (attitude and "
      "altitude) DOB to `pd`; `dob` adds the horizontal DOB and the robust nominal models to that.\n")
def frac(t):
    ok, _, n = t
    return ok / n if n else 0.0
for s in EXPS:
    best = max(["pd", "pid", "dob-f"], key=lambda c: (frac(held_tab.get((s, c, "tuned"), (0, 0, 0))), c))
    b = held_tab.get((s, best, "tuned"), (0, 0, 0))
    d = held_tab.get((s, "dob", "tuned"), (0, 0, 0))
    ds = held_tab.get((s, "dob", "shared"), (0, 0, 0))
    verdict = ("the observers add successes" if d[0] > b[0] else
               ("no difference in successes" if d[0] == b[0] else "the best tuned baseline does better"))
    print(f"- `{s}`, held-out seeds: best tuned baseline `{best}` {b[0]}/{b[2]}, `dob` tuned {d[0]}/{d[2]} "
          f"(shared {ds[0]}/{ds[2]}): {verdict}.")
for name in ["robustness-cart", "robustness-door"]:
    p = f"{out}/sweeps-tuned/{name}/runs.csv"
    if not os.path.exists(p):
        continue
    tr = rows(p)
    r = {c: [x for x in tr if x["controller"] == c] for c in ALLC}
    pct = lambda c: 100.0 * sum(x["success"] == "1" for x in r[c]) / max(len(r[c]), 1)
    best = max(["pd", "pid", "dob-f"], key=pct)
    cal_rows = [x for x in rows(f"{out}/sweeps/{name}/runs.csv") if x["controller"] == "dob"]
    cal_rows = [x for x in cal_rows if x["sample_index"] in {y["sample_index"] for y in r["dob"]}]
    dob_shared = 100.0 * sum(x["success"] == "1" for x in cal_rows) / max(len(cal_rows), 1)
    sweep_rates[name] = (best, pct(best), pct("dob"), dob_shared)
    print(f"- `{name}` with the tuned gains: best baseline `{best}` {pct(best):.1f} %, `dob-f` {pct('dob-f'):.1f} %, "
          f"`dob` {pct('dob'):.1f} % (at the shared calibration {dob_shared:.1f} %; {len(r['dob'])} draws each).")
print()
# Gains the search left at a bound (within 1 % of the range).
def at_bounds(c):
    t = files[c]["tuned"]["bounds"]
    best = min(hist[c], key=lambda x: float(x["cost"]))
    out_ = []
    for g, (lo, hi) in t.items():
        v = float(best[g])
        if abs(v - hi) <= 0.01 * (hi - lo):
            out_.append(f"`{g}` = {v:g} (upper bound)")
        elif abs(v - lo) <= 0.01 * (hi - lo):
            out_.append(f"`{g}` = {v:g} (lower bound)")
    return out_
pa = files["pid"]["controller_config"]["attitude"]
pid_stiff = pa["kp_per_s"][1] * pa["rate_kp_per_s"][1]
cal_stiff = 6.0 * 20.0  # the shared calibration's roll/pitch attitude P and rate P (calibration.rs)
nominal_tie = all(held_tab.get((s, "pid", "tuned"), (0, 0, 1))[0] >= held_tab.get((s, "dob", "tuned"), (0, 0, 1))[0]
                  for s in EXPS)
print("In plain words:\n")
if nominal_tie:
    print("- **On the paper's nominal experiments the observers buy nothing that tuning a PID cannot:** tuned, `pid` "
          "succeeds on every held-out seed where `dob` does, and no longer reaches the run-ending tilt on the carts "
          f"(its gains at a bound: {', '.join(at_bounds('pid')) or 'none'}). Its attitude loop holds the contact's "
          f"pitching moment by stiffness: attitude P x rate P = {pid_stiff:.0f} 1/s^2 against the calibration's "
          f"{cal_stiff:.0f}, about {pid_stiff / cal_stiff:.1f} times the restoring torque per radian of pitch error.")
pdb = at_bounds("pd"); dfb = at_bounds("dob-f")
print("- **A PD loop without a horizontal integral (`pd`, `dob-f`) does not push the carts or the doors reliably even "
      "tuned:** without integral action its push is proportional to the position error, and the search found "
      f"no gains in the bounds that move both carts (tuned `pd`: {', '.join(pdb) if pdb else 'no gain at a bound'}; "
      f"tuned `dob-f`: {', '.join(dfb) if dfb else 'no gain at a bound'}). The attitude DOB of `dob-f` keeps the tilt low "
      "but adds no push.")
for name, (best, pb, pt, ps) in sweep_rates.items():
    print(f"- **`{name}`, vehicle and structure uncertainties:** `dob` at the shared calibration {ps:.1f} %, the best "
          f"tuned baseline `{best}` {pb:.1f} %, `dob` tuned on the nominal experiments {pt:.1f} %.")
db = at_bounds("dob")
lag = "robot.rotors.0.time_constant_s"
def by_lag(rs):
    cells = []
    for lo, hi in [(0.0, 1 / 30), (1 / 30, 0.14 / 3), (0.14 / 3, 1.0)]:
        sub = [x for x in rs if lo <= float(x[lag]) < hi]
        cells.append(f"{sum(x['success'] == '1' for x in sub)}/{len(sub)}")
    return " / ".join(cells)
lag_text = "no sweep"
p = f"{out}/sweeps-tuned/robustness-cart/runs.csv"
if os.path.exists(p):
    tr = [x for x in rows(p) if x["controller"] == "dob"]
    idx = {x["sample_index"] for x in tr}
    sh = [x for x in rows(f"{out}/sweeps/robustness-cart/runs.csv") if x["controller"] == "dob" and x["sample_index"] in idx]
    lag_text = (f"on the cart sweep, successes with rotor lag below 33.3 ms / 33.3-46.7 ms / above, tuned "
                f"{by_lag(tr)}, shared calibration {by_lag(sh)}; {sum(x['outcome'].startswith('tilt') for x in tr)} tuned "
                f"runs ended at the run-ending tilt, {sum(x['outcome'].startswith('tilt') for x in sh)} at the shared calibration")
if any(ps > max(pb, pt) for (_, pb, pt, ps) in sweep_rates.values()):
    print("- **Where the observers buy robustness, it is the shared calibration's, not the tuner's:** tuned for "
          "the nominal experiments, the search drives `dob` to the fast ends of its bounds "
          f"({', '.join(db) if db else 'none at a bound'}); the training runs track better (cost "
          f"{files['dob']['tuned']['calibration']['cost']} -> {files['dob']['tuned']['best']['cost']}), but on the "
          "sweeps' slower rotors it loses the margin (docs/ROBUSTNESS.md) and tilts over: " + lag_text + ". Tuning on "
          "the nominal experiments alone rewards speed; a tune for robustness would need the uncertain draws in its "
          "training set.")
print()

print("## How to read these results\n")
lags = sorted({p for p in top_sensitivity if p and ("time_constant" in p or "latency" in p)})
if lags:
    print("- The uncertainty the paper's controller is most sensitive to (section 3, \"where it breaks\") is a "
          "lag: " + ", ".join(f"`{p}`" for p in lags) + ". A lag (slow rotors, late measurements) lengthens the inner "
          "loop that the horizontal DOB's attitude-reference input includes, the same lag that bounds eps_u in "
          "section 4b; Theorem 1 takes that loop as fast.")
print("- Success rates and distributions are of this simulator with its single calibration (uam-sim "
      "structures and contact), not of the paper's hardware; they rank controllers under the same "
      "uncertainties rather than predict flight results.\n"
      "- Where a baseline matches or beats `dob`, this is stated above as measured. Sections 1 and 3 use the "
      "shared calibration for every controller; sections 1b, 3c and 3d give every baseline the same tuning "
      "budget on the paper's nominal experiments (never on the seeds or draws they are judged on).\n"
      "- Theorem 1 is asymptotic (eps -> 0); the sweep shows where, on this plant and these loop rates, "
      "the discrete-time loop stops following it.\n")
PY

# The planar box: pushing to goal poses nobody tuned for (docs/BOX.md), appended to RESULTS.md;
# the same table is BOX.md's sweep section, and box-yaw's top view its figure.
start=$(date +%s.%N)
"$UAM" sweep scenarios/sweeps/box-goals.toml --out "$OUT/sweeps/box-goals" "${jobs_arg[@]}" || true
end=$(date +%s.%N)
python3 -c "print(f'{$end - $start:.1f}')" > "$OUT/sweeps/box-goals/wall_s.txt"
"$UAM" run scenarios/box-yaw.toml --out "$OUT/box-yaw" > /dev/null || true
cp "$OUT/box-yaw/topview.png" docs/figures/box-yaw-topview.png
python3 scripts/box_section.py "$OUT/sweeps/box-goals" > "$OUT/box-section.md"
cat "$OUT/box-section.md" >> docs/RESULTS.md
python3 scripts/box_section.py "$OUT/sweeps/box-goals" --replace docs/BOX.md
echo "wrote docs/RESULTS.md and docs/figures/"
