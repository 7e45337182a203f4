#!/usr/bin/env python3
"""A policy search in plain NumPy: the cross-entropy method on uam/CartPush-v0.

The policy sets the end-effector reference of the environment (docs/PYTHON.md, "Gymnasium
environments") from the observation: a = tanh(theta[0:2] + theta[2:4] * obs[12] +
theta[4:6] * obs[9]), a depth and a side offset that may change with time and with how far the
cart has moved. Each generation samples `--population` parameter vectors from a Gaussian, runs
one episode of each in the vector environment (one world per candidate, stepped in Rust threads),
and refits the Gaussian to the best `--elite`; the printed line per generation gives the mean and
best return. The first generation is the untuned start (theta ~ N(0, 1)).

    python examples/python/policy_search.py [--generations 6] [--population 16] [--seed 0]

Deterministic for a given --seed (the sampling and the worlds' noise seeds both derive from it).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import uam  # noqa: F401  (registers the environments)
from uam.gym import PushVectorEnv

DIM = 6


def act(theta: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Actions (N, 2) of N parameter vectors (N, 6) on N observations (N, 13)."""
    return np.tanh(theta[:, 0:2] + theta[:, 2:4] * obs[:, 12:13] + theta[:, 4:6] * obs[:, 9:10])


def evaluate(venv: PushVectorEnv, thetas: np.ndarray, seed: int) -> np.ndarray:
    """One episode per row of `thetas`: the returns."""
    obs, _ = venv.reset(seed=seed)
    n = len(thetas)
    total = np.zeros(n)
    alive = np.ones(n, dtype=bool)
    while alive.any():
        obs, rew, term, trunc, _ = venv.step(act(thetas, obs))
        total += np.where(alive, rew, 0.0)
        alive &= ~(term | trunc)
    return total


def search(generations: int, population: int, elite: int, seed: int, num_threads=None):
    rng = np.random.default_rng(seed)
    venv = PushVectorEnv(population, "cart-33kg", num_threads=num_threads)
    mean, std = np.zeros(DIM), np.ones(DIM)
    history = []
    for g in range(generations):
        thetas = mean + std * rng.standard_normal((population, DIM))
        returns = evaluate(venv, thetas, seed=seed * 1000 + g * population)
        best = np.argsort(returns)[::-1][:elite]
        mean = thetas[best].mean(axis=0)
        std = thetas[best].std(axis=0) + 0.05
        history.append((float(returns.mean()), float(returns.max())))
        print(f"generation {g}: mean return {returns.mean():8.3f}, best {returns.max():8.3f}", flush=True)
    # The final mean policy, on fresh seeds.
    final = evaluate(venv, np.tile(mean, (population, 1)), seed=seed * 1000 + 999)
    print(f"final mean policy: mean return {final.mean():8.3f} over {population} episodes; theta {np.round(mean, 3).tolist()}")
    return history, float(final.mean())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=6)
    ap.add_argument("--population", type=int, default=16)
    ap.add_argument("--elite", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    history, final = search(a.generations, a.population, a.elite, a.seed)
    start = history[0][0]
    print(f"return: first generation's mean {start:.3f} -> final policy's mean {final:.3f}")
    return 0 if final > start else 1


if __name__ == "__main__":
    sys.exit(main())
