#!/usr/bin/env python3
"""Reads a `uam run --rrd` recording back with the pinned viewer's `rerun rrd print` and checks it
holds the documented entity tree (docs/VISUALIZATION.md): the 3-D entities with their archetypes
at one row per animation frame, every log.csv column under plots/ with one row per log sample, and
a blueprint (viewport, containers, views).

usage: rrd_check.py --rerun PATH/rerun RECORDING.rrd LOG.csv
"""
import argparse
import csv
import math
import re
import subprocess
import sys

WORLD = {
    "/world": "ViewCoordinates",
    "/world/vehicle": "Transform3D",
    "/world/vehicle/rotors": "LineStrips3D",
    "/world/arm": "LineStrips3D",
    "/world/arm/joints": "Points3D",
    "/world/structure": "Boxes3D",
    "/world/structure/face": "LineStrips3D",
    "/world/contact/force_true": "Arrows3D",
    "/world/contact/force_estimate": "Arrows3D",
    "/world/reference": "Points3D",
}
STATIC = {"/world", "/world/vehicle/rotors"}
CHUNK = re.compile(r"^Chunk\(\S+\) with (\d+) rows .* - (\S+) - data columns: \[(.*)\]$")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rerun", required=True)
    ap.add_argument("rrd")
    ap.add_argument("log")
    a = ap.parse_args()
    out = subprocess.run([a.rerun, "rrd", "print", a.rrd], capture_output=True, text=True, check=True)
    rows = {}  # (entity, archetype) -> rows
    for line in out.stdout.splitlines():
        m = CHUNK.match(line.strip())
        if m:
            n, path, cols = int(m.group(1)), m.group(2), m.group(3)
            for arch in {c.split(":")[0] for c in cols.split()}:
                rows[(path, arch)] = rows.get((path, arch), 0) + n
    with open(a.log) as f:
        r = csv.reader(f)
        header = next(r)
        t = [float(row[0]) for row in r]
    n_log = len(t)
    # Frames: the first sample, then the first at or after each further 0.1 s (animate.rs).
    frames, k = 0, 0
    for ti in t:
        if ti >= t[0] + k * 0.1 - 1e-9:
            frames += 1
            k = math.floor((ti - t[0]) / 0.1 + 1e-9) + 1
    problems = []
    for path, arch in WORLD.items():
        got = rows.get((path, arch), 0)
        want = 1 if path in STATIC else frames
        if got != want:
            problems.append(f"{path}: {arch} rows {got}, expected {want}")
    for col in header:
        got = rows.get((f"/plots/{col}", "Scalars"), 0)
        if got != n_log:
            problems.append(f"/plots/{col}: Scalars rows {got}, expected {n_log}")
    for bp in ("/viewport", "/container/", "/view/"):
        if not any(p.startswith(bp) for p, _ in rows):
            problems.append(f"blueprint entity {bp} missing")
    views = {p for p, arch in rows if arch == "ViewBlueprint"}
    if len(views) != 4:
        problems.append(f"blueprint has {len(views)} views, expected 4 (3-D + three plots)")
    print(f"{a.rrd}: {len(rows)} (entity, archetype) pairs; {frames} frames, {n_log} log rows, "
          f"{len(header)} columns, {len(views)} views")
    for p in problems:
        print("  problem:", p)
    ok = not problems
    print(f"{1 if ok else 0} passed, {0 if ok else 1} failed")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
