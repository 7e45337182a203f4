#!/usr/bin/env python3
"""numpy RK4 anchor: the cart-33kg scenario written the way a Python simulator would be.

Plant (one classic RK4 step of 1 ms over the whole state): the floating base + 2-DoF arm of
robots/s500-2dof.toml with a compact numpy CRBA (mass matrix) and RNEA (bias C v + g) in body
frames, Pinocchio's free-flyer convention (q = [p_WB, quaternion x y z w, q1, q2], v = [v_B, w_B,
qd1, qd2]); rotor thrusts with their first-order lag; servo PD torques (reference from the
controller, clipped at the stall torque); a penalty contact of the pad on the cart face
(docs/MODEL.md: F_n = max(0, k d + c d_dot), k = 5 kN/m, c = 100 N s/m, regularized Coulomb mu = 0.5);
the cart as a 1-D 33 kg mass with stick-slip Coulomb floor friction (break-away 0.038 M g, sliding
0.028 M g + 2 N s/m). Controller: the Python PD hover/push of common.py at 100 Hz.

Before timing, checks the mass matrix (and bias) at 3 states against `uam dynamics` to 1e-9.
Usage: numpy_rk4.py [--uam PATH]   (default: $CARGO_TARGET_DIR/release/uam, else target/release/uam)
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

import common as c

K_N_PER_M, C_N_S_PER_M, MU_PAD, V_EPS_M_S = 5000.0, 100.0, 0.5, 0.01
CART_KG, CART_X0_M, CART_HALF_LENGTH_M = 33.0, 1.0, 0.4
FACE_HALF_WIDTH_M, FACE_Z_M = 0.3, (0.5, 1.3)
F_STATIC_N, F_SLIDE_N, B_CART = 0.038 * CART_KG * c.G_M_S2, 0.028 * CART_KG * c.G_M_S2, 2.0
V_STICK_M_S, TAU_STICK_S = 1.0e-3, 0.02
P0_W = np.array([0.0, 0.0, 1.0])


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation(axis, angle):
    """Rodrigues: rotation by `angle` about the unit `axis`."""
    K = skew(axis)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def quat_to_R(qx, qy, qz, qw):
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])


def spatial_inertia(m, com, I_c):
    """6x6 inertia in (linear, angular) order about the body origin."""
    C = skew(com)
    return np.block([[m * np.eye(3), -m * C], [m * C, I_c - m * C @ C]])


def motion_transform(R, p):
    """Parent-to-child motion transform for a child frame at (R, p) in the parent."""
    Rt = R.T
    return np.block([[Rt, -Rt @ skew(p)], [np.zeros((3, 3)), Rt]])


def crm(v):
    """Motion cross product v x (.) for v = (linear, angular)."""
    return np.block([[skew(v[3:]), skew(v[:3])], [np.zeros((3, 3)), skew(v[3:])]])


class Arm:
    """Floating base + a serial chain of revolute joints (each link's parent is the previous one)."""

    def __init__(self, robot):
        d = lambda t: np.diag([t["xx"], t["yy"], t["zz"]])
        b = robot["base"]
        self.I = [spatial_inertia(b["mass_kg"], np.zeros(3), d(b["inertia_kg_m2"]))]
        self.origin, self.axis, self.mass, self.com = [], [], [], []
        for j in robot["joints"]:
            ln = j["link"]
            self.I.append(spatial_inertia(ln["mass_kg"], np.array(ln["com_m"]), d(ln["inertia_kg_m2"])))
            self.origin.append(np.array(j["origin_xyz_m"], dtype=float))
            a = np.array(j["axis"], dtype=float)
            self.axis.append(a / np.linalg.norm(a))
            self.mass.append(ln["mass_kg"])
            self.com.append(np.array(ln["com_m"], dtype=float))
        self.n = len(self.axis)
        self.armature = np.array([s["armature_kg_m2"] for s in robot["servos"]][: self.n])
        self.S = [np.concatenate([np.zeros(3), a]) for a in self.axis]
        ee = robot["end_effector"]
        self.ee_link, self.ee_offset = ee["link"], np.array(ee["offset_m"], dtype=float)

    def kinematics(self, qj):
        """Joint frames in B: rotations R_Bi, origins p_Bi, and the link motion transforms X_i."""
        R_B, p_B, X = [np.eye(3)], [np.zeros(3)], [None]
        for i in range(self.n):
            R = rotation(self.axis[i], qj[i])
            X.append(motion_transform(R, self.origin[i]))
            p_B.append(p_B[-1] + R_B[-1] @ self.origin[i])
            R_B.append(R_B[-1] @ R)
        return R_B, p_B, X

    def mass_matrix(self, X):
        """CRBA: M (6 + n square) from the link transforms."""
        n = self.n
        Ic = [I.copy() for I in self.I]
        for i in range(n, 0, -1):
            Ic[i - 1] += X[i].T @ Ic[i] @ X[i]
        M = np.zeros((6 + n, 6 + n))
        M[:6, :6] = Ic[0]
        for i in range(1, n + 1):
            F = Ic[i] @ self.S[i - 1]
            M[5 + i, 5 + i] = self.S[i - 1] @ F + self.armature[i - 1]
            j = i
            while j > 1:
                F = X[j].T @ F
                j -= 1
                M[5 + j, 5 + i] = M[5 + i, 5 + j] = self.S[j - 1] @ F
            F = X[1].T @ F
            M[:6, 5 + i] = M[5 + i, :6] = F
        return M

    def bias(self, X, R_WB, v):
        """RNEA with zero acceleration: h = C v + g (gravity as a base acceleration of +g)."""
        n = self.n
        vel = [v[:6]]
        acc = [np.concatenate([R_WB.T @ np.array([0.0, 0.0, c.G_M_S2]), np.zeros(3)])]
        for i in range(1, n + 1):
            vj = self.S[i - 1] * v[5 + i]
            vel.append(X[i] @ vel[i - 1] + vj)
            acc.append(X[i] @ acc[i - 1] + crm(vel[i]) @ vj)
        f = [self.I[i] @ acc[i] - crm(vel[i]).T @ (self.I[i] @ vel[i]) for i in range(n + 1)]
        h = np.zeros(6 + n)
        for i in range(n, 0, -1):
            h[5 + i] = self.S[i - 1] @ f[i]
            f[i - 1] += X[i].T @ f[i]
        h[:6] = f[0]
        return h


def uam_binary():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(c.ROOT, "target"))
    return os.path.join(target, "release", "uam")


