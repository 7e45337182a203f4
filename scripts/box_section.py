#!/usr/bin/env python3
"""The box-goals sweep's section (docs/RESULTS.md, docs/BOX.md): success by controller and by
thirds of every sampled parameter, the goal errors, why runs failed.

    scripts/box_section.py SWEEP_DIR              # prints the section (markdown)
    scripts/box_section.py SWEEP_DIR --replace F  # writes it into F between its markers
"""
import csv
import json
import sys

BEGIN, END = "<!-- box-goals: begin -->", "<!-- box-goals: end -->"


def section(d):
    meta = json.load(open(f"{d}/sweep.json"))
    runs = list(csv.DictReader(open(f"{d}/runs.csv")))
    wall = open(f"{d}/wall_s.txt").read().strip() if __import__("os").path.exists(f"{d}/wall_s.txt") else "?"
    ctrls = meta["controllers"]
    out = ["## Box: pushing to goal poses (sweep)\n",
           f"`uam sweep scenarios/sweeps/box-goals.toml`: {len(runs)} runs ({meta['total_runs']} planned) in "
           f"{wall} s on this 2-core machine. The 5 kg box of `box-yaw` with its mass drawn in 3-10 kg, the floor "
           "friction scaled by 0.7-1.3, the goal 1.2-1.8 m ahead and up to 1 m to either side, the goal yaw in "
           "+-30 deg; every controller meets the same draws and noise seeds. Success: the goal reached within "
           "0.10 m and 10 deg at the end of a completed 90 s run below the tilt limit.\n",
           "| controller | runs | reached | success rate | max tilt (all runs) |",
           "|---|---|---|---|---|"]
    for c in ctrls:
        rs = [x for x in runs if x["controller"] == c]
        ok = [x for x in rs if x["success"] == "1"]
        tilt = [float(x["max_tilt_deg"]) for x in rs if x.get("max_tilt_deg")]
        t = f"{max(tilt):.1f} deg" if tilt else "-"
        out.append(f"| {c} | {len(rs)} | {len(ok)} | {100.0 * len(ok) / max(len(rs), 1):.1f} % | {t} |")
    out.append("")
    params = [p for p in (runs[0].keys() if runs else []) if p.startswith(("structure.", "plant.", "task."))]
    if params:
        out.append("Success by thirds of each sampled parameter (low / mid / high):\n")
        out.append("| parameter | " + " | ".join(ctrls) + " |")
        out.append("|---|" + "---|" * len(ctrls))
        for p in params:
            vals = sorted(float(x[p]) for x in runs)
            t1, t2 = vals[len(vals) // 3], vals[2 * len(vals) // 3]
            third = lambda x: 0 if float(x[p]) < t1 else (1 if float(x[p]) < t2 else 2)
            cells = []
            for c in ctrls:
                rs = [x for x in runs if x["controller"] == c]
                parts = []
                for k in range(3):
                    g = [x for x in rs if third(x) == k]
                    parts.append(f"{100.0 * sum(x['success'] == '1' for x in g) / len(g):.0f} %" if g else "-")
                cells.append(" / ".join(parts))
            out.append(f"| `{p}` ({vals[0]:.3g} to {vals[-1]:.3g}) | " + " | ".join(cells) + " |")
        out.append("")
    why = {}
    for x in runs:
        if x["success"] != "1":
            o = x["outcome"].split(" at t")[0].split(":")[0]
            if o == "completed":
                o = "completed, goal not reached"
            why.setdefault(x["controller"], {}).setdefault(o, 0)
            why[x["controller"]][o] += 1
    if why:
        out.append("Why runs failed:\n")
        for c in ctrls:
            if c in why:
                out.append(f"- `{c}`: " + "; ".join(f"{k}: {v}" for k, v in sorted(why[c].items(), key=lambda kv: -kv[1])))
        out.append("")
    return "\n".join(out) + "\n"


def main():
    d = sys.argv[1]
    text = section(d)
    if len(sys.argv) >= 4 and sys.argv[2] == "--replace":
        f = sys.argv[3]
        s = open(f).read()
        i, j = s.find(BEGIN), s.find(END)
        if i < 0 or j < 0:
            sys.exit(f"{f}: markers {BEGIN} / {END} missing")
        body = text.replace("## Box: pushing to goal poses (sweep)", "## Goals nobody tuned for (sweep)")
        s = s[: i + len(BEGIN)] + "\n" + body + s[j:]
        open(f, "w").write(s)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
