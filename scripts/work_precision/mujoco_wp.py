#!/usr/bin/env python3
"""MuJoCo's work-precision on the cart anchor (scripts/anchors/mujoco_cart.py's MJCF and Python PD
push controller, 10 s): Euler, RK4 and implicitfast at several steps against MuJoCo's own RK4 run
at 1/16 ms. Error: the worst over the 10 ms control instants of the pad centre's position
difference [m] and of the base attitude difference (rotation angle) [deg]. Wall: one run in this
process, the Python controller included (mj_step alone also given). Prints CSV on stdout:
sim,integrator,dt_s,ee_err_mm,att_err_deg,wall_s,mj_step_s
"""

import os
import sys
import time

import mujoco
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "anchors"))
import common as c  # noqa: E402
import mujoco_cart as mc  # noqa: E402

INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


def run(robot, dt, integrator):
    c.DT_S = dt
    mc.ROBOT = robot
    model = mujoco.MjModel.from_xml_string(mc.mjcf(robot))
    model.opt.integrator = INTEGRATORS[integrator]
    data = mujoco.MjData(model)
    thrusts, _ = mc.hover_inputs(model, data)
    mc.reset(model, data, thrusts)
    ctl = c.HoverPushPD(robot, mc.P0_W)
    limits = np.array([s["torque_limit_n_m"] for s in robot["servos"]])
    masses = model.body_mass[1:-1, None] * np.array([0.0, 0.0, -c.G_M_S2])
    pad = model.geom("pad").id
    every = round(0.01 / dt)
    R, q_ref = np.zeros(9), np.zeros(2)
    pads, quats = [], []
    step_s = 0.0
    t0 = time.perf_counter()
    for k in range(round(c.DURATION_S / dt)):
        if k % every == 0:
            pads.append(data.geom_xpos[pad].copy())
            quats.append(data.qpos[3:7].copy())
            mujoco.mju_quat2Mat(R, data.qpos[3:7])
            R_WB = R.reshape(3, 3)
            tau_g_W = np.cross(data.xipos[1:-1] - data.qpos[:3], masses).sum(axis=0)
            data.ctrl[:4] = ctl.update(k * dt, data.qpos[:3], data.qvel[:3], R_WB, data.qvel[3:6], R_WB.T @ tau_g_W)
            q_ref = c.arm_level_reference_rad(R_WB)
        data.ctrl[4:6] = c.servo_pd_torque(data.qpos[7:9], data.qvel[6:8], q_ref, limits)
        s0 = time.perf_counter()
        mujoco.mj_step(model, data)
        step_s += time.perf_counter() - s0
    return np.array(pads), np.array(quats), time.perf_counter() - t0, step_s


def main():
    robot = c.load_robot()
    ref_p, ref_q, _, _ = run(robot, 1e-3 / 16, "RK4")
    print("sim,integrator,dt_s,ee_err_mm,att_err_deg,wall_s,mj_step_s")
    for integ in INTEGRATORS:
        for dt in (2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4):  # steps dividing the 10 ms control period
            p, q, wall, step_s = run(robot, dt, integ)
            n = min(len(p), len(ref_p))
            ee = np.linalg.norm(p[:n] - ref_p[:n], axis=1).max()
            dots = np.clip(np.abs(np.sum(q[:n] * ref_q[:n], axis=1)), 0.0, 1.0)
            att = np.degrees(2 * np.arccos(dots)).max()
            print(f"mujoco,{integ},{dt},{ee * 1e3:.4f},{att:.4f},{wall:.4f},{step_s:.4f}", flush=True)


if __name__ == "__main__":
    main()
