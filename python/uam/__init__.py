"""uam: an aerial manipulator pushing movable structures, from Python.

The simulator and the paper's disturbance-observer controller are the Rust crates of this
repository; this package drives them:

- :func:`run` runs a scenario file as ``uam run`` does and returns the summary (a dict, the
  ``summary.json`` fields) with the log (``result.log``: one NumPy array per ``log.csv`` column);
- :class:`Sim` steps one world at the controller's loop rate, with the measurements the
  controller sees, the ground truth beside them, and external wrenches;
- ``import uam.gym`` (done on ``import uam`` when Gymnasium is installed) registers
  ``uam/CartPush-v0`` and ``uam/DoorOpen-v0``.

docs/PYTHON.md in the repository is the guide.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping

import numpy as np

from . import _uam
from ._uam import ControllerError, ScenarioError
from .sim import Sim

__version__: str = _uam.__version__

__all__ = [
    "ControllerError",
    "RunResult",
    "ScenarioError",
    "Sim",
    "controller_names",
    "log_columns",
    "run",
    "scenario",
    "scenario_names",
]


class RunResult(dict):
    """The summary of a run (the ``summary.json`` fields, as a dict) with its log.

    ``result["outcome"]``, ``result["peak_pitch_deg"]``: the summary's fields.
    ``result.log``: ``{column: numpy.ndarray}`` in ``log.csv``'s column order (floats as float64,
    flags and phases as int64), one entry per position-loop tick.
    """

    log: dict[str, np.ndarray]

    def __init__(self, summary: Mapping[str, Any], log: dict[str, np.ndarray]):
        super().__init__(summary)
        self.log = log

    @property
    def summary(self) -> dict[str, Any]:
        """The summary as a plain dict (what ``summary.json`` holds)."""
        return dict(self)


def _controller_arg(controller: Any) -> tuple[str | None, Any]:
    if controller is None:
        return None, None
    if isinstance(controller, str):
        return controller, None
    return None, controller


def run(
    scenario: str | os.PathLike[str],
    controller: Any = None,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    duration_s: float | None = None,
) -> RunResult:
    """Runs a scenario file and returns its summary and log.

    Args:
        scenario: a scenario file (``scenarios/cart-42kg.toml``).
        controller: ``None`` (the scenario's), the name of one of the paper's controller variants
            (:func:`controller_names`: ``"dob"``, ``"dob-paper"``, ``"pd"``, ...), or a Python
            controller: an object with ``position_tick(m)`` and ``attitude_tick(m)`` (the whole
            controller), or with ``reference(m)`` (the end-effector reference on top of the
            paper's loops and observers); see docs/PYTHON.md.
        seed: the noise seed, overriding the scenario's.
        overrides: dotted parameter paths and values, as a sweep file names them:
            ``{"structure.mass_kg": 38.0, "sensors.mocap.latency_s": 0.01}``.
        duration_s: simulated seconds, overriding the scenario's.

    Returns:
        :class:`RunResult`: the summary dict; ``.log`` the columns of ``log.csv``.

    Raises:
        ScenarioError: the scenario or an override is invalid (the message names the field).
        ControllerError: a Python controller raised or returned a bad command.
    """
    name, obj = _controller_arg(controller)
    path = os.fspath(scenario)
    ov = dict(overrides) if overrides is not None else None
    if obj is None:
        summary_json, log = _uam.run(path, name, seed, ov, duration_s)
    else:
        from .sim import _run_python_controller

        if ov is not None and "controller" in ov:
            raise ScenarioError("overrides: the controller is set by the controller argument")
        summary_json, log = _run_python_controller(path, obj, seed, ov, duration_s)
    return RunResult(json.loads(summary_json), log)


try:  # Gymnasium environments, registered on import when Gymnasium is installed.
    from . import gym as _gym  # noqa: F401
except ImportError as _e:  # pragma: no cover
    if "gymnasium" not in str(_e):
        raise


def scenario(name: str) -> str:
    """The path of a scenario shipped with the package (``"cart-42kg"``, ``"door-95cm"``, ...;
    :func:`scenario_names`): the repository's file when the package runs from a checkout, else a
    copy written under ``$UAM_CACHE`` (default ``~/.cache/uam/<version>``)."""
    if name not in _uam.shipped_scenarios():
        raise ScenarioError(
            f"scenario: unknown name {name!r} (allowed: {', '.join(_uam.shipped_scenarios())})")
    here = os.path.dirname(os.path.abspath(__file__))
    repo = os.path.normpath(os.path.join(here, "..", "..", "scenarios", f"{name}.toml"))
    if os.path.isfile(repo):
        return repo
    cache = os.environ.get("UAM_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "uam", __version__)
    return os.path.join(str(_uam.write_shipped(cache)), f"{name}.toml")


def scenario_names() -> list[str]:
    """The scenarios shipped with the package."""
    return list(_uam.shipped_scenarios())


def controller_names() -> list[str]:
    """The paper's controller variants that ``run(controller=...)`` and scenarios accept."""
    return list(_uam.controller_names())


def log_columns() -> list[str]:
    """The column names of ``log.csv`` (and of ``RunResult.log``), in order."""
    return list(_uam.log_columns())
