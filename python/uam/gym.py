"""Gymnasium environments: ``uam/CartPush-v0`` and ``uam/DoorOpen-v0`` (registered on import).

The action is the **end-effector reference** on top of the paper's inner loops: the paper's
position loop with its disturbance observers, attitude loop and allocation track it (the policy
replaces Algorithm 1, the reference generator, and nothing below it). ``action = [a0, a1]`` in
``[-1, 1]^2``, held for one environment step (``frame_skip`` control periods, 0.1 s):

- ``a0``: how deep behind the measured face the pad reference sits, ``0.15 + 0.25 a0`` metres
  (from 0.10 m in front of the face to 0.40 m behind it; deeper pushes harder, as Algorithm 1's
  penetration ``delta``);
- ``a1``: the offset along the face, ``0.15 a1`` metres; the reference is at the face's contact
  height, its yaw the face's normal.

Observation (13 float32, measurements only, the controller's view):
``[0:3]`` pad minus the structure's contact point (W, m); ``[3]`` vehicle yaw minus the face
normal's yaw (rad); ``[4:6]`` roll, pitch (rad); ``[6:9]`` gyro (rad/s); ``[9]`` measured progress:
the contact point's displacement along the first push direction (m, cart) or the face's rotation
(rad, door); ``[10:12]`` the horizontal DOB's disturbance estimate (m/s^2); ``[12]`` time as a
fraction of the episode.

Reward per step: ``10 x`` progress (true cart displacement along the first push direction in m,
or true door rotation in rad, since the last step) ``- 0.1 (roll^2 + pitch^2) - 0.01 |a|^2``, and
``-10`` on a loss of control. ``terminated``: the run ended early (tilt, floor, heading lost, pad
left the surface, thrust saturated, lost contact); ``truncated``: the scenario's time limit.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from . import _uam

OBS_DIM = 13
ACT_DIM = 2
_OBS_HIGH = np.array([5, 5, 5, np.pi, np.pi, np.pi, 50, 50, 50, 10, 100, 100, 1.5], dtype=np.float32)


def scenario_path(name: str) -> str:
    """The path of a shipped scenario (``cart-33kg``, :func:`uam.scenario`) or a file path as
    given (ending in ``.toml``)."""
    if name.endswith(".toml"):
        return name
    from . import scenario

    return scenario(name)


class PushEnv(gymnasium.Env):
    """The aerial manipulator pushing a structure, the policy setting the end-effector reference
    (module docstring: spaces, reward, ends)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str = "cart-33kg", duration_s: float | None = 10.0,
                 frame_skip: int = 10, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: got {render_mode!r}, allowed: None or 'rgb_array'")
        self.render_mode = render_mode
        self.scenario = scenario_path(scenario)
        self._env = _uam.PushEnv(self.scenario, duration_s, frame_skip, None)
        self.observation_space = spaces.Box(-_OBS_HIGH, _OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACT_DIM,), dtype=np.float32)
        self.metadata = dict(self.metadata, render_fps=round(1.0 / (0.01 * frame_skip)))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None:
            # Each unseeded reset draws the noise seed from the environment's generator.
            seed = int(self.np_random.integers(0, 2**63 - 1))
        obs = self._env.reset(seed)
        return obs, {"t_s": self._env.t_s}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        obs, reward, terminated, truncated = self._env.step(a.tolist())
        info = {"t_s": self._env.t_s, "outcome": self._env.outcome}
        return obs, float(reward), bool(terminated), bool(truncated), info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render()
        return None


class CartPushEnv(PushEnv):
    """``uam/CartPush-v0``: the 33 kg cart of the paper, 10 s episodes."""

    def __init__(self, render_mode: str | None = None, scenario: str = "cart-33kg",
                 duration_s: float | None = 10.0, frame_skip: int = 10):
        super().__init__(scenario, duration_s, frame_skip, render_mode)


class DoorOpenEnv(PushEnv):
    """``uam/DoorOpen-v0``: the door pushed 95 cm from its hinge, 15 s episodes."""

    def __init__(self, render_mode: str | None = None, scenario: str = "door-95cm",
                 duration_s: float | None = 15.0, frame_skip: int = 10):
        super().__init__(scenario, duration_s, frame_skip, render_mode)


class PushVectorEnv(VectorEnv):
    """N worlds of one scenario stepped in Rust threads with the GIL released (`num_threads` in all,
    the calling thread among them; default one per core).

    Autoreset: ``AutoresetMode.NEXT_STEP`` (Gymnasium 1.x's default): after a world ends, the next
    ``step`` resets it (its action is ignored, reward 0) and returns its first observation.
    World ``i`` of ``reset(seed=s)`` gets noise seed ``s + i``; its later episodes the seeds
    ``s + i + k N``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, scenario: str = "cart-33kg", duration_s: float | None = 10.0,
                 frame_skip: int = 10, num_threads: int | None = None):
        self.scenario = scenario_path(scenario)
        self._env = _uam.VecPushEnv(self.scenario, num_envs, duration_s, frame_skip, num_threads)
        self.num_envs = num_envs
        self.single_observation_space = spaces.Box(-_OBS_HIGH, _OBS_HIGH, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(ACT_DIM,), dtype=np.float32)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, num_envs)
        self._autoreset = np.zeros(num_envs, dtype=bool)

    @property
    def num_threads(self) -> int:
        return self._env.num_threads

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**62))
        self._autoreset[:] = False
        return self._env.reset(int(seed)), {}

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float64)
        obs, rew, term, trunc = self._env.step(a, self._autoreset.tolist())
        self._autoreset = np.logical_or(term, trunc)
        return obs, rew, term, trunc, {}


gymnasium.register(id="uam/CartPush-v0", entry_point=CartPushEnv)
gymnasium.register(id="uam/DoorOpen-v0", entry_point=DoorOpenEnv)
