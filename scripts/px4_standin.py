#!/usr/bin/env python3
"""A stand-in for PX4 SITL (pymavlink over TCP, PX4's side of the simulator interface) that checks
`uam sitl SCENARIO --px4 tcpin:HOST:PORT` (docs/PX4_SITL.md).

Each check starts `uam sitl`, connects as PX4's `simulator_mavlink` does (TCP client; HEARTBEAT and
SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION first), then answers every HIL_SENSOR with one
HIL_ACTUATOR_CONTROLS (lockstep flag set), as PX4 would:

  rest      disarmed on the floor: 4 ms lockstep steps, accelerometer (0, 0, -g) FRD, gyro zero,
            ISA baro, magnetometer field, GPS 3D fix at 10 Hz at the home; stopped by SIGINT, which
            must still write log.csv and summary.json
  liftoff   full throttle: the vehicle leaves the floor, accelerating upwards
  order     PX4's quad-X order: more thrust on motors 2+3 rolls right (FRD roll rate > 0), on 1+3
            pitches up, on 1+2 (counter-clockwise) yaws right
  servos    outputs 5 and 6 move the arm's joints to the mapped angles; stopped by SIGTERM
  hover     a closed loop here (attitude PD + altitude PD on HIL_STATE_QUATERNION and the gyro,
            PX4's quad-X mixer) takes off and holds 1 m

Usage: MAVLINK20=1 python3 scripts/px4_standin.py --uam target/debug/uam [--port 4561]
Prints one line per check and `N passed, M failed`; exits 1 on any failure.
"""

import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

G = 9.81  # the plant's gravity (uam_model::GRAVITY_M_S2)
STEP_US = 4000
HOME = (47.397742, 8.545594, 488.0)  # the default home (PX4's SITL home)
T_MAX = 20.0  # per rotor [N], robots/s500-2dof.toml
MASS = 2.51  # total [kg]
U_HOVER = MASS * G / (4 * T_MAX)
# The arm puts the whole centre of mass 0.0188 m ahead of the frame's centre: rotors 0.1509 m ahead of
# it and 0.1885 m behind (the airframe's CA_ROTORn_PX). Zero pitch moment needs front/rear thrust in
# the ratio 0.1885 : 0.1509; SHARE scales each PX4 motor's output (1 FR, 2 RL, 3 FL, 4 RR).
X_FRONT, X_REAR = 0.150881, 0.188531
_F, _R = 2 * X_REAR / (X_FRONT + X_REAR), 2 * X_FRONT / (X_FRONT + X_REAR)
SHARE = [_F, _R, _F, _R]


PROCS = []  # every simulator started, ended after each check whatever happened


def isa_pressure_hpa(alt_m):
    return 1013.25 * (1.0 - 0.0065 * alt_m / 288.15) ** 5.25588


class Sim:
    """One `uam sitl` process and the TCP link to it, from PX4's side."""

    def __init__(self, uam, scenario, port, out, duration_s=None, extra=()):
        cmd = [uam, "sitl", scenario, "--px4", f"tcpin:127.0.0.1:{port}", "--out", out]
        if duration_s is not None:
            cmd += ["--duration-s", str(duration_s)]
        cmd += list(extra)
        self.out = out
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        PROCS.append(self.proc)
        line = self.proc.stderr.readline()
        if "waiting for PX4" not in line:
            raise RuntimeError(f"uam sitl did not start: {line!r} {self.proc.stderr.read()}")
        self.conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=1, source_component=1)
        # PX4's simulator module: a heartbeat, then ask for ground truth every 5 ms.
        self.conn.mav.heartbeat_send(2, 12, 0, 0, 0)
        self.conn.mav.command_long_send(0, 0, 511, 0, 115, 5000, 0, 0, 0, 0, 0)
        self.state = None
        self.gps = []
        self.sensors = []
        self.round_trip_s = []

    def step(self, controls, armed=True):
        """Waits for the next HIL_SENSOR (collecting GPS and ground truth), answers with controls.
        Returns the HIL_SENSOR, or None once the simulator closed the link."""
        waited = time.perf_counter()
        while True:
            try:
                m = self.conn.recv_match(blocking=True, timeout=0.2)
            except OSError:  # the simulator closed the link
                return None
            if m is None:
                if self.proc.poll() is not None or time.perf_counter() - waited > 10:
                    return None
                continue
            t = m.get_type()
            if t == "HIL_STATE_QUATERNION":
                self.state = m
            elif t == "HIL_GPS":
                self.gps.append(m)
            elif t == "HIL_SENSOR":
                break
        self.sensors.append(m)
        if hasattr(self, "_sent"):
            self.round_trip_s.append(time.perf_counter() - self._sent)
        c = list(controls) + [0.0] * (16 - len(controls))
        mode = 1 | (128 if armed else 0)
        self.conn.mav.hil_actuator_controls_send(m.time_usec, c, mode, 1)
        self._sent = time.perf_counter()
        return m

    def finish(self, sigint=False, controls=(0.0,) * 16, armed=False, sig=signal.SIGINT):
        """Ends the run: a signal now, or (lockstep) keep answering until the simulator stops."""
        if sigint:
            self.proc.send_signal(sig)
        else:
            while self.step(controls, armed) is not None:
                pass
        out, err = self.proc.communicate(timeout=60)
        self.conn.close()
        self.stdout, self.stderr, self.code = out, err, self.proc.returncode
        return self.code

    def log(self):
        with open(os.path.join(self.out, "log.csv")) as f:
            return list(csv.DictReader(f))


