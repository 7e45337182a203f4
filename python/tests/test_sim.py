"""`uam.Sim`: the paper's controller through it equals `uam.run`; Python controllers at both
levels; ground truth and external wrenches; bad input is an exception, never an abort."""

import math

import numpy as np
import pytest

import uam
from conftest import scenario


def test_stepping_the_paper_controller_is_the_same_run():
    ref = uam.run(scenario("cart-42kg"), duration_s=4.0)
    sim = uam.Sim(scenario("cart-42kg"), duration_s=4.0)
    while sim.step():
        pass
    r = sim.result()
    for k in ref.log:
        assert np.array_equal(ref.log[k], r.log[k], equal_nan=True), k
    a, b = ref.summary, r.summary
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b


def test_reset_with_the_same_seed_repeats_the_run_and_another_seed_differs():
    sim = uam.Sim(scenario("door-95cm"), duration_s=1.0)
    runs = []
    for seed in (5, 5, 6):
        sim.reset(seed)
        sim.step(periods=100)
        runs.append(sim.result().log["pe_x_m"])
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_measurements_are_the_controllers_view_and_truth_is_beside_it():
    sim = uam.Sim(scenario("cart-33kg"))
    sim.step(periods=50)
    m = sim.measurements()
    t = sim.truth()
    pos, att = m["position"], m["attitude"]
    assert pos["surface"] is not None and att["omega_B_rad_s"].shape == (3,)
    # Motion capture is noisy and late: close to the truth, not equal to it.
    err = np.linalg.norm(pos["p_WE"] - t["p_WE"])
    assert 0.0 < err < 0.02
    assert t["contact"]["active"] in (True, False)
    assert t["structure"]["q"].shape[0] >= 3


def test_contact_wrench_in_truth_matches_the_log():
    sim = uam.Sim(scenario("cart-33kg"))
    sim.step(periods=400)  # 4 s: pushing
    t = sim.truth()
    assert t["contact"]["active"]
    f = t["contact"]["force_on_pad_W_n"]
    assert f[0] < -1.0  # the cart pushes the pad back (-x)


def test_external_force_on_the_vehicle_moves_it_as_newton_says():
    """A constant 2 N upward force on a hovering vehicle held by constant hover thrusts: over
    0.1 s the centre of mass rises by 1/2 (F/m) t^2 (the rotors' thrust does not change)."""
    runs = {}
    for fz in (0.0, 2.0):
        sim = uam.Sim(scenario("cart-33kg"))
        sim.step(periods=5)
        nom = sim.vehicle_nominal()
        m = nom["mass_kg"]
        thrust = [nom["hover_thrust_n"] / 4] * 4
        sim.set_external_wrench(vehicle_force_W=[0.0, 0.0, fz])
        z0 = sim.truth()["p_WB"][2]
        sim.step(rotor_thrust_n=thrust, joint_ref_rad=[0.0, 0.0], periods=10)
        runs[fz] = sim.truth()["p_WB"][2] - z0
    dz = runs[2.0] - runs[0.0]
    want = 0.5 * (2.0 / m) * 0.1**2
    assert abs(dz - want) < 0.05 * want, (dz, want)


def test_external_force_on_the_structure_moves_the_cart():
    sim = uam.Sim(scenario("cart-33kg"))
    x0 = sim.truth()["structure"]["p_W"][0]
    sim.set_external_wrench(structure_force_W=[150.0, 0.0, 0.0])
    sim.step(periods=100)
    assert sim.truth()["structure"]["p_W"][0] > x0 + 0.05
    sim.set_external_wrench()
    sim.reset()
    assert sim.truth()["structure"]["p_W"][0] == x0


class PaperOuterLoop:
    """The end-effector reference level: push 25 cm behind the face, at its height."""

    def reference(self, m):
        s = m["surface"]
        if s is None:
            return None
        n = np.array([math.cos(s["yaw_s_rad"]), math.sin(s["yaw_s_rad"]), 0.0])
        return (s["p_WS"] + 0.25 * n, s["yaw_s_rad"])


def test_an_outer_loop_in_python_pushes_the_cart():
    r = uam.run(scenario("cart-33kg"), controller=PaperOuterLoop())
    assert r["outcome"] == "completed"
    assert r["structure_displacement_m"] > 0.2
    assert r["controller"] == "PaperOuterLoop"


class Raises:
    name = "raises"

    def __init__(self, after):
        self.n = 0
        self.after = after

    def reference(self, m):
        self.n += 1
        if self.n > self.after:
            raise ZeroDivisionError("boom")
        return None


def test_a_controller_that_raises_ends_the_run_with_a_clear_outcome():
    with pytest.raises(uam.ControllerError, match="ZeroDivisionError: boom") as e:
        uam.run(scenario("cart-33kg"), controller=Raises(after=100))
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    r = e.value.result
    assert r["outcome_detail"]["kind"] == "controller_failed"
    assert r["outcome"].startswith("controller failed at t = 1.0")
    assert r["sim_time_s"] < 1.1


