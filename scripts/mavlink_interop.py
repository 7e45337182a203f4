#!/usr/bin/env python3
"""pymavlink (an independent MAVLink implementation) drives `uam sitl`.

usage: mavlink_interop.py flight PORT          discover, refused offboard, params, unsupported
                                               commands (known and unknown ids, COMMAND_LONG and
                                               COMMAND_INT), malformed input, offboard position /
                                               velocity (also through NaN fields) / attitude,
                                               offboard loss -> hold -> land, auto-disarm (UDP)
       mavlink_interop.py signing PORT KEYHEX  good key answered; wrong and missing key ignored
       mavlink_interop.py tcp PORT             the same link checks over TCP (sitl on tcpin:):
                                               discover, stream rates, params, commands, unknown
                                               ids, offboard refused
Needs MAVLINK20=1 in the environment (pymavlink otherwise speaks MAVLink 1 and drops signing).
"""
import math
import os
import socket
import sys
import time

assert os.environ.get("MAVLINK20") == "1", "set MAVLINK20=1"
from pymavlink import mavutil  # noqa: E402

m2 = mavutil.mavlink
OFFBOARD, HOLD, LAND = 6 << 16, (4 << 16) | (3 << 24), (4 << 16) | (6 << 24)
failures = []
passed = 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
        print(f"ok   {what}")
    else:
        failures.append(what)
        print(f"FAIL {what}")


def connect(port, key=None, scheme="udpout"):
    c = mavutil.mavlink_connection(f"{scheme}:127.0.0.1:{port}", source_system=245, source_component=190)
    if key is not None:
        c.setup_signing(key, sign_outgoing=True)
    return c


