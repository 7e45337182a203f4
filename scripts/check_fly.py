#!/usr/bin/env python3
"""Checks a `scripts/fly_sitl.sh` run from the sitl's summary.json: DIR KIND(cart|door) [--report-only].
Enforces the flight checks: cart moved >= 0.3 m (door opened >= 15 deg), tilt
< 50 deg, pad in contact >= 90 % of the pushing phase, and `uam fly` exited 0. With --report-only
(the stock PX4-style inner loop) it prints the same lines and exits 0. Also prints the timing
figures of the pair (sitl.json: largest lag, clock given up; the fly's skipped ticks)."""
import csv
import json
import sys

d, kind = sys.argv[1], sys.argv[2]
report_only = "--report-only" in sys.argv
s = json.load(open(f"{d}/sitl/summary.json"))
fly_rc = int(open(f"{d}/fly_rc").read())
moved = s["structure_displacement_m"] if kind == "cart" else s["door_angle_deg"]
need = 0.3 if kind == "cart" else 15.0
checks = [
    (fly_rc == 0, f"uam fly exit code {fly_rc}"),
    (moved is not None and moved >= need, f"{kind} moved {moved} (>= {need})"),
    (s["max_tilt_deg"] < 50.0, f"max tilt {s['max_tilt_deg']:.1f} deg (< 50)"),
    (s["contact_fraction"] >= 0.9, f"contact fraction {s['contact_fraction']:.3f} (>= 0.9)"),
]
for ok, what in checks:
    print(("ok   " if ok else ("WARN " if report_only else "FAIL ")) + what)
try:
    t = json.load(open(f"{d}/sitl/sitl.json"))
    skipped = 0
    with open(f"{d}/fly/log.csv") as f:
        for r in csv.DictReader(f):
            skipped = max(skipped, int(r.get("ticks_skipped") or 0))
    print(f"info sitl: largest lag {t['max_lag_s'] * 1e3:.1f} ms, clock given up {t['slipped_s'] * 1e3:.1f} ms "
          f"in {t['slips']} slips over {t['sim_time_s']:.1f} s; uam fly: {skipped} ticks skipped")
except (OSError, KeyError, ValueError) as e:
    print(f"info timing figures not read: {e}")
failed = sum(not ok for ok, _ in checks)
print(f"{len(checks) - failed} passed, {failed} failed" + (" (reported, not enforced)" if report_only else ""))
sys.exit(0 if report_only or failed == 0 else 1)
