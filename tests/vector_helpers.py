"""Helpers shared by the vector-environment tests."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def single_next_step(
    env_id: str, seed: int, actions: np.ndarray, kw: dict[str, Any]
) -> tuple[list[tuple[np.ndarray, dict[str, Any]]], list[list[tuple[Any, ...]]]]:
    """Single environments driven with NEXT_STEP autoreset semantics, one per sub-environment
    (``actions[k, i]`` for sub-environment ``i`` at call ``k``; environment ``i`` reset with
    ``seed + i``): the ``(obs, info)`` of each first reset, and per call the ``(obs, reward,
    terminated, truncated, info)`` of each environment (a reset call: reward 0, no flag)."""
    envs = [gym.make(env_id, **kw) for _ in range(actions.shape[1])]
    first = [e.reset(seed=seed + i) for i, e in enumerate(envs)]
    done = [False] * len(envs)
    records = []
    for a in actions:
        step = []
        for i, e in enumerate(envs):
            if done[i]:
                o, info = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = e.step(a[i])
            done[i] = te or tr
            step.append((o, r, te, tr, info))
        records.append(step)
    return first, records
