"""Helpers shared by the vector-environment tests."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np


def next_step_records(
    envs: Mapping[int, gym.Env], seed: int, actions: np.ndarray
) -> tuple[dict[int, tuple[np.ndarray, dict[str, Any]]], list[dict[int, tuple[Any, ...]]]]:
    """Single environments driven with NEXT_STEP autoreset semantics, ``envs[i]`` standing for
    sub-environment ``i`` (reset with ``seed + i``, stepped with ``actions[k, i]`` at call ``k``):
    the ``(obs, info)`` of each first reset, and per call the ``(obs, reward, terminated,
    truncated, info)`` of each environment (a reset call: reward 0, no flag)."""
    first = {i: e.reset(seed=seed + i) for i, e in envs.items()}
    done = dict.fromkeys(envs, False)
    records = []
    for a in actions:
        step = {}
        for i, e in envs.items():
            if done[i]:
                o, info = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = e.step(a[i])
            done[i] = te or tr
            step[i] = (o, r, te, tr, info)
        records.append(step)
    return first, records


def single_next_step(
    env_id: str, seed: int, actions: np.ndarray, kw: dict[str, Any]
) -> tuple[list[tuple[np.ndarray, dict[str, Any]]], list[list[tuple[Any, ...]]]]:
    """:func:`next_step_records` of ``gym.make(env_id, **kw)`` for every sub-environment of
    ``actions`` (``actions.shape[1]`` of them), as lists."""
    count = actions.shape[1]
    first, records = next_step_records(
        {i: gym.make(env_id, **kw) for i in range(count)}, seed, actions
    )
    return [first[i] for i in range(count)], [[step[i] for i in range(count)] for step in records]
