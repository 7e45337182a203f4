#!/usr/bin/env python3
"""MuJoCo anchor: the cart-33kg scenario (quadrotor + 2-DoF arm + 33 kg cart) at 1 ms steps.

The MJCF is generated from robots/s500-2dof.toml: a free 2.3 kg base, arm joints about x_B then
y_B (0.005 kg m^2 armature each), a 0.03 m pad sphere at the arm tip, 4 rotor thrust actuators on
sites (gear along z_B with the drag torque +-0.016 m, first-order 0.03 s lag as MuJoCo's "filter"
dynamics, 0-20 N), 2 servo torque motors (+-4.1 N m). The cart is a 33 kg box (0.8 x 0.6 m
footprint, face x = 0.6 m) on slide-x, slide-y and yaw joints with MuJoCo's dry friction
(frictionloss = 0.028 M g) and 2 N s/m damping instead of our stick-slip model; the pad-cart contact
is MuJoCo's soft contact with solref = (-5000 N/m, -100 N s/m), mu 0.5. Only the pad and the cart
face collide.

(a) the raw mj_step loop, constant hover thrusts and servo gravity torques (Euler and RK4);
(b) the same loop with a Python PD hover/push controller: 4 thrusts every 10 ms, servo PD torques
every step. Best of 3 repetitions of 10 s of simulated time, one process.
"""

import time

import mujoco
import numpy as np

import common as c

P0_W = np.array([0.0, 0.0, 1.0])  # scenarios/cart-33kg.toml: multirotor CoM
CART_X_M, CART_MASS_KG = 1.0, 33.0


def mjcf(robot, servos_as="motor"):
    """The MJCF of the robot and the cart. `servos_as="motor"`: the servos are torque motors (the
    Python loop computes their PD torque every step); `"position"`: MuJoCo's position actuators
    with the same PD (kp 20 N m/rad, kv 0.6 N m s/rad, the stall torque as force range), so that
    MuJoCo steps the servos itself and the arm's joint references are the controls."""
    v3 = lambda x: " ".join(repr(float(t)) for t in x)
    diag = lambda d: v3([d["xx"], d["yy"], d["zz"]])
    b = robot["base"]
    body = ""
    for i, j in reversed(list(enumerate(robot["joints"]))):
        ln = j["link"]
        pad = ""
        if i + 1 == robot["end_effector"]["link"]:
            ee = robot["end_effector"]
            pad = f'<geom name="pad" type="sphere" size="{ee["pad_radius_m"]}" pos="{v3(ee["offset_m"])}" contype="1" friction="0.5 0.005 0.0001" solref="-5000 -100"/>'
        arm = robot["servos"][i]["armature_kg_m2"]
        body = (f'<body name="link{i + 1}" pos="{v3(j["origin_xyz_m"])}">'
                f'<joint name="{j["name"]}" type="hinge" axis="{v3(j["axis"])}" armature="{arm}"/>'
                f'<inertial pos="{v3(ln["com_m"])}" mass="{ln["mass_kg"]}" diaginertia="{diag(ln["inertia_kg_m2"])}"/>'
                f'{pad}{body}</body>')
    sites = "".join(f'<site name="rotor{k}" pos="{v3(r["position_m"])}"/>' for k, r in enumerate(robot["rotors"]))
    rotors = "".join(
        f'<general site="rotor{k}" gear="0 0 1 0 0 {(-1 if r["spin"] == "ccw" else 1) * r["drag_to_thrust_m"]}" '
        f'dyntype="filter" dynprm="{r["time_constant_s"]}" ctrlrange="{r["thrust_min_n"]} {r["thrust_max_n"]}"/>'
        for k, r in enumerate(robot["rotors"]))
    if servos_as == "position":
        servos = "".join(
            f'<position joint="{j["name"]}" kp="{c.SERVO_KP_N_M_RAD}" kv="{c.SERVO_KD_N_M_S_RAD}" ctrllimited="false" '
            f'forcelimited="true" forcerange="-{s["torque_limit_n_m"]} {s["torque_limit_n_m"]}"/>'
            for j, s in zip(robot["joints"], robot["servos"]))
    else:
        servos = "".join(
            f'<motor joint="{j["name"]}" ctrlrange="-{s["torque_limit_n_m"]} {s["torque_limit_n_m"]}"/>'
            for j, s in zip(robot["joints"], robot["servos"]))
    m, (lx, ly) = CART_MASS_KG, (0.8, 0.6)
    return f"""
<mujoco model="cart-33kg">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{c.DT_S}" gravity="0 0 -{c.G_M_S2}"/>
  <default><geom contype="0" conaffinity="0" condim="3"/><general ctrllimited="true"/><motor ctrllimited="true"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="base" pos="{v3(P0_W)}">
      <freejoint/>
      <inertial pos="0 0 0" mass="{b["mass_kg"]}" diaginertia="{diag(b["inertia_kg_m2"])}"/>
      <geom type="box" size="0.12 0.12 0.03"/>
      {sites}{body}
    </body>
    <body name="cart" pos="{CART_X_M} 0 0">
      <joint name="cart_x" type="slide" axis="1 0 0" frictionloss="{0.028 * m * c.G_M_S2}" damping="2"/>
      <joint name="cart_y" type="slide" axis="0 1 0" frictionloss="{0.028 * m * c.G_M_S2}" damping="2"/>
      <joint name="cart_yaw" type="hinge" axis="0 0 1" frictionloss="1" damping="1"/>
      <inertial pos="0 0 0.65" mass="{m}" diaginertia="{m * (ly**2 + 1.3**2) / 12} {m * (lx**2 + 1.3**2) / 12} {m * (lx**2 + ly**2) / 12}"/>
      <geom name="face" type="box" size="{lx / 2} {ly / 2} 0.4" pos="0 0 0.9" conaffinity="1" friction="0.5 0.005 0.0001"/>
    </body>
  </worldbody>
  <actuator>{rotors}{servos}</actuator>
</mujoco>"""


