"""Shared pieces of the Python anchors: the robot file, rotor allocation, a PD hover/push controller.

The controller is deliberately simple (it is a timing anchor, not the paper's DOB controller): a
position PD with gravity feed-forward gives the desired force, its direction and a zero yaw give the
desired attitude (geometric SE(3) error, Lee et al. 2010), an attitude PD plus the arm's gravity
moment give the body torque, and the 4x4 allocation inverse turns thrust and torque into rotor
thrusts. It runs at 100 Hz in both anchors. The x reference holds for 1 s, then moves forward at
0.15 m/s, so the pad reaches the cart face (0.12 m ahead at the start) and pushes it.
"""

import os
import time
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
ROBOT = os.path.join(ROOT, "robots", "s500-2dof.toml")
G_M_S2 = 9.81
DT_S = 1.0e-3          # physics step
CONTROL_EVERY = 10     # physics steps per control update (100 Hz)
DURATION_S = 10.0      # simulated time per run
REPEATS = 3            # best of 3, one process


def load_robot(path=ROBOT):
    with open(path, "rb") as f:
        return tomllib.load(f)


def allocation_matrix(robot):
    """Rows: total thrust, torque x_B, torque y_B, torque z_B, per rotor thrust (N) in columns."""
    cols = []
    for r in robot["rotors"]:
        x, y = r["position_m"][0], r["position_m"][1]
        drag = (-1.0 if r["spin"] == "ccw" else 1.0) * r["drag_to_thrust_m"]  # ccw: -z_B reaction
        cols.append([1.0, y, -x, drag])
    return np.array(cols).T


def total_mass_kg(robot):
    return robot["base"]["mass_kg"] + sum(j["link"]["mass_kg"] for j in robot["joints"])


def x_reference_m(t_s, x0_m):
    return x0_m + 0.15 * max(t_s - 1.0, 0.0)


class HoverPushPD:
    """Position PD + geometric attitude PD + allocation. Gains for a 2.5 kg vehicle at 100 Hz."""

    def __init__(self, robot, p_ref_W):
        self.m = total_mass_kg(robot)
        self.alloc_inv = np.linalg.inv(allocation_matrix(robot))
        self.f_max = np.array([r["thrust_max_n"] for r in robot["rotors"]])
        self.p_ref_W = np.array(p_ref_W, dtype=float)
        self.kp, self.kd = 10.0, 6.0                              # 1/s^2, 1/s
        self.a_xy_max = G_M_S2 * np.tan(np.radians(30.0))         # at most 30 deg of tilt
        self.kr, self.kw = np.array([2.5, 2.5, 1.0]), np.array([0.45, 0.45, 0.3])

    def update(self, t_s, p_W, v_W, R_WB, w_B, tau_gravity_B):
        """Rotor thrusts [N] from the vehicle state; tau_gravity_B is the arm's gravity moment."""
        p_ref = self.p_ref_W.copy()
        p_ref[0] = x_reference_m(t_s, self.p_ref_W[0])
        a_W = self.kp * (p_ref - p_W) - self.kd * v_W
        a_W[:2] *= min(1.0, self.a_xy_max / max(np.linalg.norm(a_W[:2]), 1e-9))  # tilt limit
        f_W = self.m * (a_W + np.array([0.0, 0.0, G_M_S2]))
        b3 = f_W / np.linalg.norm(f_W)
        b2 = np.cross(b3, [1.0, 0.0, 0.0])
        b2 /= np.linalg.norm(b2)
        R_d = np.column_stack([np.cross(b2, b3), b2, b3])
        E = R_d.T @ R_WB - R_WB.T @ R_d
        e_R = 0.5 * np.array([E[2, 1], E[0, 2], E[1, 0]])
        tau_B = -self.kr * e_R - self.kw * w_B - tau_gravity_B
        thrust = f_W @ R_WB[:, 2]
        return np.clip(self.alloc_inv @ np.concatenate([[thrust], tau_B]), 0.0, self.f_max)


def arm_level_reference_rad(R_WB):
    """Joint references that keep the arm level in the world: minus the body's roll and pitch."""
    return np.array([-np.arctan2(R_WB[2, 1], R_WB[2, 2]), np.arcsin(np.clip(R_WB[2, 0], -1.0, 1.0))])


SERVO_KP_N_M_RAD = 20.0    # the anchors' servo PD
SERVO_KD_N_M_S_RAD = 0.6


def servo_pd_torque(q, qd, q_ref, limit_n_m):
    """Servo PD torque [N m] (20 N m/rad, 0.6 N m s/rad), clipped to the stall torque."""
    return np.clip(SERVO_KP_N_M_RAD * (q_ref - q) - SERVO_KD_N_M_S_RAD * qd, -limit_n_m, limit_n_m)


def best_of(run, repeats=REPEATS):
    """Runs `run()` `repeats` times; returns (best wall time [s], last result)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
    return best, out


def report(name, what, steps, wall_s):
    """One line per anchor: name, what was simulated, steps/s, real-time factor."""
    sim_s = steps * DT_S
    print(f"{name:<28s} | {what} | {steps / wall_s:12,.0f} steps/s | {sim_s / wall_s:9.2f}x real time")
