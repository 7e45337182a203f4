#!/usr/bin/env python3
"""Work-precision figure: error against wall time per 10 s run, log-log (scripts/work_precision)."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ours, theirs, out = sys.argv[1:4]
# Ours on cart-42kg only (the scenario MuJoCo's anchor models); the table has the other scenarios.
mine = [r for r in csv.DictReader(open(ours)) if r.get("scenario", "cart-42kg") == "cart-42kg"]
rows = mine + list(csv.DictReader(open(theirs)))
fig, ax = plt.subplots(figsize=(8, 5.5))
for (sim, integ) in sorted({(r["sim"], r["integrator"]) for r in rows}):
    pts = sorted((float(r["wall_s"]), max(float(r["ee_err_mm"]), 1e-4), float(r["dt_s"]))
                 for r in rows if r["sim"] == sim and r["integrator"] == integ)
    label = f"{'this simulator (cart-42kg, full loop)' if sim == 'uam' else 'MuJoCo 4.0.1 anchor + Python PD'}: {integ}"
    ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-" if sim == "uam" else "s--", label=label)
    for w, e, dt in pts:
        ax.annotate(f"{dt * 1e3:g} ms", (w, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
ax.axhline(1.0, color="gray", ls="--", lw=0.8)
ax.text(ax.get_xlim()[0], 1.08, "1 mm (the accuracy bar)", color="gray", fontsize=8)
ax.set_xlabel("wall time per 10 s run [s] (one core, shared machine)")
ax.set_ylabel("worst end-effector error vs the simulator's\nRK4 1/16 ms run [mm] (below 1e-4 drawn at 1e-4)")
ax.set_title("Work-precision: error against cost")
ax.legend(fontsize=7)
ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()
fig.savefig(out, dpi=120)
