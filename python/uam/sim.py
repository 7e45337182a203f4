"""`uam.Sim`: one world stepped from Python at the controller's loop rate."""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Sequence

import numpy as np

from . import _uam


def _run_python_controller(path, controller, seed, overrides, duration_s):
    from . import ControllerError

    try:
        return _uam.run_python(path, controller, seed, overrides, duration_s)
    except ControllerError as e:
        # The run up to the failure, as a RunResult.
        from . import RunResult

        if hasattr(e, "summary_json"):
            e.result = RunResult(json.loads(e.summary_json), e.log)
        raise


class Sim:
    """One world of a scenario, stepped one control period (the position loop's, 10 ms by
    default) at a time.

    Each :meth:`step` takes one command for the period:

    - ``step()``: the paper's controller (the scenario's variant), exactly as ``uam run``;
    - ``step(reference=(p_WE_ref, yaw_ref))``: the end-effector reference [m in W, rad] on top of
      the paper's position loop, observers (DOB), attitude loop and allocation;
    - ``step(rotor_thrust_n=[4 N], joint_ref_rad=[2 rad])``: the whole controller is yours; the
      commands are held over the period.

    :meth:`measurements` gives what the controller's loops see (motion capture, gyro, encoders
    through the estimator), :meth:`truth` the ground truth beside it (contact wrench, structure
    state), :meth:`set_external_wrench` pushes the vehicle or the structure. Bad input (a wrong
    shape, a NaN command, an unknown override key) raises ``ValueError`` / ``uam.ScenarioError``
    naming it.
    """

    def __init__(
        self,
        scenario: str | os.PathLike[str],
        seed: int | None = None,
        controller: str | None = None,
        overrides: Mapping[str, Any] | None = None,
        duration_s: float | None = None,
    ):
        self._sim = _uam.Sim(
            os.fspath(scenario), seed, controller,
            dict(overrides) if overrides is not None else None, duration_s,
        )

    def reset(self, seed: int | None = None) -> dict[str, Any]:
        """Back to the start (a new noise seed if given); returns :meth:`measurements`."""
        self._sim.reset(seed)
        return self.measurements()

    def step(
        self,
        reference: tuple[Sequence[float], float] | None = None,
        rotor_thrust_n: Sequence[float] | None = None,
        joint_ref_rad: Sequence[float] | None = None,
        periods: int = 1,
        out: Any = None,
    ) -> bool:
        """Runs ``periods`` control periods under one command; returns whether the run goes on.
        With ``out`` (see :meth:`measure`) the measurements after the step are written into it."""
        return self._sim.step(reference, rotor_thrust_n, joint_ref_rad, periods, out)

    #: The entries of :meth:`measure`'s vector, in order.
    MEASUREMENT_FIELDS: tuple[str, ...] = tuple(_uam.Sim.MEASUREMENT_FIELDS)

    def measure(self, out: Any) -> bool:
        """Writes the measurements now into ``out``, a float64 NumPy array of
        ``len(Sim.MEASUREMENT_FIELDS)`` (the lean form of :meth:`measurements` for a controller
        loop in Python: nothing is allocated): ``t_s``, ``p_WC`` (3), ``p_WE`` (3), the motion
        capture's roll, pitch, yaw, the surface's ``p_WS`` (3) and ``yaw_s_rad``, the attitude
        loop's roll, pitch, yaw, ``omega_B`` (3), the joint encoders (2), and ``R_WB`` (9,
        row-major) of the attitude loop's angles; NaN where there is no measurement yet. Returns
        whether both loops have one."""
        return self._sim.measure(out)

    def measurements(self) -> dict[str, Any]:
        """``{"position": {...}, "attitude": {...}}``: what the two loops see now (each None
        before its first sample). Position: ``t_s``, ``p_WC`` (CoM), ``p_WE`` (pad), ``euler_rad``
        (roll, pitch, yaw), ``surface`` (``p_WS``, ``yaw_s_rad``: the structure's contact point and
        the face's inward normal, from its motion capture). Attitude: ``euler_rad``,
        ``omega_B_rad_s`` (gyro), ``joint_rad`` (encoders)."""
        return self._sim.measurements()

    def truth(self) -> dict[str, Any]:
        """The ground truth now: vehicle pose and twist, pad, the contact (``force_on_pad_W_n``,
        ``point_W_m``, ``normal_force_n``, ``penetration_m``, ``active``), the structure's state
        (``q``, ``v``, ``p_W``, ``yaw_rad``, ``push_target_W``, ``speed_m_s``)."""
        return self._sim.truth()

    def set_external_wrench(
        self,
        vehicle_force_W: Sequence[float] | None = None,
        vehicle_torque_W: Sequence[float] | None = None,
        structure_force_W: Sequence[float] | None = None,
        structure_point_W: Sequence[float] | None = None,
    ) -> None:
        """Holds an external wrench from now on (W, N, N m): a force and torque on the vehicle's
        base at its origin; a force on the structure at ``structure_point_W`` (default: its push
        target now). Call with no arguments to remove it."""
        self._sim.set_external_wrench(vehicle_force_W, vehicle_torque_W, structure_force_W,
                                      structure_point_W)

    def vehicle_nominal(self) -> dict[str, Any]:
        """The robot file's vehicle as the controller knows it: mass, inertia, hover thrust and
        the rotors (x, y, yaw moment arm, thrust min, max, time constant)."""
        return self._sim.vehicle_nominal()

    def result(self, name: str | None = None):
        """The run so far as a :class:`uam.RunResult` (summary dict + ``.log``)."""
        from . import RunResult

        s, log = self._sim.result(name)
        return RunResult(json.loads(s), log)

    done = property(lambda self: self._sim.done, doc="Whether the run has ended.")
    t_s = property(lambda self: self._sim.t_s, doc="Simulated time [s].")
    dt_s = property(lambda self: self._sim.dt_s, doc="Physics step [s].")
    control_period_s = property(lambda self: self._sim.control_period_s,
                                doc="The control period (the position loop's) [s].")
    duration_s = property(lambda self: self._sim.duration_s, doc="The scenario's duration [s].")
    seed = property(lambda self: self._sim.seed, doc="The noise seed.")
    structure = property(lambda self: self._sim.structure, doc="Structure kind.")
    outcome = property(lambda self: self._sim.outcome,
                       doc='"completed" so far, or why the run ended.')
    outcome_kind = property(lambda self: self._sim.outcome_kind,
                            doc="The outcome's kind: completed, tilt_exceeded, ...")