def heartbeat(c):
    c.mav.heartbeat_send(m2.MAV_TYPE_GCS, m2.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def wait(c, typ, timeout, cond=lambda m: True):
    end = time.time() + timeout
    last_hb = 0
    while time.time() < end:
        if time.time() - last_hb > 0.5:
            heartbeat(c)
            last_hb = time.time()
        m = c.recv_match(type=typ, blocking=True, timeout=0.05)
        if m is not None and cond(m):
            return m
    return None


def command(c, cmd, *p, timeout=2.0):
    p = list(p) + [0.0] * (7 - len(p))
    c.mav.command_long_send(1, 1, cmd, 0, *p)
    a = wait(c, "COMMAND_ACK", timeout, lambda m: m.command == cmd)
    return None if a is None else a.result


def stream(c, seconds, send):
    end = time.time() + seconds
    while time.time() < end:
        send()
        heartbeat(c)
        time.sleep(0.02)
        while c.recv_match(blocking=False) is not None:
            pass


def pos_sp(c, x, y, z, yaw=math.pi / 2):
    c.mav.set_position_target_local_ned_send(0, 1, 1, m2.MAV_FRAME_LOCAL_NED, 0b0000101111111000, x, y, z,
                                             0, 0, 0, 0, 0, 0, yaw, 0)


def vel_sp(c, vx, vy, vz):
    c.mav.set_position_target_local_ned_send(0, 1, 1, m2.MAV_FRAME_LOCAL_NED, 0b0000111111000111, 0, 0, 0,
                                             vx, vy, vz, 0, 0, 0, 0, 0)


def att_sp(c, roll, pitch, yaw, thrust):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    q = [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
         cr * cp * sy - sr * sp * cy]
    c.mav.set_attitude_target_send(0, 1, 1, 0b00000111, q, 0, 0, 0, thrust)


def nan_vel_sp(c, vx, vy, z):
    # Nothing masked but the acceleration: NaN position x, y and NaN vz leave a velocity in x, y and
    # a position in z (PX4 ignores NaN fields one by one).
    nan = float("nan")
    c.mav.set_position_target_local_ned_send(0, 1, 1, m2.MAV_FRAME_LOCAL_NED, 0b0000000111000000, nan, nan, z,
                                             vx, vy, nan, 0, 0, 0, nan, 0)


# Command ids that are not in the common dialect (PX4 answers them MAV_RESULT_UNSUPPORTED).
UNKNOWN_LONG, UNKNOWN_INT = 31999, 31998


def unknown_commands(c):
    r = command(c, UNKNOWN_LONG, 1)
    check(r == m2.MAV_RESULT_UNSUPPORTED, f"COMMAND_LONG with an unknown id ({UNKNOWN_LONG}) acked UNSUPPORTED ({r})")
    c.mav.command_int_send(1, 1, m2.MAV_FRAME_GLOBAL, UNKNOWN_INT, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    a = wait(c, "COMMAND_ACK", 2, lambda m: m.command == UNKNOWN_INT)
    check(a is not None and a.result == m2.MAV_RESULT_UNSUPPORTED,
          f"COMMAND_INT with an unknown id ({UNKNOWN_INT}) acked UNSUPPORTED ({a and a.result})")
    c.mav.command_int_send(1, 1, m2.MAV_FRAME_GLOBAL, m2.MAV_CMD_DO_SET_SERVO, 0, 0, 1, 1500, 0, 0, 0, 0, 0)
    a = wait(c, "COMMAND_ACK", 2, lambda m: m.command == m2.MAV_CMD_DO_SET_SERVO)
    check(a is not None and a.result == m2.MAV_RESULT_UNSUPPORTED,
          f"COMMAND_INT with a known unsupported id acked UNSUPPORTED ({a and a.result})")


def local(c):
    return wait(c, "LOCAL_POSITION_NED", 1.0)


def flight(port):
    c = connect(port)
    hb = wait(c, "HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1)
    check(hb is not None and hb.autopilot == m2.MAV_AUTOPILOT_PX4 and hb.type == m2.MAV_TYPE_QUADROTOR,
          "discover: HEARTBEAT from a PX4 quadrotor")
    check(hb is not None and not (hb.base_mode & m2.MAV_MODE_FLAG_SAFETY_ARMED), "starts disarmed")
    es = wait(c, "EXTENDED_SYS_STATE", 3)
    check(es is not None and es.landed_state == m2.MAV_LANDED_STATE_ON_GROUND, "starts on the ground")
    # Rates.
    t0, n = time.time(), {"ATTITUDE": 0, "ATTITUDE_QUATERNION": 0, "LOCAL_POSITION_NED": 0, "ODOMETRY": 0}
    while time.time() - t0 < 2.0:
        m = c.recv_match(blocking=True, timeout=0.05)
        if m is not None and m.get_type() in n and m.get_srcComponent() == 1:
            n[m.get_type()] += 1
    rates = {k: v / 2.0 for k, v in n.items()}
    check(rates["ATTITUDE"] >= 45 and rates["ATTITUDE_QUATERNION"] >= 45, f"attitude streams >= 50 Hz: {rates}")
    check(rates["LOCAL_POSITION_NED"] >= 30 and rates["ODOMETRY"] >= 30, "position streams >= 30 Hz")
    # Offboard refused without setpoints.
    r = command(c, m2.MAV_CMD_DO_SET_MODE, 129, 6, 0)
    check(r is not None and r != m2.MAV_RESULT_ACCEPTED, f"offboard refused without setpoints (result {r})")
    # Params.
    c.mav.param_request_read_send(1, 1, b"MPC_THR_HOVER", -1)
    p = wait(c, "PARAM_VALUE", 2, lambda m: m.param_id == "MPC_THR_HOVER")
    check(p is not None and 0.1 < p.param_value < 0.8, f"PARAM MPC_THR_HOVER = {p and p.param_value}")
    c.mav.param_set_send(1, 1, b"COM_OF_LOSS_T", -5.0, m2.MAV_PARAM_TYPE_REAL32)
    p = wait(c, "PARAM_VALUE", 2, lambda m: m.param_id == "COM_OF_LOSS_T")
    check(p is not None and abs(p.param_value - 1.0) < 1e-6, "out-of-range PARAM_SET refused (value kept)")
    c.mav.param_request_list_send(1, 1)
    p = wait(c, "PARAM_VALUE", 2)
    check(p is not None and p.param_count >= 5, "PARAM_REQUEST_LIST answered")
    # Unsupported command, request message, interval.
    r = command(c, m2.MAV_CMD_DO_SET_SERVO, 1, 1500)
    check(r == m2.MAV_RESULT_UNSUPPORTED, f"unsupported command acked UNSUPPORTED ({r})")
    unknown_commands(c)
    r = command(c, m2.MAV_CMD_REQUEST_MESSAGE, m2.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    av = wait(c, "AUTOPILOT_VERSION", 2)
    check(r == m2.MAV_RESULT_ACCEPTED and av is not None, "AUTOPILOT_VERSION on request")
    # Malformed input: garbage, a truncated frame, a non-finite setpoint; the vehicle stays up.
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.sendto(os.urandom(300), ("127.0.0.1", port))
    s.sendto(b"\xfd\x20\x00\x00\x01", ("127.0.0.1", port))
    pos_sp(c, float("nan"), 0, -1)
    check(wait(c, "HEARTBEAT", 3) is not None, "still alive after garbage, truncation and a NaN setpoint")
    # Offboard with position setpoints: stream first, then switch, arm, climb.
    lp = local(c)
    x0, y0 = lp.x, lp.y
    stream(c, 1.0, lambda: pos_sp(c, x0, y0, -1.2))
    c.mav.command_long_send(1, 1, m2.MAV_CMD_DO_SET_MODE, 0, 129, 6, 0, 0, 0, 0, 0)
    stream(c, 0.3, lambda: pos_sp(c, x0, y0, -1.2))
    hb = wait(c, "HEARTBEAT", 2)
    check(hb is not None and hb.custom_mode == OFFBOARD, "offboard accepted after streaming setpoints")
    c.mav.command_long_send(1, 1, m2.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    stream(c, 6.0, lambda: pos_sp(c, x0, y0, -1.2))
    lp = local(c)
    check(lp is not None and abs(lp.z + 1.2) < 0.15, f"position setpoint: climbed to z = {lp and lp.z:.2f} (want -1.2)")
    stream(c, 2.0, lambda: vel_sp(c, 0.4, 0.0, 0.0))
    lp = local(c)
    check(lp is not None and abs(lp.vx - 0.4) < 0.15, f"velocity setpoint: vx = {lp and lp.vx:.2f} (want 0.4)")
    stream(c, 2.0, lambda: nan_vel_sp(c, 0.0, 0.3, -1.2))
    lp = local(c)
    check(lp is not None and abs(lp.vy - 0.3) < 0.15 and abs(lp.vx) < 0.15 and abs(lp.z + 1.2) < 0.2,
          f"NaN position x, y with a velocity: vy = {lp and lp.vy:.2f} (want 0.3), z = {lp and lp.z:.2f}")
    stream(c, 2.0, lambda: pos_sp(c, x0, y0, -1.2))
    hover = 0.33
    c.mav.param_request_read_send(1, 1, b"MPC_THR_HOVER", -1)
    p = wait(c, "PARAM_VALUE", 2, lambda m: m.param_id == "MPC_THR_HOVER")
    if p is not None:
        hover = p.param_value
    stream(c, 0.6, lambda: att_sp(c, 0.1, 0.0, math.pi / 2, hover / math.cos(0.1)))
    at = wait(c, "ATTITUDE", 1)
    check(at is not None and abs(at.roll - 0.1) < 0.04, f"attitude setpoint: roll = {at and at.roll:.3f} (want 0.1)")
    stream(c, 3.0, lambda: pos_sp(c, x0, y0, -1.2))
    # Offboard loss: stop streaming -> hold after COM_OF_LOSS_T, land after UAM_OBL_HOLD_T.
    hb = wait(c, "HEARTBEAT", 3, lambda m: m.custom_mode == HOLD)
    check(hb is not None, "offboard loss -> hold")
    hb = wait(c, "HEARTBEAT", 8, lambda m: m.custom_mode == LAND)
    check(hb is not None, "then land")
    hb = wait(c, "HEARTBEAT", 20, lambda m: not (m.base_mode & m2.MAV_MODE_FLAG_SAFETY_ARMED))
    check(hb is not None, "landed and auto-disarmed")
    es = wait(c, "EXTENDED_SYS_STATE", 3)
    check(es is not None and es.landed_state == m2.MAV_LANDED_STATE_ON_GROUND, "on the ground")


def signing(port, keyhex):
    key = bytes.fromhex(keyhex)
    good = connect(port, key)
    r = command(good, m2.MAV_CMD_REQUEST_MESSAGE, m2.MAVLINK_MSG_ID_AUTOPILOT_VERSION, timeout=4)
    check(r == m2.MAV_RESULT_ACCEPTED, f"signed with the right key: answered ({r})")
    wrong = connect(port, bytes(32))
    r = command(wrong, m2.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=2)
    check(r is None, "wrong key: ignored")
    none = connect(port)
    r = command(none, m2.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=2)
    check(r is None, "missing key (unsigned): ignored")
    hb = wait(good, "HEARTBEAT", 3, lambda m: m.get_srcComponent() == 1)
    check(hb is not None and not (hb.base_mode & m2.MAV_MODE_FLAG_SAFETY_ARMED), "and not armed by them")


def tcp(port):
    c = connect(port, scheme="tcp")
    hb = wait(c, "HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1)
    check(hb is not None and hb.autopilot == m2.MAV_AUTOPILOT_PX4, "TCP: HEARTBEAT from a PX4 vehicle")
    t0, n = time.time(), 0
    while time.time() - t0 < 1.0:
        m = c.recv_match(type="ATTITUDE", blocking=True, timeout=0.05)
        n += m is not None
    check(n >= 45, f"TCP: ATTITUDE at {n} Hz (>= 50 asked, 45 allowed for the 1 s window)")
    c.mav.param_request_read_send(1, 1, b"MPC_THR_HOVER", -1)
    p = wait(c, "PARAM_VALUE", 2, lambda m: m.param_id == "MPC_THR_HOVER")
    check(p is not None and 0.1 < p.param_value < 0.8, f"TCP: PARAM MPC_THR_HOVER = {p and p.param_value}")
    r = command(c, m2.MAV_CMD_REQUEST_MESSAGE, m2.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    av = wait(c, "AUTOPILOT_VERSION", 2)
    check(r == m2.MAV_RESULT_ACCEPTED and av is not None, "TCP: AUTOPILOT_VERSION on request")
    r = command(c, m2.MAV_CMD_DO_SET_MODE, 129, 6, 0)
    check(r is not None and r != m2.MAV_RESULT_ACCEPTED, f"TCP: offboard refused without setpoints ({r})")
    unknown_commands(c)


if __name__ == "__main__":
    if sys.argv[1] == "flight":
        flight(int(sys.argv[2]))
    elif sys.argv[1] == "tcp":
        tcp(int(sys.argv[2]))
    else:
        signing(int(sys.argv[2]), sys.argv[3])
    print(f"{passed} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)
