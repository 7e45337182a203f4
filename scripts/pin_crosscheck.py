#!/usr/bin/env python3
"""Cross-check `uam dynamics` against Pinocchio (PyPI `pin`).

For each robot (the default robot TOML and a bare 3-joint URDF with skewed axes, rotated joint
origins, rotated inertial frames (rpy on <inertial><origin>) and off-axis centres of mass) and N
random states, compares the mass matrix M, the bias h = C v + g and the gravity vector g
printed by `uam dynamics` with Pinocchio's crba / rnea(q, v, 0) / computeGeneralizedGravity on a
free-flyer model. Pinocchio's model of a robot TOML is built here from the TOML itself (an independent
reading of the file format); a URDF is loaded by Pinocchio's own parser. A bare URDF declares no
armature: Pinocchio reads 0, and so must uam (its JSON `armature_kg_m2` is checked to be the
armature Pinocchio's model has, per joint).

Usage: python scripts/pin_crosscheck.py --uam target/release/uam [--states 100] [--tol 1e-12]
Prints the maximum relative error (||x_uam - x_pin|| / ||x_pin||, Frobenius for M) per robot and
exits non-zero on any mismatch above the tolerance.
"""

import argparse
import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = [
    os.path.join(HERE, "..", "robots", "s500-2dof.toml"),
    os.path.join(HERE, "..", "robots", "test-3dof-skewed.urdf"),
]


def inertia3(d):
    xy, xz, yz = d.get("xy", 0.0), d.get("xz", 0.0), d.get("yz", 0.0)
    return np.array([[d["xx"], xy, xz], [xy, d["yy"], yz], [xz, yz, d["zz"]]])


def set_armature(model, servos):
    for k in range(model.nv - 6):
        model.armature[6 + k] = servos[k].get("armature_kg_m2", 0.0)
    return model


def model_from_file(path):
    if path.endswith(".urdf"):
        # A bare URDF: Pinocchio's own reading, armature as it leaves it (0).
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        if np.any(model.armature != 0.0):
            raise SystemExit(f"Pinocchio read a non-zero armature from {path}: {model.armature}")
        return model
    with open(path, "rb") as f:
        d = tomllib.load(f)
    if "urdf" in d:
        model = pin.buildModelFromUrdf(os.path.join(os.path.dirname(path), d["urdf"]), pin.JointModelFreeFlyer())
        return set_armature(model, d.get("servos"))
    model = pin.Model()
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    b = d["base"]
    model.appendBodyToJoint(parent, pin.Inertia(b["mass_kg"], np.zeros(3), inertia3(b["inertia_kg_m2"])), pin.SE3.Identity())
    for j in d.get("joints", []):
        rot = pin.rpy.rpyToMatrix(*j.get("origin_rpy_rad", [0.0, 0.0, 0.0]))
        placement = pin.SE3(rot, np.array(j["origin_xyz_m"], dtype=float))
        axis = np.array(j["axis"], dtype=float)
        axis /= np.linalg.norm(axis)
        jid = model.addJoint(parent, pin.JointModelRevoluteUnaligned(axis), placement, j["name"])
        ln = j["link"]
        model.appendBodyToJoint(jid, pin.Inertia(ln["mass_kg"], np.array(ln["com_m"], dtype=float), inertia3(ln["inertia_kg_m2"])), pin.SE3.Identity())
        parent = jid
    # Servo armature (reflected rotor inertia) on the joint diagonal of M, as uam reads it.
    return set_armature(model, d.get("servos"))


def uam_dynamics(uam, robot, q, v):
    fmt = lambda x: ",".join(repr(float(t)) for t in x)
    out = subprocess.run([uam, "dynamics", robot, "--q", fmt(q), "--v", fmt(v)], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"uam dynamics failed ({out.returncode}): {out.stderr.strip()}")
    d = json.loads(out.stdout)
    return np.array(d["mass_matrix"]), np.array(d["bias"]), np.array(d["gravity"]), np.array(d["armature_kg_m2"])


def pin_configuration(model, q):
    """Maps uam's q (one angle per revolute joint) to Pinocchio's (cos, sin) for continuous joints."""
    out = list(q[:7])
    k = 7
    for j in model.joints[2:]:
        if j.nq == 2:
            out += [np.cos(q[k]), np.sin(q[k])]
        else:
            out.append(q[k])
        k += 1
    return np.array(out)


def rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--uam", required=True, help="path to the uam binary")
    ap.add_argument("--states", type=int, default=100, help="random states per robot (default 100)")
    ap.add_argument("--tol", type=float, default=1e-12, help="relative tolerance (default 1e-12)")
    ap.add_argument("--seed", type=int, default=20210101)
    ap.add_argument("robots", nargs="*", help="robot files (default: the shipped default and test robots)")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    failed = False
    for robot in args.robots or ROBOTS:
        model = model_from_file(robot)
        data = model.createData()
        if abs(model.gravity.linear[2] + 9.81) > 0 or np.linalg.norm(model.gravity.linear[:2]) > 0:
            raise SystemExit(f"unexpected Pinocchio gravity {model.gravity.linear}")
        n = model.nv - 6
        worst = {"mass_matrix": 0.0, "bias": 0.0, "gravity": 0.0}
        for _ in range(args.states):
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            q = np.concatenate([rng.uniform(-2, 2, 3), quat, rng.uniform(-np.pi, np.pi, n)])
            v = rng.normal(scale=2.0, size=model.nv)
            M, h, g, arm = uam_dynamics(args.uam, robot, q, v)
            if not np.array_equal(arm, model.armature[6:]):
                print(f"{os.path.basename(robot)}: uam armature {arm} != Pinocchio's {model.armature[6:]}")
                failed = True
            q = pin_configuration(model, q)
            Mp = pin.crba(model, data, q)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            hp = pin.rnea(model, data, q, v, np.zeros(model.nv))
            gp = pin.computeGeneralizedGravity(model, data, q)
            for k, e in (("mass_matrix", rel(M, Mp)), ("bias", rel(h, hp)), ("gravity", rel(g, gp))):
                worst[k] = max(worst[k], e)
        ok = all(e <= args.tol for e in worst.values())
        failed |= not ok
        print(f"{os.path.basename(robot)}: nv={model.nv}, {args.states} states, max relative error: "
              + ", ".join(f"{k} {e:.2e}" for k, e in worst.items()) + ("  OK" if ok else f"  FAIL (tol {args.tol:g})"))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