def hover_inputs(model, data):
    """Rotor thrusts and servo torques that hold the initial state (gravity of the whole vehicle)."""
    mujoco.mj_forward(model, data)
    robot_bodies = range(1, model.nbody - 1)  # base and links (the cart is the last body)
    tau_W = sum(np.cross(data.xipos[i] - P0_W, [0, 0, -model.body_mass[i] * c.G_M_S2]) for i in robot_bodies)
    weight = sum(model.body_mass[i] for i in robot_bodies) * c.G_M_S2
    thrusts = np.linalg.solve(c.allocation_matrix(ROBOT), np.concatenate([[weight], -tau_W]))
    return thrusts, data.qfrc_bias[6:8].copy()


def reset(model, data, thrusts):
    mujoco.mj_resetData(model, data)
    data.act[:4] = thrusts  # rotors start at hover thrust (the filter state)


def run_raw(model, data, ctrl, thrusts):
    reset(model, data, thrusts)
    data.ctrl[:] = ctrl
    for _ in range(round(c.DURATION_S / c.DT_S)):
        mujoco.mj_step(model, data)
    return data


def run_controlled(model, data, thrusts, trace=None):
    """10 s under the Python PD (servo PD torques in Python every step); `trace`, if a list,
    gets a copy of the controls of every step (for the C loop's replay, c_loop.py)."""
    reset(model, data, thrusts)
    ctl = c.HoverPushPD(ROBOT, P0_W)
    limits = np.array([s["torque_limit_n_m"] for s in ROBOT["servos"]])
    masses = model.body_mass[1:-1, None] * np.array([0.0, 0.0, -c.G_M_S2])
    R, f6, q_ref = np.zeros(9), np.zeros(6), np.zeros(2)
    max_fn, step_s, touching = 0.0, 0.0, 0
    for k in range(round(c.DURATION_S / c.DT_S)):
        if k % c.CONTROL_EVERY == 0:
            mujoco.mju_quat2Mat(R, data.qpos[3:7])
            R_WB = R.reshape(3, 3)
            tau_g_W = np.cross(data.xipos[1:-1] - data.qpos[:3], masses).sum(axis=0)
            # Free joint: linear velocity in W, angular velocity in B.
            data.ctrl[:4] = ctl.update(k * c.DT_S, data.qpos[:3], data.qvel[:3], R_WB, data.qvel[3:6], R_WB.T @ tau_g_W)
            q_ref = c.arm_level_reference_rad(R_WB)
        data.ctrl[4:6] = c.servo_pd_torque(data.qpos[7:9], data.qvel[6:8], q_ref, limits)
        if trace is not None:
            trace.append(data.ctrl.copy())
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        step_s += time.perf_counter() - t0
        if data.ncon:
            touching += 1
            mujoco.mj_contactForce(model, data, 0, f6)
            max_fn = max(max_fn, f6[0])
    return data, max_fn, step_s, touching / round(c.DURATION_S / c.DT_S)