def cross_check(arm, uam, tol=1e-9):
    """M and h of this script against `uam dynamics` at 3 seeded random states."""
    rng = np.random.default_rng(3)
    worst_M = worst_h = 0.0
    for _ in range(3):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-np.pi, np.pi, arm.n)])
        v = rng.normal(size=6 + arm.n)
        fmt = lambda x: ",".join(repr(float(t)) for t in x)
        out = subprocess.run([uam, "dynamics", c.ROBOT, "--q", fmt(q), "--v", fmt(v)], capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"`{uam} dynamics` failed ({out.returncode}): {out.stderr.strip()}")
        d = json.loads(out.stdout)
        _, _, X = arm.kinematics(q[7:])
        worst_M = max(worst_M, np.abs(arm.mass_matrix(X) - np.array(d["mass_matrix"])).max())
        worst_h = max(worst_h, np.abs(arm.bias(X, quat_to_R(*q[3:7]), v) - np.array(d["bias"])).max())
    ok = worst_M <= tol and worst_h <= tol
    print(f"# cross-check vs `uam dynamics` at 3 states: max |M - M_uam| = {worst_M:.1e}, "
          f"max |h - h_uam| = {worst_h:.1e} (tol {tol:g}) {'OK' if ok else 'FAIL'}")
    return ok