def euler_frd(q):
    """Roll, pitch, yaw of PX4's q = (w, x, y, z), NED/FRD."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs)


def check_rest(args, out):
    sim = Sim(args.uam, args.scenario, args.port, out)
    n = 500  # 2 s
    for _ in range(n):
        if sim.step([0.0] * 16, armed=False) is None:
            raise AssertionError("the simulator closed the link early")
    code = sim.finish(sigint=True)
    s = sim.sensors
    assert code == 0, f"exit code {code}: {sim.stderr}"
    for f in ("log.csv", "summary.json", "sitl.json"):
        assert os.path.exists(os.path.join(out, f)), f"{f} not written on SIGINT"
    dts = {b.time_usec - a.time_usec for a, b in zip(s, s[1:])}
    assert dts == {STEP_US}, f"lockstep steps {sorted(dts)[:5]} us, expected {STEP_US}"
    stats = json.load(open(os.path.join(out, "sitl.json")))
    # Each lockstep step is whole physics steps of the scenario's (default) 2 ms step.
    assert stats["lockstep_flag"] is True, stats
    assert stats["physics_substeps"] * 0.002 == stats["step_s"] == STEP_US * 1e-6, stats
    # After 0.2 s (the gear has settled): specific force (0, 0, -g) FRD within bias + noise, gyro 0.
    late = s[50:]
    acc = [mean(getattr(m, k) for m in late) for k in ("xacc", "yacc", "zacc")]
    gyr = [mean(getattr(m, k) for m in late) for k in ("xgyro", "ygyro", "zgyro")]
    assert abs(acc[0]) < 0.05 and abs(acc[1]) < 0.05 and abs(acc[2] + G) < 0.05, f"accel {acc}"
    assert max(abs(g) for g in gyr) < 0.005, f"gyro {gyr}"
    # Baro: ISA at the home's altitude plus the base height (~0.2 m), bits 9, 11, 12 together.
    baro = [m for m in s if m.fields_updated & (1 << 9)]
    assert all(m.fields_updated & 0b1101000000000 == 0b1101000000000 for m in baro)
    p = mean(m.abs_pressure for m in baro)
    want = isa_pressure_hpa(HOME[2] + 0.2)
    assert abs(p - want) < 0.05, f"pressure {p} hPa, ISA {want}"
    assert abs(mean(m.temperature for m in baro) - (15 - 0.0065 * HOME[2])) < 0.1
    assert abs(mean(m.pressure_alt for m in baro) - HOME[2] - 0.2) < 0.5
    assert 45 <= len(baro) / 2 <= 55, f"baro {len(baro) / 2} Hz"
    # Magnetometer: the home's field (0.481 G, inclination 63.7 deg), about 100 Hz.
    mags = [m for m in s if m.fields_updated & 0b111000000 == 0b111000000]
    b = [mean(getattr(m, k) for m in mags) for k in ("xmag", "ymag", "zmag")]
    norm = math.sqrt(sum(x * x for x in b))
    incl = math.degrees(math.atan2(b[2], math.hypot(b[0], b[1])))
    assert abs(norm - 0.481) < 0.01 and abs(incl - 63.7) < 1.0, f"mag {b}"
    assert 90 <= len(mags) / 2 <= 110, f"mag {len(mags) / 2} Hz"
    # GPS: 3D fix at 10 Hz at the home (the scenario's start is 0, 0 in the plane).
    g = sim.gps
    assert 18 <= len(g) <= 22, f"{len(g)} GPS fixes in 2 s"
    assert all(m.fix_type >= 3 and m.satellites_visible >= 6 for m in g)
    lat, lon = mean(m.lat for m in g) / 1e7, mean(m.lon for m in g) / 1e7
    assert abs(lat - HOME[0]) < 2e-6 and abs(lon - HOME[1]) < 2e-6, f"GPS {lat}, {lon}"
    assert abs(mean(m.alt for m in g) / 1e3 - HOME[2] - 0.2) < 0.1
    assert sim.state is not None, "no HIL_STATE_QUATERNION"
    rt = sorted(sim.round_trip_s)
    return (f"dt {STEP_US} us, accel ({acc[0]:.3f}, {acc[1]:.3f}, {acc[2]:.3f}), p {p:.2f} hPa, "
            f"|B| {norm:.3f} G, {len(g)} fixes; step {stats['compute_mean_us']:.0f} us in uam, "
            f"round trip median {1e6 * rt[len(rt) // 2]:.0f} us")


def airborne_alt(sim):
    return sim.state.alt / 1e3 - HOME[2]


def check_liftoff(args, out):
    sim = Sim(args.uam, args.scenario, args.port, out, duration_s=1.0)
    alts = []
    full = [x / SHARE[0] for x in SHARE]  # front motors at 1.0, rear at 0.80 (no pitch moment)
    while (m := sim.step(full)) is not None:
        if sim.state is not None:
            alts.append(airborne_alt(sim))
        if len(sim.sensors) == 25:
            a0 = -m.zacc  # upwards specific force after 0.1 s of full throttle
    sim.finish()
    rise = alts[-1] - alts[0]
    assert rise > 1.5, f"rose {rise:.2f} m in 1 s at full throttle"
    # Front 40 N + rear 32 N on 2.51 kg: specific force up to 28.7 m/s^2 once the rotors spun up.
    assert a0 > 20.0, f"specific force {a0:.1f} m/s^2 at 0.1 s"
    return f"rose {rise:.2f} m in 1 s, specific force {a0:.1f} m/s^2 at 0.1 s"


def climb_then(sim, delta, n):
    """0.5 s at 1.3x hover thrust to leave the floor, then hover thrust plus `delta` per motor
    for n steps; returns the mean FRD body rates of the last n/2 steps."""
    for _ in range(125):
        sim.step([1.3 * U_HOVER * k for k in SHARE])
    rates = []
    for _ in range(n):
        m = sim.step([U_HOVER * k + d for k, d in zip(SHARE, delta)])
        rates.append((m.xgyro, m.ygyro, m.zgyro))
    sim.finish()
    half = rates[n // 2:]
    return [mean(r[i] for r in half) for i in range(3)]


def check_order(args, out):
    d = 0.03
    res = []
    for name, delta, axis in (
        ("motors 2+3 -> roll right", [-d, d, d, -d], 0),
        ("motors 1+3 -> pitch up", [d, -d, d, -d], 1),
        ("motors 1+2 -> yaw right", [d, d, -d, -d], 2),
    ):
        sim = Sim(args.uam, args.scenario, args.port, out, duration_s=0.9)
        w = climb_then(sim, delta, 75)
        others = [abs(w[i]) for i in range(3) if i != axis]
        assert w[axis] > 0.05 and max(others) < 0.5 * w[axis], f"{name}: FRD rates {w}"
        res.append(f"{name.split(' -> ')[1]} {w[axis]:.2f} rad/s")
    return ", ".join(res)


def check_servos(args, out):
    sim = Sim(args.uam, args.scenario, args.port, out)
    c = [0.0] * 16
    c[4], c[5] = 0.5, -0.3  # joint 1 +45 deg, joint 2 -27 deg (range +-90 deg)
    for _ in range(375):
        if sim.step(c, armed=False) is None:
            raise AssertionError("the simulator closed the link early")
    code = sim.finish(sigint=True, sig=signal.SIGTERM)
    assert code == 0 and os.path.exists(os.path.join(out, "summary.json")), f"SIGTERM: {code}"
    last = sim.log()[-1]
    th1, th2 = math.degrees(float(last["theta1_rad"])), math.degrees(float(last["theta2_rad"]))
    assert abs(th1 - 45.0) < 2.0 and abs(th2 + 27.0) < 2.0, f"joints {th1:.1f}, {th2:.1f} deg"
    return f"joint 1 {th1:.1f} deg (45), joint 2 {th2:.1f} deg (-27)"


def check_hover(args, out):
    sim = Sim(args.uam, args.scenario, args.port, out, duration_s=8.0)
    z_ref, z0 = 1.0, None
    ctl = [U_HOVER * k for k in SHARE]
    zs, tilts = [], []
    yaw0 = None
    while (m := sim.step(ctl)) is not None:
        st = sim.state
        if st is None:
            ctl = [0.0] * 4
            continue
        roll, pitch, yaw = euler_frd(st.attitude_quaternion)
        yaw0 = yaw if yaw0 is None else yaw0
        alt = st.alt / 1e3 - HOME[2]
        z0 = alt if z0 is None else z0
        z, vz = alt - z0, -st.vz / 100.0
        p, q, r = m.xgyro, m.ygyro, m.zgyro
        # PD loops (natural frequencies about 10, 10, 3 and 2 rad/s), outputs in motor units.
        tr = 0.22 * (0.0 - roll) - 0.031 * p
        tp = 0.22 * (0.0 - pitch) - 0.031 * q
        ty = 0.35 * (yaw0 - yaw) - 0.16 * r
        az = 4.0 * (z_ref - z) - 3.2 * vz
        u = (MASS * (G + az) / (4 * T_MAX)) / max(0.5, math.cos(roll) * math.cos(pitch))
        # PX4 quad-X: roll +: left motors (2, 3); pitch +: front (1, 3); yaw +: ccw (1, 2).
        f, r_ = u * SHARE[0], u * SHARE[1]
        ctl = [f - tr + tp + ty, r_ + tr - tp + ty, f + tr + tp - ty, r_ - tr - tp - ty]
        ctl = [min(1.0, max(0.0, x)) for x in ctl]
        t = (len(sim.sensors) - 1) * STEP_US * 1e-6
        if t > 6.0:
            zs.append(z)
            tilts.append(math.degrees(math.hypot(roll, pitch)))
    sim.finish()
    zm = mean(zs)
    sd = math.sqrt(mean((x - zm) ** 2 for x in zs))
    assert abs(zm - z_ref) < 0.05 and sd < 0.02 and max(tilts) < 2.0, \
        f"hover: z {zm:.3f} m (sd {sd:.3f}), tilt max {max(tilts):.2f} deg"
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert summary["outcome"] == "completed", summary["outcome"]
    return f"z {zm:.3f} m (ref 1.0, sd {1000 * sd:.1f} mm) over 6-8 s, tilt max {max(tilts):.2f} deg"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--uam", default="target/debug/uam")
    ap.add_argument("--scenario", default="scenarios/cart-42kg.toml")
    ap.add_argument("--port", type=int, default=4561)
    ap.add_argument("--only", default=None)
    args = ap.parse_args()
    checks = [check_rest, check_liftoff, check_order, check_servos, check_hover]
    passed = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for c in checks:
            name = c.__name__.removeprefix("check_")
            if args.only and name != args.only:
                continue
            t0 = time.perf_counter()
            try:
                msg = c(args, os.path.join(tmp, name))
                passed += 1
                print(f"ok   {name}: {msg} ({time.perf_counter() - t0:.1f} s)", flush=True)
            except Exception as e:  # noqa: BLE001 (report every failure)
                failed += 1
                print(f"FAIL {name}: {type(e).__name__}: {e}", flush=True)
            for p in PROCS:
                if p.poll() is None:
                    p.kill()
                    p.wait()
            PROCS.clear()
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
