#!/usr/bin/env python3
"""A whole controller written in Python: the PD of examples/own-controller (`plain-pd`), ported line by line.

A PD on the centre of mass (its reference: the pad at the measured surface, then advancing into it
at 0.05 m/s so the force grows until the structure gives way) and a PD on the attitude, with the
quad-X allocation inverted and clipped to the rotors' range. It plugs into the runner at the
`FlightController` level: `position_tick` every 10 ms, `attitude_tick` every 4 ms, measurements
in, rotor thrusts and joint references out.

    python examples/python/pd_controller.py [scenario.toml] [--rust-out DIR]

prints the summary; with `--rust-out DIR` (the folder `cargo run --release -p own-controller -- run
scenario.toml --controller plain-pd --out DIR` wrote) it checks the Rust controller's outcome, log
rows, cart displacement (within 1 mm) and peak tilt (within 0.1 deg). On the 33 kg cart (the
example's scenario) the two differ only in floating-point rounding: the allocation is inverted by
NumPy here, by the controller crate's Gauss-Jordan there, and no rotor reaches a limit, so the
Rust mixer's priorities (roll and pitch first, then thrust, then yaw) never act. Where rotors
saturate (the wall, the doors, the 42 kg cart: the plain PD loses control there in both) this
port clips each rotor instead, and the runs part.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

import uam

G_M_S2 = 9.81


class PlainPd:
    """examples/own-controller's PlainPd."""

    name = "plain-pd-python"
    KP_PER_S2 = 6.0
    KD_PER_S = 4.0
    ATT_KP_PER_S2 = (150.0, 150.0, 40.0)
    ATT_KD_PER_S = (25.0, 25.0, 10.0)
    MAX_TILT_RAD = 0.6
    PUSH_SPEED_M_S = 0.05
    MAX_ADVANCE_M = 1.0

    def __init__(self, nominal: dict, period_s: float):
        self.mass_kg = nominal["mass_kg"]
        self.inertia = [float(x) for x in nominal["inertia_kg_m2"]]
        rotors = nominal["rotors_x_y_yaw_min_max_tau"]
        m = np.array([[1.0] * 4, [r[1] for r in rotors], [-r[0] for r in rotors], [r[2] for r in rotors]])
        self.m_inv = np.linalg.inv(m).tolist()
        self.f_min = [r[3] for r in rotors]
        self.f_max = [r[4] for r in rotors]
        self.period_s = period_s
        self.prev_p_c = None
        self.v_c = [0.0, 0.0, 0.0]
        self.advance_m = 0.0
        self.thrust_n = nominal["hover_thrust_n"]
        self.att_ref = [0.0, 0.0, 0.0]

    def position_tick(self, m):
        p_c = m["p_WC"].tolist()
        p_e = m["p_WE"].tolist()
        e = m["euler_rad"].tolist()
        if self.prev_p_c is not None:
            for i in range(3):
                v = (p_c[i] - self.prev_p_c[i]) / self.period_s
                self.v_c[i] += 0.3 * (v - self.v_c[i])
        self.prev_p_c = p_c
        s = m["surface"]
        if s is not None:
            yaw_s = s["yaw_s_rad"]
            p_s = s["p_WS"].tolist()
            n_in = (math.cos(yaw_s), math.sin(yaw_s))
            to_face = (p_s[0] - p_e[0]) * n_in[0] + (p_s[1] - p_e[1]) * n_in[1]
            if to_face < 0.02:
                self.advance_m = min(self.advance_m + self.PUSH_SPEED_M_S * self.period_s,
                                     self.MAX_ADVANCE_M)
            d = self.advance_m
            pad_ref, yaw_ref = [p_s[0] + d * n_in[0], p_s[1] + d * n_in[1], p_s[2]], yaw_s
        else:
            pad_ref, yaw_ref = p_e, e[2]
        a = [self.KP_PER_S2 * (pad_ref[i] - p_e[i]) - self.KD_PER_S * self.v_c[i] for i in range(3)]
        sy, cy = math.sin(e[2]), math.cos(e[2])
        ax_b, ay_b = cy * a[0] + sy * a[1], -sy * a[0] + cy * a[1]
        lim = self.MAX_TILT_RAD
        pitch = min(max(math.atan(ax_b / G_M_S2), -lim), lim)
        roll = min(max(math.atan(-ay_b / G_M_S2), -lim), lim)
        r, p = e[0], e[1]
        self.thrust_n = self.mass_kg * (G_M_S2 + a[2]) / max(math.cos(r) * math.cos(p), 0.5)
        self.att_ref = [roll, pitch, yaw_ref]
        return {"attitude_ref_rad": self.att_ref, "thrust_n": self.thrust_n,
                "joint_ref_rad": [-r, -p], "p_WE_ref": pad_ref}

    def attitude_tick(self, m):
        e = m["euler_rad"].tolist()
        w = m["omega_B_rad_s"].tolist()
        tau = []
        for i in range(3):
            err = self.att_ref[i] - e[i]
            if i == 2:
                err = (err + math.pi) % (2 * math.pi) - math.pi
            tau.append(self.inertia[i] * (self.ATT_KP_PER_S2[i] * err - self.ATT_KD_PER_S[i] * w[i]))
        wrench = [self.thrust_n, *tau]
        f = [sum(self.m_inv[i][k] * wrench[k] for k in range(4)) for i in range(4)]
        f = [min(max(f[i], self.f_min[i]), self.f_max[i]) for i in range(4)]
        return {"rotor_thrust_n": f, "joint_ref_rad": [-e[0], -e[1]]}