class BadShape:
    def position_tick(self, m):
        return {"attitude_ref_rad": [0.0, 0.0], "thrust_n": 20.0, "joint_ref_rad": [0, 0]}

    def attitude_tick(self, m):
        return {"rotor_thrust_n": [5.0] * 4, "joint_ref_rad": [0, 0]}


class NanThrust(BadShape):
    def position_tick(self, m):
        return {"attitude_ref_rad": [0.0, 0.0, 0.0], "thrust_n": 20.0, "joint_ref_rad": [0, 0]}

    def attitude_tick(self, m):
        return {"rotor_thrust_n": [5.0, float("nan"), 5.0, 5.0], "joint_ref_rad": [0, 0]}


def test_bad_commands_from_a_python_controller_are_named():
    with pytest.raises(uam.ControllerError, match=r"attitude_ref_rad.*got 2 numbers, expected 3"):
        uam.run(scenario("wall"), controller=BadShape())
    with pytest.raises(uam.ControllerError, match=r"rotor_thrust_n.*\[1\] is NaN"):
        uam.run(scenario("wall"), controller=NanThrust())
    with pytest.raises(TypeError, match="position_tick"):
        uam.run(scenario("wall"), controller=object())


def test_bad_input_to_sim_is_a_python_exception():
    sim = uam.Sim(scenario("wall"))
    with pytest.raises(ValueError, match="rotor_thrust_n: got 3 numbers, expected 4"):
        sim.step(rotor_thrust_n=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"rotor_thrust_n\[2\] is NaN"):
        sim.step(rotor_thrust_n=np.array([1.0, 2.0, np.nan, 3.0]))
    with pytest.raises(ValueError, match="reference"):
        sim.step(reference=([0.0, 0.0], 0.0))
    with pytest.raises(ValueError, match="vehicle_force_W"):
        sim.set_external_wrench(vehicle_force_W=[1.0, math.inf, 0.0])
    with pytest.raises(ValueError, match="not both"):
        sim.step(reference=([0.0, 0.0, 1.0], 0.0), rotor_thrust_n=[1.0] * 4)
    with pytest.raises(uam.ScenarioError, match="nearest valid keys"):
        uam.Sim(scenario("wall"), overrides={"sensors.mocap.latncy_s": 0.01})
    # Still usable after the errors.
    assert sim.step()


def _euler_to_R(e):
    cr, sr, cp, sp, cy, sy = (math.cos(e[0]), math.sin(e[0]), math.cos(e[1]), math.sin(e[1]),
                              math.cos(e[2]), math.sin(e[2]))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def test_measure_writes_the_measurements_into_one_array():
    """`Sim.measure` / `step(out=...)`: the same numbers as `measurements()`, NaN before the
    first samples, and R_WB of the attitude loop's angles (orthonormal, det 1)."""
    sim = uam.Sim(scenario("cart-33kg"), duration_s=2.0)
    f = {n: i for i, n in enumerate(uam.Sim.MEASUREMENT_FIELDS)}
    assert len(f) == 31 and f["R_WB_22"] == 30
    buf = np.zeros(len(f))
    have = sim.measure(buf)
    m = sim.measurements()
    assert have == (m["position"] is not None and m["attitude"] is not None)
    if m["position"] is None:
        assert math.isnan(buf[f["t_s"]]) and math.isnan(buf[f["p_WC_x"]])
    seen = 0
    while sim.step(out=buf):
        m = sim.measurements()
        pos, att = m["position"], m["attitude"]
        if pos is None or att is None:
            continue
        seen += 1
        assert buf[f["t_s"]] == pos["t_s"]
        assert np.array_equal(buf[f["p_WC_x"]:f["p_WC_x"] + 3], pos["p_WC"])
        assert np.array_equal(buf[f["p_WE_x"]:f["p_WE_x"] + 3], pos["p_WE"])
        assert np.array_equal(buf[f["roll_rad"]:f["roll_rad"] + 3], pos["euler_rad"])
        assert np.array_equal(buf[f["p_WS_x"]:f["p_WS_x"] + 3], pos["surface"]["p_WS"])
        assert buf[f["yaw_s_rad"]] == pos["surface"]["yaw_s_rad"]
        assert np.array_equal(buf[f["att_roll_rad"]:f["att_roll_rad"] + 3], att["euler_rad"])
        assert np.array_equal(buf[f["omega_B_x_rad_s"]:f["omega_B_x_rad_s"] + 3], att["omega_B_rad_s"])
        assert np.array_equal(buf[f["joint1_rad"]:f["joint1_rad"] + 2], att["joint_rad"])
        R = buf[f["R_WB_00"]:].reshape(3, 3)
        assert np.allclose(R, _euler_to_R(att["euler_rad"]), rtol=0, atol=1e-15)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and abs(np.linalg.det(R) - 1) < 1e-12
    assert seen > 100


def test_measure_refuses_a_wrong_buffer():
    sim = uam.Sim(scenario("cart-33kg"), duration_s=1.0)
    for bad in (np.zeros(30), np.zeros(62)[::2], np.zeros(31, dtype=np.float32), [0.0] * 31):
        with pytest.raises((ValueError, TypeError)):
            sim.measure(bad)
    with pytest.raises((ValueError, TypeError)):
        sim.step(out=np.zeros(5))
