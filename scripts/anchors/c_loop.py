#!/usr/bin/env python3
"""MuJoCo 4.0.1's C stepping loop on the anchors' cart model, beside `uam run` in the same run.

1. Records the controls of mujoco_cart.py's pushing run (the Python PD, servo torques every 1 ms
   step), Euler and RK4, and replays them in C (mujoco_c_loop.c, built here with the system C
   compiler against the libmujoco of the installed mujoco wheel): 10 s of the same push at 1 ms
   steps with no Python per step. The replay's end state must equal the recorded run's, bit for
   bit (checked).
2. `uam run scenarios/cart-33kg.toml` (the CLI: its summary.json's wall_time_s; the shipped 2 ms
   step) and, through the Python package, the same run at a 1 ms physics step; best of REPEATS;
   with `--criterion`, the Criterion bench of the same run (`cargo bench -p uam-run --bench
   cart_run`, its median).
3. Prints each one's real-time factor and the ratios.

    python scripts/anchors/c_loop.py --uam target/release/uam [--repeats 5] [--criterion]

Needs numpy, mujoco==4.0.1 and (for the 1 ms point) the uam package (`pip install ./python`).
Run it with nothing else on the machine: every figure is a wall clock.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import sysconfig
import tempfile

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common as c  # noqa: E402
import mujoco_cart as mc  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))


def build_c_loop(tmp: str) -> str:
    """Compiles mujoco_c_loop.c against the wheel's libmujoco; returns the executable's path."""
    pkg = os.path.dirname(mujoco.__file__)
    libs = [f for f in os.listdir(pkg) if f.startswith("libmujoco.so")]
    if not libs:
        sys.exit(f"no libmujoco.so in {pkg}")
    exe = os.path.join(tmp, "mujoco_c_loop")
    cmd = [os.environ.get("CC", "cc"), "-O2", "-o", exe, os.path.join(HERE, "mujoco_c_loop.c"),
           "-I", os.path.join(pkg, "include"), os.path.join(pkg, sorted(libs)[0]),
           f"-Wl,-rpath,{pkg}"]
    subprocess.run(cmd, check=True)
    return exe


def c_runs(exe: str, tmp: str, repeats: int) -> dict:
    """{integrator: (best wall s, steps, replay equals the recorded run)}"""
    robot = c.load_robot()
    mc.ROBOT = robot
    xml = mc.mjcf(robot)
    model_path = os.path.join(tmp, "cart.xml")
    with open(model_path, "w") as f:
        f.write(xml)
    out = {}
    for name, integ in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
        model = mujoco.MjModel.from_xml_path(model_path)
        data = mujoco.MjData(model)
        thrusts, _ = mc.hover_inputs(model, data)
        model.opt.integrator = integ
        trace: list = []
        d, _, _, _ = mc.run_controlled(model, data, thrusts, trace)
        mc.reset(model, data, thrusts)
        act0 = data.act.copy()
        mc.run_controlled(model, data, thrusts)  # back to the recorded end state
        trace_path = os.path.join(tmp, f"trace-{name}.bin")
        ctrl = np.array(trace, dtype="<f8")
        hdr = np.array([len(trace), model.nu, model.na], dtype="<f8")
        with open(trace_path, "wb") as f:
            f.write(hdr.tobytes() + act0.astype("<f8").tobytes() + ctrl.tobytes())
        r = subprocess.run([exe, model_path, trace_path, name.lower(), str(repeats)],
                           check=True, capture_output=True, text=True).stdout.split()
        wall, steps = float(r[1]), int(r[3])
        qpos = np.array([float(x) for x in r[5:15]])
        same = bool(np.array_equal(qpos, data.qpos[:10]))
        out[name] = (wall, steps, same, float(data.qpos[9]))
    return out


def uam_runs(uam: str, repeats: int, tmp: str) -> dict:
    """{label: best wall s} of the 10 s cart-33kg run."""
    scen = os.path.join(ROOT, "scenarios", "cart-33kg.toml")
    best = float("inf")
    for i in range(repeats):
        o = os.path.join(tmp, f"uam-{i}")
        subprocess.run([uam, "run", scen, "--out", o], check=True, capture_output=True)
        with open(os.path.join(o, "summary.json")) as f:
            best = min(best, json.load(f)["wall_time_s"])
    out = {"`uam run`, 2 ms step (summary.json)": best}
    try:
        import uam as uampy
    except ImportError:
        return out
    best = float("inf")
    for _ in range(repeats):
        r = uampy.run(scen, overrides={"timing.physics_dt_s": 0.001})
        best = min(best, r["wall_time_s"])
    out["`uam.run`, 1 ms step (the same run loop)"] = best
    return out


def criterion_run() -> float:
    """The Criterion cart-33kg bench's median [s] (cargo bench, in the repository)."""
    r = subprocess.run(["cargo", "bench", "-q", "-p", "uam-run", "--bench", "cart_run", "--",
                        "--warm-up-time", "2", "--measurement-time", "5", "run/cart-33kg 10 s"],
                       cwd=ROOT, check=True, capture_output=True, text=True)
    for line in r.stdout.splitlines():
        if "time:" in line:
            v = line.split("[")[1].split("]")[0].split()
            x, unit = float(v[2]), v[3]
            return x * {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}[unit]
    sys.exit("no time in the bench's output:\n" + r.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--uam", default=os.path.join(ROOT, "target", "release", "uam"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--criterion", action="store_true", help="also the Criterion bench (a few minutes)")
    a = ap.parse_args()
    print(f"# nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, mujoco {mujoco.__version__}, "
          f"{sysconfig.get_platform()}; 10 s of cart-33kg pushing, best of {a.repeats}")
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_c_loop(tmp)
        mj = c_runs(exe, tmp, a.repeats)
        ours = uam_runs(a.uam, a.repeats, tmp)
    if a.criterion:
        ours["Criterion `cart_run` bench, 2 ms step (median)"] = criterion_run()
    print("| loop | wall per 10 s run | real-time factor |")
    print("|---|---|---|")
    for name, (wall, steps, same, cart) in mj.items():
        print(f"| MuJoCo {mujoco.__version__} C loop, {name}, 1 ms (replayed controls; replay = recorded "
              f"run: {same}; cart moved {cart:.3f} m) | {1e3 * wall:.2f} ms | {c.DURATION_S / wall:.0f}x |")
    for label, wall in ours.items():
        print(f"| {label} | {1e3 * wall:.2f} ms | {c.DURATION_S / wall:.0f}x |")
    for label, wall in ours.items():
        for name, (mwall, _, _, _) in mj.items():
            print(f"# {label} against MuJoCo's C loop {name}: {mwall / wall:.1f}x")
    return 0 if all(v[2] for v in mj.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
