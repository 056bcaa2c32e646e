"""Read-only task attributes shared by the single and the vector environments, and their ``spec``."""

from __future__ import annotations

import dataclasses

from gymnasium.envs.registration import EnvSpec

from ..mechanics import MechanicalSystem
from .config import TaskConfig


class TaskAttributes:
    """The documented read-only attributes; the owner sets ``self._config`` (a :class:`TaskConfig`).

    ``spec``: Gymnasium's ``make``/``make_vec`` assign the environment's ``EnvSpec``; the stored
    copy carries the environment's own time limit as ``max_episode_steps`` (the registry entries
    have none, because the limit follows from ``duration`` and ``steps_per_period``), so
    ``env.spec.max_episode_steps`` and ``TimeAwareObservation`` see the true episode length.
    """

    _config: TaskConfig
    _spec: EnvSpec | None = None

    @property
    def spec(self) -> EnvSpec | None:
        """The ``EnvSpec`` from ``gym.make``, with ``max_episode_steps`` = the episode length."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        limit = self._config.time_limit
        if value is not None and value.max_episode_steps != limit:
            value = dataclasses.replace(value, max_episode_steps=limit)
        self._spec = value

    @property
    def system(self) -> MechanicalSystem:
        """The mechanical system (group, inertia, forces, ``xi_re``)."""
        return self._config.system

    @property
    def dt(self) -> float:
        """Control step ``2 pi / steps_per_period``."""
        return self._config.dt

    @property
    def max_force(self) -> float:
        """Force bound: the applied force is ``u = max_force * clip(action, -1, 1)``."""
        return self._config.max_force

    @property
    def duration(self) -> float:
        """Episode duration in time units (the ``duration`` keyword)."""
        return self._config.duration

    @property
    def max_episode_steps(self) -> int:
        """The time limit in steps: the ``max_episode_steps`` keyword, else ``round(duration / dt)``."""
        return self._config.time_limit

    @property
    def steps_per_period(self) -> int:
        """Control steps per ``2 pi`` time units."""
        return self._config.steps_per_period

    @property
    def substeps(self) -> int:
        """Internal RKMK4 substeps per control step."""
        return self._config.substeps

    @property
    def reward_weights(self) -> dict[str, float]:
        """The reward weights (a copy)."""
        return dict(self._config.reward_weights)

    @property
    def xi_limit(self) -> float:
        """Divergence bound on each velocity component (termination beyond it)."""
        return self._config.xi_limit

    @property
    def observation_layout(self) -> dict[str, slice]:
        """Where ``xi``, ``target``, ``phase`` and ``pose`` sit in an observation (a copy)."""
        return self._config.layout.observation_layout

    @property
    def config(self) -> TaskConfig:
        """The validated task settings (shared with the vector environment)."""
        return self._config
