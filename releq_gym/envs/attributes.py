"""Read-only task attributes shared by the single and the vector environments."""

from __future__ import annotations

from ..mechanics import MechanicalSystem
from .task import TaskConfig


class TaskAttributes:
    """The documented read-only attributes; the owner sets ``self._config`` (a :class:`TaskConfig`)."""

    _config: TaskConfig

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
        """Episode duration in time units."""
        return self._config.duration

    @property
    def max_episode_steps(self) -> int:
        """The environment's own time limit in steps: ``round(duration / dt)`` (the vector env
        also caps it at its ``max_episode_steps`` argument)."""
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
    def config(self) -> TaskConfig:
        """The validated task settings (shared with the vector environment)."""
        return self._config
