"""The Gymnasium environments: registered on import, check_env passes, deterministic, the vector
environment equals N single environments and declares its autoreset mode."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import uam
from uam.gym import PushVectorEnv

ENVS = ["uam/CartPush-v0", "uam/DoorOpen-v0"]


@pytest.mark.parametrize("env_id", ENVS)
def test_check_env_passes(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", ENVS)
def test_same_seed_same_actions_same_observations(env_id):
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(15, 2)).astype(np.float32)
    trajs = []
    for _ in range(2):
        env = gymnasium.make(env_id)
        obs, _ = env.reset(seed=11)
        seq = [obs]
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            seq.append(np.append(obs, r))
        trajs.append(np.concatenate(seq))
    assert np.array_equal(trajs[0], trajs[1])
    env = gymnasium.make(env_id)
    other, _ = env.reset(seed=12)
    for a in actions[:5]:
        other, *_ = env.step(a)
    assert not np.array_equal(other, trajs[0][13 * 5 + 4: 13 * 6 + 4])


def test_pushing_deeper_earns_more_than_hovering_in_front():
    def episode_return(a0):
        env = gymnasium.make("uam/CartPush-v0")
        env.reset(seed=3)
        total, done = 0.0, False
        while not done:
            _, r, term, trunc, _ = env.step(np.array([a0, 0.0], dtype=np.float32))
            total += r
            done = term or trunc
        return total, trunc
    push, ok = episode_return(0.6)
    hover, _ = episode_return(-1.0)
    assert ok and push > hover + 1.0, (push, hover)


def test_render_is_an_image_of_the_scene():
    env = gymnasium.make("uam/DoorOpen-v0", render_mode="rgb_array")
    env.reset(seed=1)
    env.step(np.zeros(2, dtype=np.float32))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5


def test_vector_env_equals_single_envs_and_autoresets_next_step():
    n = 4
    venv = PushVectorEnv(n, duration_s=1.0, num_threads=2)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = venv.reset(seed=100)
    assert obs.shape == (n, 13) and obs.dtype == np.float32
    singles = [uam.gym.CartPushEnv(duration_s=1.0) for _ in range(n)]
    sobs = [e._env.reset(100 + i) for i, e in enumerate(singles)]
    assert np.array_equal(obs, np.stack(sobs))
    rng = np.random.default_rng(1)
    ended_at = None
    for k in range(12):
        a = rng.uniform(-1, 1, size=(n, 2))
        obs, rew, term, trunc, _ = venv.step(a)
        if ended_at is None:
            for i, e in enumerate(singles):
                o, r, t, tr = e._env.step(a[i].tolist())
                assert np.array_equal(obs[i], o) and rew[i] == r and term[i] == t and trunc[i] == tr
            if np.any(term | trunc):
                ended_at = k
        elif k == ended_at + 1:
            # Next-step autoreset: the ended worlds start again (reward 0, first observation).
            assert np.all(rew[term | trunc] == 0.0)
            assert np.all(obs[:, 12] < 0.1)
    assert ended_at is not None  # 1 s episodes of 0.1 s steps end by step 10


def test_vector_env_results_do_not_depend_on_the_threads():
    """Each world is stepped by one thread, whichever: 1, 2 or 3 threads (more than the cores),
    the same observations, rewards and ends, bit for bit, across an autoreset."""
    runs = []
    for t in (1, 2, 3):
        venv = PushVectorEnv(5, duration_s=0.5, num_threads=t)
        assert venv.num_threads == t
        rng = np.random.default_rng(7)
        out = [venv.reset(seed=3)[0]]
        for _ in range(8):
            obs, rew, term, trunc, _ = venv.step(rng.uniform(-1, 1, size=(5, 2)))
            out += [obs, rew, term, trunc]
        runs.append(out)
    for other in runs[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(runs[0], other))


def test_vector_env_bad_actions_are_named():
    venv = PushVectorEnv(2, duration_s=1.0)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions: got shape \[3, 2\], expected \(2, 2\)"):
        venv.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"action 1\[0\] is NaN"):
        venv.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="num_envs"):
        PushVectorEnv(0)
    with pytest.raises(ValueError, match="num_threads: got 0"):
        PushVectorEnv(2, num_threads=0)
