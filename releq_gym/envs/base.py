"""The common single environment: a mechanical system plus the task of :mod:`releq_gym.envs.task`.

Subclasses (:class:`~releq_gym.envs.planar_body.PlanarBodyEnv`,
:class:`~releq_gym.envs.satellite.SatelliteEnv`) only choose the system, the default force bound,
the pose-error bounds and the renderer. Each step is one call of the compiled task kernel on a
batch of one plus a handful of Python operations (no small NumPy calls on the hot path).

Lifecycle: ``step`` before the first ``reset``, and ``step`` after an episode ended
(``terminated`` or ``truncated``) without a ``reset``, raise ``RuntimeError`` (an ended episode
is never continued, so its termination charge is never paid twice). A ``reset`` whose
``options`` are rejected raises before seeding or drawing: the generator is untouched.

Perturbations the environment itself carries (both off by default):

* ``randomize={keyword: relative half-width}``: physical parameters drawn per episode from
  ``np_random`` (:mod:`releq_gym.envs.randomize`), the true values in ``info["parameters"]``;
* :meth:`ReleqEnv.set_external_force`: an external body force (any direction, matched or not)
  held from the next step on, the kernel adding it to ``F u``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..mechanics import MechanicalSystem
from ..validation import finite_array
from .attributes import TaskAttributes
from .config import TaskConfig
from .randomize import ParameterRandomizer

#: Video playback speed: simulated time units per second of video (``render_fps = SPEED / dt``).
PLAYBACK_SPEED = 1.0


def render_fps(steps_per_period: int) -> float:
    """Frames per second at which one second of video shows :data:`PLAYBACK_SPEED` time units:
    one frame per control step of ``dt = 2 pi / steps_per_period``, so ``PLAYBACK_SPEED / dt``
    (10.19 at the default 64 steps per period: real time)."""
    return PLAYBACK_SPEED * steps_per_period / (2.0 * math.pi)


class ReleqEnv(TaskAttributes, gym.Env[np.ndarray, np.ndarray]):
    """Base class of the releq_gym environments (see the subclasses for the full documentation).

    ``metadata["render_fps"]`` is set per instance by :func:`render_fps` (real time: one second of
    video is one simulated time unit); the class value is that of the default ``dt``.
    """

    metadata: dict[str, Any] = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": render_fps(64),
    }

    def __init__(
        self,
        system: MechanicalSystem,
        *,
        render_mode: str | None = None,
        parameters: str = "the system's parameters",
        physical: Mapping[str, Any] | None = None,
        builder: Callable[..., MechanicalSystem] | None = None,
        randomize: Mapping[str, float] | None = None,
        **task_kwargs: Any,
    ) -> None:
        # the task keywords (steps_per_period, duration, max_force, ...) are TaskConfig's,
        # validated and documented there and in the subclasses' signatures; `physical` (the
        # nominal physical keywords) and `builder` (keywords -> system) serve set_parameters and
        # randomize
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self._config = TaskConfig(system, parameters=parameters, **task_kwargs)
        self.metadata = {
            **type(self).metadata,
            "render_fps": render_fps(self._config.steps_per_period),
        }
        self.render_mode = render_mode
        low, high = self._config.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (system.m,), dtype=np.float32)
        lay = self._config.layout
        self._state = np.zeros((1, lay.state_width))
        self._state[0, lay.col_g : lay.col_step] = self._config.identity_state
        self._obs = np.zeros((1, lay.obs_dim), dtype=np.float32)
        self._action = np.zeros((1, system.m))
        self._col_reward = lay.col_reward
        self._col_terminated = lay.col_terminated
        self._col_truncated = lay.col_truncated
        self._active = np.ones(1, dtype=np.bool_)
        self._out = np.zeros((3, 1))  # the kernel's reward and flags (read from the row here)
        self._info: dict[str, Any] | None = None
        self._done = False
        self._renderer: Any = None
        # set_parameters: the nominal config (whose system `system` reports), a pending one and
        # the true physical values of the running episode (None: nominal)
        self._nominal = self._config
        self._pending: tuple[TaskConfig, dict[str, Any] | None] | None = None
        self._parameters: dict[str, Any] | None = None
        self._physical: dict[str, Any] = dict(physical or {})
        self._system_builder: Callable[..., MechanicalSystem] | None = builder
        self._randomizer = ParameterRandomizer(
            self._config, self._physical, builder, randomize, type(self).__name__
        )
        #: The model array of the episode (one row when randomized, else none).
        self._model = self._randomizer.empty(1)

    # ------------------------------------------------------------------ re-parameterisation
    @property
    def system(self) -> MechanicalSystem:
        """The nominal mechanical system (the constructor's parameters; see set_parameters)."""
        return self._nominal.system

    @property
    def physical_parameters(self) -> dict[str, Any]:
        """The nominal physical keywords (e.g. ``mass``, ``inertia``, ``arm``), a copy."""
        return dict(self._physical)

    def set_parameters(self, **physical: Any) -> None:
        """Simulate other physical parameters from the next ``reset`` on (domain randomisation).

        ``physical`` holds keywords of :attr:`physical_parameters` (the others keep their nominal
        values); no keyword returns to the nominal system. The new system is validated now (the
        same checks and limits as the constructor; an error names the parameter) and takes effect
        at the next ``reset``. ``system`` stays the nominal one (what a model-based agent knows);
        while other values are simulated, ``info["parameters"]`` holds them.
        """
        unknown = set(physical) - set(self._physical)
        if unknown:
            raise ValueError(
                f"set_parameters: unknown parameters {sorted(unknown)}; "
                f"known: {sorted(self._physical)}"
            )
        if self._system_builder is None:  # pragma: no cover - a ReleqEnv(system) without builder
            raise NotImplementedError(f"{type(self).__name__} has no physical parameters to set")
        if self._randomizer.active:
            raise ValueError(
                "set_parameters: this environment draws its parameters itself (randomize="
                f"{self._randomizer.widths}); use one of the two"
            )
        if not physical:
            self._pending = (self._nominal, None)
            return
        values = {**self._physical, **physical}
        config = dataclasses.replace(self._nominal, system=self._system_builder(**values))
        self._pending = (config, values)

    @property
    def randomize(self) -> dict[str, float]:
        """The ``randomize`` widths (empty: the nominal parameters every episode)."""
        return dict(self._randomizer.widths)

    @property
    def external_force(self) -> np.ndarray:
        """The external body force held on the system (``n`` numbers, a copy; zero by default)."""
        lay = self._config.layout
        return self._state[0, lay.col_ext : lay.col_ext + lay.n].copy()

    def set_external_force(self, force: Any) -> None:
        """Hold the external body force ``force`` from the next step on, until set again (a reset
        keeps it; zeros remove it).

        ``force`` is a generalized force of ``system`` in the dual basis of its algebra
        coordinates (``n`` numbers, force units: torques about and forces along the body axes of
        ``system``, as the columns of ``system.forces``), added to the input force ``F u`` over each
        step. Any direction: in the span of the inputs (a matched disturbance) or not.

        Raises:
            ValueError: Unless ``force`` is finite with shape ``(n,)``.
        """
        lay = self._config.layout
        self._state[0, lay.col_ext : lay.col_ext + lay.n] = finite_array("force", force, (lay.n,))

    # ------------------------------------------------------------------ scripted controllers
    def controller_state(self) -> dict[str, Any]:
        """The latest full state as an ``info`` dict (a fresh copy), for scripted controllers.

        Same keys and values as the ``info`` returned by the last ``reset`` or ``step``.
        """
        if self._info is None:
            raise RuntimeError("call reset() before controller_state()")
        info = self._config.row_info(self._state[0], self._config.dt)[0]
        if self._parameters is not None:
            info["parameters"] = dict(self._parameters)
        return info

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if self._pending is not None:
            self._config, self._parameters = self._pending
            self._pending = None
        c = self._config
        parsed = c.reset_options(options)  # raises before seeding or drawing
        super().reset(seed=seed)
        if self._randomizer.active:
            drawn = self._randomizer.draw(self.np_random)
            self._model[0] = self._randomizer.model_row(drawn)
            self._parameters = drawn
        c.sample_reset(self.np_random, parsed, self._state[0])
        c.reset_rows(self._state, self._obs, self._active, self._model)
        info, _ = c.row_info(self._state[0], c.dt)
        if self._parameters is not None:
            info["parameters"] = dict(self._parameters)
        self._info = info
        self._done = False
        if self.render_mode is not None:
            self._render_reset(info)
            if self.render_mode == "human":
                self.render()
        return self._obs[0].copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._done or self._info is None:
            raise RuntimeError(
                "step() after the episode ended (terminated or truncated): call reset() first"
                if self._done
                else "call reset() before step()"
            )
        buffer = self._action
        if type(action) is not np.ndarray or action.shape != buffer.shape[1:]:
            action = self._coerce_action(action)
        buffer[0] = action
        c = self._config
        args = c.step_args(self._state, buffer, self._obs, self._active, self._model, self._out)
        if c.task_step_serial(*args) >= 0:
            raise ValueError(f"action must be finite, got {action!r}")
        info, v = c.row_info(self._state[0], c.dt)
        if self._parameters is not None:
            info["parameters"] = dict(self._parameters)
        self._info = info
        terminated = v[self._col_terminated] != 0.0
        truncated = v[self._col_truncated] != 0.0
        self._done = terminated or truncated
        if self._renderer is not None:
            self._renderer.record(info["g"])
            if self.render_mode == "human":
                self.render()
        return self._obs[0].copy(), v[self._col_reward], terminated, truncated, info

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
        """The group's renderer (:data:`releq_gym.envs.rendering.RENDERERS`); the registered
        environments override it with their own drawing sizes."""
        from .rendering import RENDERERS

        assert self.render_mode is not None  # a renderer is made only when rendering
        return RENDERERS[self._config.code](self.render_mode, self.metadata["render_fps"])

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
        info = (
            self._info
            if self._info is not None
            else self._config.row_info(self._state[0], self.dt)[0]
        )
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