class Plant:
    """State x = [q (9), v (8), rotor thrusts (4), cart x, cart v]; inputs held over a step."""

    def __init__(self, robot):
        self.arm = Arm(robot)
        self.alloc = c.allocation_matrix(robot)
        self.tau_rotor = np.array([r["time_constant_s"] for r in robot["rotors"]])
        self.servo_limit = np.array([s["torque_limit_n_m"] for s in robot["servos"]])
        self.pad_r = robot["end_effector"]["pad_radius_m"]
        self.f_cmd, self.q_ref = np.zeros(4), np.zeros(2)
        self.contact_force_n = 0.0

    def pad(self, x, R_WB, R_B, p_B):
        """Pad centre in B and its velocity in W."""
        a, k = self.arm, self.arm.ee_link
        pad_B = p_B[k] + R_B[k] @ a.ee_offset
        v = x[9:17]
        vel_B = v[:3] + np.cross(v[3:6], pad_B)
        for i in range(k):
            vel_B += np.cross(R_B[i + 1] @ a.axis[i], pad_B - p_B[i + 1]) * v[6 + i]
        return pad_B, R_WB @ vel_B

    def derivative(self, x):
        a = self.arm
        q, v, f, xc, vc = x[:9], x[9:17], x[17:21], x[21], x[22]
        quat = q[3:7]
        R_WB = quat_to_R(*quat)
        R_B, p_B, X = a.kinematics(q[7:])
        tau = np.zeros(8)
        tau[2] = f.sum()
        tau[3:6] = self.alloc[1:] @ f
        tau[6:] = c.servo_pd_torque(q[7:], v[6:], self.q_ref, self.servo_limit)
        # Pad on the cart face (normal -x_W at x = xc - half length).
        pad_B, pad_v_W = self.pad(x, R_WB, R_B, p_B)
        pad_W = q[:3] + R_WB @ pad_B
        depth = pad_W[0] + self.pad_r - (xc - CART_HALF_LENGTH_M)
        f_n = 0.0
        if depth > 0 and abs(pad_W[1]) <= FACE_HALF_WIDTH_M and FACE_Z_M[0] <= pad_W[2] <= FACE_Z_M[1]:
            f_n = max(0.0, K_N_PER_M * depth + C_N_S_PER_M * (pad_v_W[0] - vc))
        if f_n > 0:
            v_t = np.array([0.0, pad_v_W[1], pad_v_W[2]])
            F_W = np.array([-f_n, 0.0, 0.0]) - MU_PAD * f_n * v_t / np.sqrt(v_t @ v_t + V_EPS_M_S**2)
            F_B = R_WB.T @ F_W
            tau[:3] += F_B
            tau[3:6] += np.cross(pad_B, F_B)
            for i in range(a.ee_link):
                tau[6 + i] += (R_B[i + 1] @ a.axis[i]) @ np.cross(pad_B - p_B[i + 1], F_B)
        self.contact_force_n = f_n
        vdot = np.linalg.solve(a.mass_matrix(X), tau - a.bias(X, R_WB, v))
        # Cart: stick-slip (Karnopp) floor friction.
        if abs(vc) < V_STICK_M_S and f_n <= F_STATIC_N:
            ac = -vc / TAU_STICK_S
        else:
            direction = np.sign(vc) if abs(vc) >= V_STICK_M_S else 1.0
            ac = (f_n - F_SLIDE_N * direction - B_CART * vc) / CART_KG
        w = v[3:6]
        qdot = np.concatenate([
            R_WB @ v[:3],
            0.5 * (quat[3] * w + np.cross(quat[:3], w)), [-0.5 * quat[:3] @ w],
            v[6:]])
        return np.concatenate([qdot, vdot, (self.f_cmd - f) / self.tau_rotor, [vc, ac]])

    def rk4(self, x, h):
        k1 = self.derivative(x)
        k2 = self.derivative(x + 0.5 * h * k1)
        k3 = self.derivative(x + 0.5 * h * k2)
        k4 = self.derivative(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[3:7] /= np.linalg.norm(x[3:7])
        return x


def run(robot):
    plant = Plant(robot)
    ctl = c.HoverPushPD(robot, P0_W)
    x = np.zeros(23)
    x[:3], x[6], x[21] = P0_W, 1.0, CART_X0_M
    # Rotors start at the hover thrusts that also balance the arm's gravity moment.
    R_B, p_B, _ = plant.arm.kinematics(np.zeros(2))
    tau_g = sum(np.cross(p_B[i + 1] + R_B[i + 1] @ plant.arm.com[i], [0, 0, -plant.arm.mass[i] * c.G_M_S2])
                for i in range(plant.arm.n))
    x[17:21] = np.linalg.solve(plant.alloc, np.concatenate([[c.total_mass_kg(robot) * c.G_M_S2], -tau_g]))
    plant.f_cmd = x[17:21].copy()
    steps, touching, max_fn = round(c.DURATION_S / c.DT_S), 0, 0.0
    for k in range(steps):
        if k % c.CONTROL_EVERY == 0:
            R_WB = quat_to_R(*x[3:7])
            R_B, p_B, _ = plant.arm.kinematics(x[7:9])
            g_B = R_WB.T @ np.array([0.0, 0.0, -c.G_M_S2])
            tau_g_B = sum(np.cross(p_B[i + 1] + R_B[i + 1] @ plant.arm.com[i], plant.arm.mass[i] * g_B)
                          for i in range(plant.arm.n))
            plant.f_cmd = ctl.update(k * c.DT_S, x[:3], R_WB @ x[9:12], R_WB, x[12:15], tau_g_B)
            plant.q_ref = c.arm_level_reference_rad(R_WB)
        x = plant.rk4(x, c.DT_S)
        touching += plant.contact_force_n > 0
        max_fn = max(max_fn, plant.contact_force_n)
    return steps, x, touching / steps, max_fn


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--uam", default=uam_binary(), help="the uam binary for the cross-check")
    args = ap.parse_args()
    robot = c.load_robot()
    if not cross_check(Arm(robot), args.uam):
        sys.exit(1)
    wall, (steps, x, touching, max_fn) = c.best_of(lambda: run(robot))
    c.report("numpy RK4 + Python PD", "quad+arm (CRBA/RNEA) + penalty pad + 1-D 33kg cart, PD 100 Hz", steps, wall)
    print(f"#   end state: base {np.round(x[:3], 3).tolist()} m, cart moved {x[21] - CART_X0_M:.3f} m, "
          f"pad on the cart {touching:.0%} of the run, max pad normal force {max_fn:.1f} N")


if __name__ == "__main__":
    main()