def make(scenario: str) -> PlainPd:
    sim = uam.Sim(scenario)
    return PlainPd(sim.vehicle_nominal(), sim.control_period_s)


def summary_line(r) -> dict:
    log = r.log
    moved = math.hypot(log["structure_x_m"][-1] - log["structure_x_m"][0],
                       log["structure_y_m"][-1] - log["structure_y_m"][0])
    return {"outcome": r["outcome"], "moved_m": moved,
            "peak_tilt_deg": math.degrees(float(np.max(log["tilt_rad"]))), "rows": len(log["t_s"])}


def read_rust_out(folder: str) -> dict:
    """The same figures from a `run` folder of the Rust controller (summary.json and log.csv)."""
    import csv
    import json
    d = Path(folder)
    outcome = json.loads((d / "summary.json").read_text())["outcome"]
    with open(d / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{d / 'log.csv'}: no rows")
    x = [float(r["structure_x_m"]) for r in rows]
    y = [float(r["structure_y_m"]) for r in rows]
    tilt = max(float(r["tilt_rad"]) for r in rows)
    return {"outcome": outcome, "moved_m": math.hypot(x[-1] - x[0], y[-1] - y[0]),
            "peak_tilt_deg": math.degrees(tilt), "rows": len(rows)}


def main() -> int:
    root = Path(__file__).resolve().parents[2]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(root / "scenarios" / "cart-33kg.toml"))
    ap.add_argument("--rust-out", help="the folder the Rust plain-pd's `run` wrote for the same scenario")
    a = ap.parse_args()
    r = uam.run(a.scenario, controller=make(a.scenario))
    s = summary_line(r)
    print(f"{Path(a.scenario).name}: controller {r['controller']}, outcome {s['outcome']}, structure "
          f"moved {s['moved_m']:.3f} m, peak tilt {s['peak_tilt_deg']:.1f} deg, {s['rows']} log rows")
    if a.rust_out:
        rust = read_rust_out(a.rust_out)
        ok = (rust["outcome"] == s["outcome"] and rust["rows"] == s["rows"]
              and abs(rust["moved_m"] - s["moved_m"]) <= 0.001
              and abs(rust["peak_tilt_deg"] - s["peak_tilt_deg"]) <= 0.1)
        print(f"against the Rust plain-pd: {rust} -> {'within tolerance' if ok else 'OUTSIDE tolerance'}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
