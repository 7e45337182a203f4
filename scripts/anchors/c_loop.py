#!/usr/bin/env python3
"""MuJoCo 4.0.1's C stepping loop on the anchors' cart model, beside `uam run` in the same run.

1. Records the controls of mujoco_cart.py's pushing run (the Python PD, servo torques every 1 ms
   step), Euler and RK4, and replays them in C (mujoco_c_loop.c, built here with the system C
   compiler against the libmujoco of the installed mujoco wheel): 10 s of the same push at 1 ms
   steps with no Python per step. The replay's end state must equal the recorded run's, bit for
   bit (checked).
2. `uam run scenarios/cart-33kg.toml` (the CLI: its summary.json's wall_time_s; the shipped 2 ms
   step) and, through the Python package, the same run at a 1 ms physics step;
   with `--criterion`, the Criterion bench of the same run (`cargo bench -p uam-run --bench
   cart_run`, its median).
3. Runs every loop once per round, in turn, for --rounds rounds (the machine's speed drifts by up
   to 2x over seconds: the loops of a round see the same spell), and prints each one's median,
   its real-time factor and the median of the rounds' ratios.

    python scripts/anchors/c_loop.py --uam target/release/uam [--rounds 9] [--criterion]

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


def c_setup(tmp: str) -> dict:
    """Records the Python run's controls for each integrator; returns {integrator: (model path,
    trace path, the recorded end qpos[:10], cart moved)}."""
    robot = c.load_robot()
    mc.ROBOT = robot
    model_path = os.path.join(tmp, "cart.xml")
    with open(model_path, "w") as f:
        f.write(mc.mjcf(robot))
    out = {}
    for name, integ in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
        model = mujoco.MjModel.from_xml_path(model_path)
        data = mujoco.MjData(model)
        thrusts, _ = mc.hover_inputs(model, data)
        model.opt.integrator = integ
        mc.reset(model, data, thrusts)
        act0 = data.act.copy()
        trace: list = []
        mc.run_controlled(model, data, thrusts, trace)
        trace_path = os.path.join(tmp, f"trace-{name}.bin")
        hdr = np.array([len(trace), model.nu, model.na], dtype="<f8")
        with open(trace_path, "wb") as f:
            f.write(hdr.tobytes() + act0.astype("<f8").tobytes() + np.array(trace, dtype="<f8").tobytes())
        out[name] = (model_path, trace_path, data.qpos[:10].copy(), float(data.qpos[9]))
    return out


def c_once(exe: str, name: str, setup: tuple) -> tuple[float, bool]:
    """One C replay: (wall s, its end state equals the recorded run's)."""
    model_path, trace_path, qpos_ref, _ = setup
    r = subprocess.run([exe, model_path, trace_path, name.lower(), "1"],
                       check=True, capture_output=True, text=True).stdout.split()
    qpos = np.array([float(x) for x in r[5:15]])
    return float(r[1]), bool(np.array_equal(qpos, qpos_ref))


def uam_once(uam: str, tmp: str) -> float:
    """One `uam run` of cart-33kg: summary.json's wall_time_s."""
    o = os.path.join(tmp, "uam-run")
    subprocess.run([uam, "run", os.path.join(ROOT, "scenarios", "cart-33kg.toml"), "--out", o],
                   check=True, capture_output=True)
    with open(os.path.join(o, "summary.json")) as f:
        return json.load(f)["wall_time_s"]


def uampy_once() -> float | None:
    """The same run at a 1 ms step through the Python package (None without it)."""
    try:
        import uam as uampy
    except ImportError:
        return None
    r = uampy.run(os.path.join(ROOT, "scenarios", "cart-33kg.toml"), overrides={"timing.physics_dt_s": 0.001})
    return r["wall_time_s"]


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
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--criterion", action="store_true", help="also the Criterion bench (a few minutes)")
    a = ap.parse_args()
    print(f"# nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, mujoco {mujoco.__version__}, "
          f"{sysconfig.get_platform()}; 10 s of cart-33kg pushing; {a.rounds} rounds, each running every "
          "loop once in turn; medians, and the median of each round's ratio")
    walls: dict = {}
    same = True
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_c_loop(tmp)
        setups = c_setup(tmp)
        for _ in range(a.rounds):
            for name, st in setups.items():
                w, ok = c_once(exe, name, st)
                same &= ok
                walls.setdefault(f"MuJoCo {mujoco.__version__} C loop, {name}, 1 ms", []).append(w)
            walls.setdefault("`uam run`, 2 ms step (summary.json)", []).append(uam_once(a.uam, tmp))
            w = uampy_once()
            if w is not None:
                walls.setdefault("`uam.run`, 1 ms step (the same run loop)", []).append(w)
    med = lambda v: sorted(v)[len(v) // 2]
    print(f"# the C replays end where the recorded runs ended, bit for bit: {same}; cart moved "
          + ", ".join(f"{n} {st[3]:.3f} m" for n, st in setups.items()))
    if a.criterion:
        walls["Criterion `cart_run` bench, 2 ms step (median)"] = [criterion_run()]
    print("| loop | wall per 10 s run (median; range) | real-time factor |")
    print("|---|---|---|")
    for label, v in walls.items():
        print(f"| {label} | {1e3 * med(v):.2f} ms ({1e3 * min(v):.2f}-{1e3 * max(v):.2f}) | {c.DURATION_S / med(v):.0f}x |")
    mj = {k: v for k, v in walls.items() if k.startswith("MuJoCo")}
    for label, v in walls.items():
        if label.startswith("MuJoCo"):
            continue
        for mlabel, mv in mj.items():
            if len(v) == len(mv):
                r = med([m / x for m, x in zip(mv, v)])
            else:
                r = med(mv) / med(v)
            print(f"# {label} against {mlabel}: {r:.1f}x")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
