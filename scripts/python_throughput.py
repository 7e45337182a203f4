#!/usr/bin/env python3
"""Throughput of the Python package, side by side in one run (docs/PYTHON.md, "Throughput").

1. The cart scenario (cart-33kg, 1 ms physics steps, 10 s) with the same Python PD controller in
   the loop (scripts/anchors/common.py's HoverPushPD: 4 rotor thrusts at 100 Hz, the arm kept
   level): in `uam.Sim` (the PD's commands held over each 10 ms control period,
   `step(rotor_thrust_n=...)`; its inputs from the simulated sensors) and in MuJoCo 4.0.1
   (scripts/anchors/mujoco_cart.py's model: the PD on MuJoCo's state), Euler and RK4, in two
   MuJoCo loops: the anchors' (servo torque motors, their PD in Python before every 1 ms
   `mj_step`) and MuJoCo's own servos (position actuators with the same PD and torque limit; one
   `mj_step(..., nstep=10)` per control period, no Python between steps: the loop a MuJoCo user
   would write). Best of 3 runs each; steps/s counts 1 ms physics steps. The `uam.Sim` loop runs
   twice: reading `Sim.measurements()` (dicts of fresh arrays, R_WB built in Python) and on the
   lean path (`Sim.step(..., out=buf)`); both give the same log (checked). Per 10 ms control
   period: the time in the PD (the same `HoverPushPD.update` and the arm's level reference on both
   sides) and in the simulator's calls, and what the ratio would be with the PD taking no time.
2. The vector environment (uam.gym.PushVectorEnv, cart-33kg, autoreset) at N = 1, 16, 256 worlds
   with 1 and 2 threads: one environment per thread count, warmed up, then alternated rounds of
   the same number of steps; the median round of each, in environment steps per second (one step
   = 0.1 s simulated per world) and simulated seconds per second, and the 1 -> 2 thread ratio: the
   median over the rounds of each round's ratio (its two runs a second apart). Beside them the cores the process kept busy (CPU time over wall time), the threads
   that did work and the steps per CPU-second, and the machine's own 1 -> 2 scaling measured in
   the same rounds (two processes of plain Python arithmetic against one: what the two cores give
   two independent jobs; on the 2-core VM it drifts between about 1.6x and 2.0x from second to
   second). Single runs one after the other can show any ratio; the alternated medians beside the
   machine's own do not. Run it with nothing else on the machine.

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
TICKS_PER_S = os.sysconf("SC_CLK_TCK")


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


def run_uam(robot, p0, dt_s=DT_S):
    """The same loop on the lean path: `Sim.step(..., out=buf)` writes the measurements (and R_WB
    of the measured attitude) into one preallocated array, nothing else is allocated per period.
    The PD gets the same inputs as in `run_uam_dicts` (the run is the same, bit for bit)."""
    sim = uam.Sim(uam.scenario("cart-33kg"), duration_s=DURATION_S,
                  overrides={"timing.physics_dt_s": dt_s})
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
    """MuJoCo's loops with the same PD, Euler and RK4, best of 3 each: the anchors' loop (servo
    torque motors, their PD in Python before every 1 ms `mj_step`) and MuJoCo's own servos
    (position actuators with the same PD and torque limit, the 10 steps of a control period in one
    `mj_step(..., nstep=10)`). Returns {(loop, integrator): (wall s, cart moved m, mj_step s)}."""
    import mujoco
    import mujoco_cart as mc

    mc.ROBOT = robot
    out = {}
    for loop, servos in (("Python servo PD each step", "motor"), ("position actuators, nstep=10", "position")):
        model = mujoco.MjModel.from_xml_string(mc.mjcf(robot, servos_as=servos))
        data = mujoco.MjData(model)
        thrusts, _ = mc.hover_inputs(model, data)
        for name, integ in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
            model.opt.integrator = integ
            runs = []
            for _ in range(3):
                t0 = time.perf_counter()
                if servos == "motor":
                    d, _, step_s, _ = mc.run_controlled(model, data, thrusts)
                else:
                    d, step_s = mc.run_controlled_actuated(model, data, thrusts)
                runs.append((time.perf_counter() - t0, float(d.qpos[9]), step_s))
            out[(loop, name)] = min(runs)
    return out, mujoco.__version__


def _cpu_ticks():
    """CPU ticks (user + system) of each thread of this process."""
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/stat") as f:
                st = f.read()
        except OSError:
            continue
        fields = st[st.rindex(")") + 2:].split()
        out[tid] = int(fields[11]) + int(fields[12])
    return out


def _burn(dur_s, w):
    end = time.perf_counter() + dur_s
    n = 0
    while time.perf_counter() < end:
        for _ in range(1000):
            n += 1
    os.write(w, f"{n}\n".encode())
    os._exit(0)


def machine_scaling(dur_s=0.5):
    """The machine's own 1 -> 2 scaling at this moment: the loop iterations per second of two
    processes of plain Python arithmetic together over one alone (no shared memory, no
    synchronization: what two cores give two independent jobs)."""
    def rate(k):
        r, w = os.pipe()
        pids = []
        for _ in range(k):
            pid = os.fork()
            if pid == 0:
                _burn(dur_s, w)
            pids.append(pid)
        for pid in pids:
            os.waitpid(pid, 0)
        os.close(w)
        with os.fdopen(r) as f:
            return sum(int(x) for x in f.read().split()) / dur_s
    return rate(2) / rate(1)


def vector_runs(ns, threads, rounds):
    """For each N: one vector environment per thread count, each warmed up for 20 steps (its
    worlds' memory touched, the pool's threads started), then `rounds` rounds that step every
    environment in turn for the same number of steps (autoreset on, as in training); the median
    round of each is reported, and the median of the rounds' 2-thread over 1-thread ratios, so
    that a slower spell of the machine falls on both runs of a round. Returns rows (N, threads,
    env steps/s, (simulated s/s, cores busy, env steps per CPU-second, threads that worked)) and
    (N, "ratio", the median round ratio, the machine's own median 1 -> 2 ratio in those rounds)."""
    rows = []
    for n in ns:
        envs = {t: PushVectorEnv(n, "cart-33kg", duration_s=DURATION_S, num_threads=t) for t in threads}
        a = np.zeros((n, 2))
        for venv in envs.values():
            venv.reset(seed=1)
            for _ in range(20):
                venv.step(a)
        k = max(10, 4096 // n)
        rec = {t: [] for t in threads}
        machine = []
        for _ in range(rounds):
            machine.append(machine_scaling())
            for t, venv in envs.items():
                th0 = _cpu_ticks()
                t0, c0 = time.perf_counter(), time.process_time()
                for _ in range(k):
                    venv.step(a)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                th1 = _cpu_ticks()
                # Threads that ran at least a fifth of the round.
                busy = sum(1 for tid, v in th1.items() if v - th0.get(tid, 0) >= 0.2 * wall * TICKS_PER_S)
                rec[t].append((n * k / wall, cpu / wall, n * k / max(cpu, 1e-9), busy))
        for t in threads:
            r = sorted(rec[t])[len(rec[t]) // 2]
            rows.append((n, t, r[0], (r[0] * 0.1, r[1], r[2], r[3])))
        # The ratio of each round's two runs (a second apart: the same spell of the machine), the
        # median over the rounds.
        pairs = sorted(b[0] / a[0] for a, b in zip(rec[threads[0]], rec[threads[-1]]))
        rows.append((n, "ratio", pairs[len(pairs) // 2], sorted(machine)[len(machine) // 2]))
        del envs
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-mujoco", action="store_true")
    ap.add_argument("--n", type=int, nargs="*", default=[1, 16, 256])
    ap.add_argument("--rounds", type=int, default=11, help="alternated rounds per vector-env size")
    a = ap.parse_args()
    robot = c.load_robot()
    p0 = np.array([0.0, 0.0, 1.0])
    steps = round(DURATION_S / DT_S)
    print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, nproc {os.cpu_count()}, "
          f"load {os.getloadavg()[0]:.1f}, uam {uam.__version__}, numpy {np.__version__}")
    periods = round(DURATION_S / 0.01)
    lines = []
    print("| loop (cart-33kg, 10 s, 1 ms physics steps, the same Python PD at 100 Hz) | steps/s | real-time factor "
          "| per 10 ms period | of which the PD | of which the simulator's call | cart moved |")
    print("|---|---|---|---|---|---|---|")
    for label, fn in (("`uam.Sim`, `measurements()` dicts", run_uam_dicts), ("`uam.Sim`, lean path", run_uam)):
        wall, (r, pd_s, step_s) = min((fn(robot, p0) for _ in range(3)), key=lambda x: x[0])
        moved = r.log["structure_x_m"][-1] - r.log["structure_x_m"][0]
        lines.append((label, wall, r, pd_s, step_s))
        print(f"| {label} | {steps / wall:,.0f} | {DURATION_S / wall:.1f}x | {1e6 * wall / periods:.0f} us "
              f"| {1e6 * pd_s / periods:.0f} us | {1e6 * step_s / periods:.0f} us | {moved:.3f} m ({r['outcome']}) |")
    same = all(np.array_equal(lines[0][2].log[k], lines[1][2].log[k]) for k in lines[0][2].log)
    best, pd_lean, step_lean = lines[1][1], lines[1][3], lines[1][4]
    # For reference: the same lean loop at the scenarios' default 2 ms physics step.
    wall, (r, pd_s, step_s) = min((run_uam(robot, p0, 0.002) for _ in range(3)), key=lambda x: x[0])
    moved = r.log["structure_x_m"][-1] - r.log["structure_x_m"][0]
    print(f"| `uam.Sim`, lean path, at the default 2 ms physics step | - | {DURATION_S / wall:.1f}x "
          f"| {1e6 * wall / periods:.0f} us | {1e6 * pd_s / periods:.0f} us | {1e6 * step_s / periods:.0f} us "
          f"| {moved:.3f} m ({r['outcome']}) |")
    mj = {}
    if not a.no_mujoco:
        mj, ver = mujoco_runs(robot)
        for (loop, name), (wall, cart, mj_s) in mj.items():
            print(f"| MuJoCo {ver} {name}, {loop} | {steps / wall:,.0f} | {DURATION_S / wall:.1f}x "
                  f"| {1e6 * wall / periods:.0f} us | (the same PD) | {1e6 * mj_s / periods:.0f} us (`mj_step`) "
                  f"| {cart:.3f} m |")
    print(f"\n# the two uam loops give the same log, bit for bit: {same}")
    for (loop, name), (wall, cart, mj_s) in mj.items():
        print(f"# MuJoCo {name}, {loop}: uam.Sim (lean) {wall / best:.1f}x faster; the simulators' calls alone "
              f"{mj_s / step_lean:.1f}x; with the PD taking no time (its share of the loop removed on both "
              f"sides) at most {(wall - pd_lean) / (best - pd_lean):.1f}x; a simulator taking no time would be "
              f"{wall / pd_lean:.1f}x faster than this MuJoCo loop")
    print("\n| vector environment (cart-33kg, 0.1 s per env step, autoreset) | 1 thread | 2 threads | 1 -> 2 "
          "| the machine's 1 -> 2 in the same rounds |")
    print("|---|---|---|---|---|")
    cells = {}
    for n, t, x, extra in vector_runs(a.n, [1, 2], a.rounds):
        if t == "ratio":
            print(f"| N = {n} | {cells[1]} | {cells[2]} | {x:.2f}x | {extra:.2f}x |")
        else:
            sim_rate, cores, per_cpu_s, busy = extra
            cells[t] = (f"{x:,.0f} steps/s, {sim_rate:,.0f} sim-s/s ({cores:.2f} cores busy, {busy} "
                        f"thread(s) working, {per_cpu_s:,.0f} steps per CPU-s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
