"""The common single environment: a mechanical system plus the task of :mod:`releq_gym.envs.task`.

Subclasses (:class:`~releq_gym.envs.planar_body.PlanarBodyEnv`,
:class:`~releq_gym.envs.satellite.SatelliteEnv`) only choose the system, the default force bound,
the pose-error bounds and the renderer. Each step is one call of the compiled task kernel on a
batch of one plus a handful of Python operations (no small NumPy calls on the hot path).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..mechanics import MechanicalSystem
from .attributes import TaskAttributes
from .task import (
    COL_REWARD,
    COL_TERMINATED,
    COL_TRUNCATED,
    OBS_DIM,
    STATE_WIDTH,
    TaskConfig,
    info_from_row,
    task_reset,
    task_step,
)

RENDER_FPS = 30


class ReleqEnv(TaskAttributes, gym.Env[np.ndarray, np.ndarray]):
    """Base class of the releq_gym environments (see the subclasses for the full documentation)."""

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        system: MechanicalSystem,
        *,
        render_mode: str | None = None,
        **task_kwargs: Any,
    ) -> None:
        # the task keywords (steps_per_period, duration, max_force, ...) are TaskConfig's,
        # validated and documented there and in the subclasses' signatures
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self._config = TaskConfig(system, **task_kwargs)
        self.render_mode = render_mode
        low, high = self._config.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (system.m,), dtype=np.float32)
        self._state = np.zeros((1, STATE_WIDTH))
        self._state[0, 0:9] = np.eye(3).ravel()
        self._state[0, 12:21] = np.eye(3).ravel()
        self._obs = np.zeros((1, OBS_DIM), dtype=np.float32)
        self._action = np.zeros((1, system.m))
        self._active = np.ones(1, dtype=np.bool_)
        self._info: dict[str, Any] | None = None
        self._renderer: Any = None

    # ------------------------------------------------------------------ scripted controllers
    def controller_state(self) -> dict[str, Any]:
        """The latest full state as an ``info`` dict (a fresh copy), for scripted controllers.

        Same keys and values as the ``info`` returned by the last ``reset`` or ``step``.
        """
        if self._info is None:
            raise RuntimeError("call reset() before controller_state()")
        return info_from_row(self._state[0], self._config.dt)[0]

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        c = self._config
        c.sample_reset(self.np_random, options, self._state[0])
        task_reset(c.code, c.params, self._state, self._obs, self._active)
        info, _ = info_from_row(self._state[0], c.dt)
        self._info = info
        if self.render_mode is not None:
            self._render_reset(info)
            if self.render_mode == "human":
                self.render()
        return self._obs[0].copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        buffer = self._action
        if type(action) is not np.ndarray or action.shape != buffer.shape[1:]:
            action = self._coerce_action(action)
        buffer[0] = action
        c = self._config
        if (
            task_step(c.code, c.I, c.Iinv, c.params, self._state, buffer, self._obs, self._active)
            >= 0
        ):
            raise ValueError(f"action must be finite, got {action!r}")
        info, v = info_from_row(self._state[0], c.dt)
        self._info = info
        if self._renderer is not None:
            self._renderer.record(info["g"])
            if self.render_mode == "human":
                self.render()
        return (
            self._obs[0].copy(),
            v[COL_REWARD],
            v[COL_TERMINATED] != 0.0,
            v[COL_TRUNCATED] != 0.0,
            info,
        )

    def _coerce_action(self, action: Any) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError) as error:
            raise ValueError(f"action must be numeric, got {action!r}") from error
        if a.shape != self._action.shape[1:]:
            raise ValueError(f"action must have shape {self._action.shape[1:]}, got {a.shape}")
        return a

    # ------------------------------------------------------------------ rendering
    def _make_renderer(self) -> Any:
        raise NotImplementedError

    def _render_reset(self, info: dict[str, Any]) -> None:
        if self._renderer is None:
            self._renderer = self._make_renderer()
        self._renderer.reset(info["g"], info["g_ref"])

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                f'e.g. gym.make("{self.spec.id if self.spec else type(self).__name__}", '
                'render_mode="rgb_array")'
            )
            return None
        info = self._info if self._info is not None else info_from_row(self._state[0], self.dt)[0]
        if self._renderer is None:
            self._render_reset(info)
        return self._renderer.render(info["g"], info["g_ref"], info["t"])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # matplotlib figures do not pickle; rebuilt on demand
        return state
