#!/usr/bin/env python3
"""MAVSDK-Python 4.x (the native MAVSDK binding, an independent MAVLink implementation) drives
`uam sitl`: discover, arm, offboard with position, velocity and attitude setpoints, hold, land,
disarm. usage: mavsdk_interop.py PORT"""
import asyncio
import sys

from mavsdk.asyncio import Mavsdk, Configuration, ComponentType
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw, VelocityNedYaw, Attitude
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

failures, passed = [], 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
        print(f"ok   {what}")
    else:
        failures.append(what)
        print(f"FAIL {what}")


async def first(value, timeout=5.0):
    """The current value of a telemetry getter (MAVSDK 4: a coroutine returning the latest)."""
    return await asyncio.wait_for(value, timeout)


async def main(port):
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await mavsdk.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = await mavsdk.first_autopilot(10.0)
    check(system is not None, "discover: an autopilot")
    action, offboard, telem = ActionAsync(system), OffboardAsync(system), TelemetryAsync(system)
    check(not await first(telem.armed()), "starts disarmed")
    import math
    for _ in range(50):  # telemetry arrives after discovery
        pv = await first(telem.position_velocity_ned())
        if math.isfinite(pv.position.north_m):
            break
        await asyncio.sleep(0.1)
    await action.arm()
    for _ in range(30):  # armed is read from HEARTBEAT (1 Hz)
        if await first(telem.armed()):
            break
        await asyncio.sleep(0.1)
    check(await first(telem.armed()), "armed by MAVSDK")
    n0, e0 = pv.position.north_m, pv.position.east_m
    await offboard.set_position_ned(PositionNedYaw(n0, e0, -1.2, 90.0))
    await offboard.start()
    for _ in range(60):
        await offboard.set_position_ned(PositionNedYaw(n0, e0, -1.2, 90.0))
        await asyncio.sleep(0.1)
    pv = await first(telem.position_velocity_ned())
    check(abs(pv.position.down_m + 1.2) < 0.15, f"offboard position: down = {pv.position.down_m:.2f} (want -1.2)")
    for _ in range(20):
        await offboard.set_velocity_ned(VelocityNedYaw(0.3, 0.0, 0.0, 90.0))
        await asyncio.sleep(0.1)
    pv = await first(telem.position_velocity_ned())
    check(abs(pv.velocity.north_m_s - 0.3) < 0.12, f"offboard velocity: north = {pv.velocity.north_m_s:.2f} m/s (want 0.3)")
    for _ in range(5):
        await offboard.set_attitude(Attitude(5.0, 0.0, 90.0, 0.33))
        await asyncio.sleep(0.1)
    att = await first(telem.attitude_euler())
    check(abs(att.roll_deg - 5.0) < 2.5, f"offboard attitude: roll = {att.roll_deg:.1f} deg (want 5)")
    for _ in range(30):
        await offboard.set_position_ned(PositionNedYaw(n0 + 0.5, e0, -1.2, 90.0))
        await asyncio.sleep(0.1)
    await offboard.stop()
    await action.hold()
    await asyncio.sleep(1.0)
    mode = await first(telem.flight_mode())
    # MAVSDK's Telemetry FlightMode: HOLD is 3 (READY 1, TAKEOFF 2, HOLD 3, ..., OFFBOARD 10).
    check(int(getattr(mode, "value", mode)) == 3, f"hold: flight mode {mode}")
    await action.land()
    for _ in range(300):
        if not await first(telem.armed()):
            break
        await asyncio.sleep(0.1)
    check(not await first(telem.armed()), "landed and disarmed")


if __name__ == "__main__":
    try:
        asyncio.run(asyncio.wait_for(main(int(sys.argv[1])), 90))
    except Exception as e:  # noqa: BLE001
        failures.append(f"exception: {e!r}")
        print(f"FAIL exception: {e!r}")
    print(f"{passed} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)