def run_controlled_actuated(model, data, thrusts):
    """The loop of `run_controlled` on the model of `mjcf(robot, servos_as="position")`: the same
    PD every 10 ms, the arm's joint references as the servos' controls, and the 10 physics steps
    of each control period in one `mj_step(model, data, nstep)` call (no Python between steps).
    Returns (data, time inside mj_step [s])."""
    reset(model, data, thrusts)
    ctl = c.HoverPushPD(ROBOT, P0_W)
    masses = model.body_mass[1:-1, None] * np.array([0.0, 0.0, -c.G_M_S2])
    R = np.zeros(9)
    step_s = 0.0
    for k in range(0, round(c.DURATION_S / c.DT_S), c.CONTROL_EVERY):
        mujoco.mju_quat2Mat(R, data.qpos[3:7])
        R_WB = R.reshape(3, 3)
        tau_g_W = np.cross(data.xipos[1:-1] - data.qpos[:3], masses).sum(axis=0)
        data.ctrl[:4] = ctl.update(k * c.DT_S, data.qpos[:3], data.qvel[:3], R_WB, data.qvel[3:6], R_WB.T @ tau_g_W)
        data.ctrl[4:6] = c.arm_level_reference_rad(R_WB)
        t0 = time.perf_counter()
        mujoco.mj_step(model, data, c.CONTROL_EVERY)
        step_s += time.perf_counter() - t0
    return data, step_s


def run_timed(model, data, thrusts):
    t0 = time.perf_counter()
    out = run_controlled(model, data, thrusts)
    return time.perf_counter() - t0, out


def main():
    global ROBOT
    ROBOT = c.load_robot()
    model = mujoco.MjModel.from_xml_string(mjcf(ROBOT))
    data = mujoco.MjData(model)
    thrusts, servo_tau = hover_inputs(model, data)
    steps = round(c.DURATION_S / c.DT_S)
    print(f"# mujoco {mujoco.__version__}: nq={model.nq} nv={model.nv} nu={model.nu} na={model.na}, "
          f"hover thrusts {np.round(thrusts, 3).tolist()} N, servo torques {np.round(servo_tau, 4).tolist()} N m")
    for name, integ in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
        model.opt.integrator = integ
        wall, d = c.best_of(lambda: run_raw(model, data, np.concatenate([thrusts, servo_tau]), thrusts))
        c.report(f"mujoco raw mj_step {name}", "quad+arm+33kg cart, const hover inputs, no Python per step",
                 steps, wall)
        print(f"#   end state: base {np.round(d.qpos[:3], 3).tolist()} m, arm {np.round(d.qpos[7:9], 3).tolist()} rad")
        walls = [run_timed(model, data, thrusts) for _ in range(c.REPEATS)]
        wall, (d, fn, _, touching) = min(walls, key=lambda w: w[0])
        c.report(f"mujoco + Python PD {name}", "quad+arm+33kg cart, PD push 100 Hz, servo PD 1 kHz",
                 steps, wall)
        c.report(f"  of which mj_step {name}", f"the same run, time inside mj_step only (pad on the cart {touching:.0%} of it)",
                 steps, min(w[1][2] for w in walls))
        print(f"#   end state: base {np.round(d.qpos[:3], 3).tolist()} m, cart moved {d.qpos[9] :.3f} m, "
              f"max pad normal force {fn:.1f} N")


if __name__ == "__main__":
    main()
