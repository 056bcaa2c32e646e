"""Reference agents without any model of the task: zero force and uniformly random actions.

Both follow the project's agent interface (``reset(obs, info)``, ``act(obs, info)``) so that
:func:`agents.evaluation.evaluate` treats them exactly like the scripted and the learned agents.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["ZeroAgent", "RandomAgent"]


def _box(env: gym.Env) -> gym.spaces.Box:
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"expected a Box action space, got {space!r}")
    return space


class ZeroAgent:
    """Applies zero force at every step (``action = 0``).

    Its return is the cost of drifting: the speed stays at the initial speed, so the speed term
    of the reward accumulates ``(initial_speed - target_speed)^2`` over the whole episode.

    Args:
        env: The environment the agent acts in (only its action space is read).
    """

    def __init__(self, env: gym.Env) -> None:
        space = _box(env)
        self._action = np.zeros(space.shape, dtype=space.dtype)

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode (nothing to do)."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Return the zero action."""
        return self._action.copy()


class RandomAgent:
    """Samples actions uniformly from the action box with its own seeded generator.

    The generator is seeded once, at construction; an evaluation with the same seed, episodes and
    environment seeds therefore gives identical actions. It never touches ``env.action_space``'s
    generator, so it cannot perturb anything else that samples from the space.

    Args:
        env: The environment the agent acts in (only its action space is read).
        seed: Seed of the agent's ``numpy.random.Generator``.
    """

    def __init__(self, env: gym.Env, seed: int | None = 0) -> None:
        space = _box(env)
        self._low = np.asarray(space.low, dtype=np.float64)
        self._high = np.asarray(space.high, dtype=np.float64)
        if not (np.all(np.isfinite(self._low)) and np.all(np.isfinite(self._high))):
            raise ValueError("RandomAgent needs a bounded action space")
        self._dtype = space.dtype
        self.rng = np.random.default_rng(seed)

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode (the generator is not reseeded: episodes differ)."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Return an action drawn uniformly from the action box."""
        return self.rng.uniform(self._low, self._high).astype(self._dtype)
