#!/usr/bin/env python3
"""Throughput of the Python package, side by side in one run (docs/PYTHON.md, "Throughput").

1. The cart scenario (cart-33kg, 1 ms physics steps, 10 s) with the same Python PD controller in
   the loop (scripts/anchors/common.py's HoverPushPD: 4 rotor thrusts at 100 Hz, the arm kept
   level): in `uam.Sim` (the PD's commands held over each 10 ms control period, `step(rotor_thrust_n=...)`;
   its inputs from the simulated sensors) and in MuJoCo 4.0.1 (scripts/anchors/mujoco_cart.py's
   model and loop: the PD on MuJoCo's state, the servo PD in Python every 1 ms step, MuJoCo having
   no servo model), Euler and RK4. Best of 3 runs each; steps/s counts 1 ms physics steps. The
   `uam.Sim` loop runs twice: reading `Sim.measurements()` (dicts of fresh arrays, R_WB built in
   Python) and on the lean path (`Sim.step(..., out=buf)`: the measurements and R_WB written into
   one preallocated array); both give the same log (checked). Per 10 ms control period it prints
   the time in the PD (on both sides the same `HoverPushPD.update` at 100 Hz, plus the arm's level
   reference) and in the simulator, and the bound the PD alone sets on the ratio: MuJoCo's period
   over the PD's time, the ratio a simulator taking no time would reach.
2. The vector environment (uam.gym.PushVectorEnv, cart-33kg) at N = 1, 16, 256 worlds with 1 and 2
   threads: environment steps per second (one step = 0.1 s simulated per world) and simulated
   seconds per second, and the 1 -> 2 thread ratio; beside them the cores the process kept busy
   on average (CPU time over wall time) and the steps per CPU-second: on a machine other jobs
   load, the process may get less than one core whatever its threads, and the ratio then says
   nothing about the scaling; the steps per CPU-second say whether threads add work.

    python scripts/python_throughput.py            # needs uam (pip install ./python) and mujoco==4.0.1
    python scripts/python_throughput.py --no-mujoco
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

import uam
from uam.gym import PushVectorEnv

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "anchors"))
import common as c  # noqa: E402  (scripts/anchors/common.py)

DT_S = 0.001
DURATION_S = 10.0


def euler_to_R(e):
    """R_WB of ZYX Euler angles (roll, pitch, yaw)."""
    cr, sr = math.cos(e[0]), math.sin(e[0])
    cp, sp = math.cos(e[1]), math.sin(e[1])
    cy, sy = math.cos(e[2]), math.sin(e[2])
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def run_uam_dicts(robot, p0):
    """10 s of cart-33kg at 1 ms with the anchors' Python PD in the loop, reading
    `Sim.measurements()` (dicts of fresh arrays) and building R_WB in Python; returns
    (wall s, (result, PD s, step s))."""
    sim = uam.Sim(uam.scenario("cart-33kg"), duration_s=DURATION_S,
                  overrides={"timing.physics_dt_s": DT_S})
    t0 = time.perf_counter()
    ctl = c.HoverPushPD(robot, p0)
    prev, v = None, np.zeros(3)
    zero = np.zeros(3)
    period = sim.control_period_s
    going = True
    pd_s = step_s = 0.0
    while going:
        m = sim.measurements()
        pos, att = m["position"], m["attitude"]
        if pos is None or att is None:
            going = sim.step()
            continue
        p = pos["p_WC"]
        if prev is not None:
            v = v + 0.3 * ((p - prev) / period - v)
        prev = p
        t1 = time.perf_counter()
        R = euler_to_R(att["euler_rad"])
        f = ctl.update(sim.t_s, p, v, R, att["omega_B_rad_s"], zero)
        q = c.arm_level_reference_rad(R)
        t2 = time.perf_counter()
        going = sim.step(rotor_thrust_n=f, joint_ref_rad=q)
        step_s += time.perf_counter() - t2
        pd_s += t2 - t1
    wall = time.perf_counter() - t0
    return wall, (sim.result(), pd_s, step_s)


def run_uam(robot, p0):
    """The same loop on the lean path: `Sim.step(..., out=buf)` writes the measurements (and R_WB
    of the measured attitude) into one preallocated array, nothing else is allocated per period.
    The PD gets the same inputs as in `run_uam_dicts` (the run is the same, bit for bit)."""
    sim = uam.Sim(uam.scenario("cart-33kg"), duration_s=DURATION_S,
                  overrides={"timing.physics_dt_s": DT_S})
    t0 = time.perf_counter()
    ctl = c.HoverPushPD(robot, p0)
    idx = {n: i for i, n in enumerate(uam.Sim.MEASUREMENT_FIELDS)}
    buf = np.empty(len(uam.Sim.MEASUREMENT_FIELDS))
    i_p, i_w, i_r = idx["p_WC_x"], idx["omega_B_x_rad_s"], idx["R_WB_00"]
    i_t, i_a = idx["t_s"], idx["att_roll_rad"]
    prev, v = None, np.zeros(3)
    zero = np.zeros(3)
    period = sim.control_period_s
    sim.measure(buf)
    going = True
    pd_s = step_s = 0.0
    while going:
        if buf[i_t] != buf[i_t] or buf[i_a] != buf[i_a]:  # NaN: no measurement yet
            going = sim.step(out=buf)
            continue
        p = buf[i_p:i_p + 3].copy()
        if prev is not None:
            v = v + 0.3 * ((p - prev) / period - v)
        prev = p
        t1 = time.perf_counter()
        R = buf[i_r:i_r + 9].reshape(3, 3)
        f = ctl.update(sim.t_s, p, v, R, buf[i_w:i_w + 3], zero)
        q = c.arm_level_reference_rad(R)
        t2 = time.perf_counter()
        going = sim.step(rotor_thrust_n=f, joint_ref_rad=q, out=buf)
        step_s += time.perf_counter() - t2
        pd_s += t2 - t1
    wall = time.perf_counter() - t0
    return wall, (sim.result(), pd_s, step_s)


def mujoco_runs(robot):
    import mujoco
    import mujoco_cart as mc

    mc.ROBOT = robot
    model = mujoco.MjModel.from_xml_string(mc.mjcf(robot))
    data = mujoco.MjData(model)
    thrusts, _ = mc.hover_inputs(model, data)
    out = {}
    for name, integ in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
        model.opt.integrator = integ
        walls = [mc.run_timed(model, data, thrusts) for _ in range(3)]
        wall, (d, _, step_s, _) = min(walls, key=lambda w: w[0])
        out[name] = (wall, float(d.qpos[9]), step_s)
    return out, mujoco.__version__


def vector_runs(ns, threads):
    rows = []
    for n in ns:
        rates = {}
        for t in threads:
            venv = PushVectorEnv(n, "cart-33kg", duration_s=DURATION_S, num_threads=t)
            venv.reset(seed=1)
            a = np.zeros((n, 2))
            k = max(3, min(60, 2000 // n))
            venv.step(a)  # warm
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(k):
                venv.step(a)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            steps = n * k / wall
            rates[t] = steps
            rows.append((n, t, steps, (steps * 0.1, cpu / wall, n * k / cpu)))
        rows.append((n, "ratio", rates[threads[-1]] / rates[threads[0]], None))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-mujoco", action="store_true")
    ap.add_argument("--n", type=int, nargs="*", default=[1, 16, 256])
    a = ap.parse_args()
    robot = c.load_robot()
    p0 = np.array([0.0, 0.0, 1.0])
    steps = round(DURATION_S / DT_S)
    print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, nproc {os.cpu_count()}, "
          f"load {os.getloadavg()[0]:.1f}, uam {uam.__version__}, numpy {np.__version__}")
    periods = round(DURATION_S / 0.01)
    lines = []
    for label, fn in (("uam.Sim + Python PD, dicts", run_uam_dicts), ("uam.Sim + Python PD, lean", run_uam)):
        wall, (r, pd_s, step_s) = min((fn(robot, p0) for _ in range(3)), key=lambda x: x[0])
        moved = r.log["structure_x_m"][-1] - r.log["structure_x_m"][0]
        lines.append((label, wall, r, pd_s))
        print(f"{label:32s} | {steps / wall:10,.0f} steps/s | {DURATION_S / wall:8.1f}x real time "
              f"| outcome {r['outcome']}, cart moved {moved:.3f} m | per 10 ms period: "
              f"{1e6 * wall / periods:.0f} us, PD {1e6 * pd_s / periods:.0f} us ({pd_s / wall:.0%}), "
              f"step call {1e6 * step_s / periods:.0f} us")
    same = all(np.array_equal(lines[0][2].log[k], lines[1][2].log[k]) for k in lines[0][2].log)
    print(f"# the two uam loops give the same log: {same}")
    best, pd_lean = lines[1][1], lines[1][3]
    if not a.no_mujoco:
        mj, ver = mujoco_runs(robot)
        for name, (wall, cart, mj_s) in mj.items():
            print(f"MuJoCo {ver} + Python PD {name:5s}   | {steps / wall:10,.0f} steps/s | {DURATION_S / wall:8.1f}x real time "
                  f"| cart moved {cart:.3f} m | per 10 ms period: {1e6 * wall / periods:.0f} us, "
                  f"mj_step {1e6 * mj_s / periods:.0f} us | uam.Sim (lean) is {wall / best:.1f}x faster "
                  f"(at most {wall / pd_lean:.1f}x with the same PD and a simulator taking no time)")
    print("# vector environment (cart-33kg, one env step = 0.1 s simulated per world)")
    for n, t, x, sim_s in vector_runs(a.n, [1, 2]):
        if t == "ratio":
            print(f"N = {n:4d}: 1 -> 2 threads {x:.2f}x")
        else:
            sim_rate, cores, per_cpu_s = sim_s
            print(f"N = {n:4d}, {t} thread(s) | {x:10,.0f} env steps/s | {sim_rate:10,.1f} simulated s/s "
                  f"| {cores:.2f} cores busy on average, {per_cpu_s:10,.0f} env steps per CPU-second")
    return 0


if __name__ == "__main__":
    sys.exit(main())
