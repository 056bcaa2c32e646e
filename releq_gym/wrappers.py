"""Perturbation wrappers: the world is not the model (measurement noise, actuator noise and delay,
external disturbances).

Each wrapper is a :class:`gymnasium.Wrapper` around a single releq_gym environment (``gym.make``
of a registered id, or any :class:`~releq_gym.envs.ReleqEnv`), is off by default (every size 0:
observations, rewards and infos are those of the bare environment, bit for bit), and draws its
random numbers from a generator of its own:

* ``reset(seed=s)`` reseeds it with ``numpy.random.SeedSequence([s, tag])`` (``tag`` one constant
  per wrapper class), so a seeded episode is reproducible and stacked wrappers draw independent
  streams; ``reset()`` without a seed continues the current stream (the first one is seeded from
  fresh OS entropy, as Gymnasium's ``np_random``).
* The environment's own ``np_random`` is never touched: the initial states are those of the bare
  environment for the same reset seeds.
* The noise of a step is ``size * z`` with ``z`` drawn whatever the size, so episodes with the same
  seed and different sizes see the same ``z`` (common random numbers across a grid of sizes).

Units
-----
* :class:`ObservationNoise` -- standard deviations per group of observation components, in the
  units of the components: ``xi`` (body velocity, the algebra coordinates), ``target`` (speed
  units), ``phase`` (the dimensionless clock ``cos, sin``), ``pose`` (the transverse pose error:
  radians for angles, length units for the planar body's lateral offset).
* :class:`ActionNoise` -- standard deviation in action units (``[-1, 1]`` is ``+-max_force``).
* :class:`ActionDelay` -- a whole number of control steps.
* :class:`ExternalDisturbance` -- force units (the units of ``max_force``; torques for the
  satellite), and force units per square-root time unit for the random walk; on the input
  channels (matched) or on the whole body (any direction, e.g. the unmatched one along
  ``I xi_re``).
* :class:`RandomizedParameters` -- relative half-widths (dimensionless) per physical keyword.
* The control step is the environments' keyword ``steps_per_period`` (``dt = 2 pi /
  steps_per_period``), not a wrapper.

What the agents see
-------------------
The learned agents read the observation; the scripted and MPC agents read the measured state in
``info`` (``info["g"]``, ``info["xi"]``, given to ``act(obs, info)`` by the evaluation loop).
"Observation noise" is noise on what an agent measures, so :class:`ObservationNoise` perturbs both:
the observation and, with ``perturb_info=True`` (default), the measurement keys ``info["xi"]`` and
``info["g"]`` (see the class for the exact formulas). It does not change ``info["speed"]``,
``info["target_speed"]``, ``info["t"]``, ``info["force"]``, ``info["pose_error"]`` and the cost
terms: these are the true values, from which the evaluation loop computes its metrics. Agents that
read ``env.unwrapped.controller_state()`` directly (:class:`agents.speed_control.SpeedControlPolicy`
for SB3's ``evaluate_policy``) bypass every wrapper and see the exact state.

The layout of the observation is the environment's ``observation_layout`` (``xi = obs[0:n]``,
``target = obs[n]``, ``phase = obs[n+1:n+3]``, ``pose = obs[n+3:]`` with
``n = env.unwrapped.system.n``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from .envs.randomize import draw_parameters, parameter_widths
from .validation import ArgumentTypeError, finite_array, integer, nonnegative

__all__ = [
    "OBSERVATION_GROUPS",
    "ActionDelay",
    "ActionNoise",
    "ExternalDisturbance",
    "ObservationNoise",
    "RandomizedParameters",
    "observation_layout",
    "observation_noise_stds",
    "physical_parameters",
]

#: The groups of observation components :class:`ObservationNoise` perturbs.
OBSERVATION_GROUPS: tuple[str, ...] = ("xi", "target", "phase", "pose")

_TAGS = {
    "ObservationNoise": 0x0B5,
    "ActionNoise": 0xAC7,
    "ActionDelay": 0xDE1,
    "Disturbance": 0xD15,
    "Parameters": 0x9A2,
}


def observation_layout(env: gym.Env[Any, Any]) -> dict[str, slice]:
    """The slices of the observation groups of a releq_gym environment.

    The environment's own ``observation_layout`` when it has one, else ``xi = [0, n)``,
    ``target = [n, n + 1)``, ``phase = [n + 1, n + 3)``, ``pose = [n + 3, 2 n + 2)`` with
    ``n = env.unwrapped.system.n``.

    Raises:
        TypeError: If ``env`` is not a releq_gym environment (no ``system`` or a non-flat Box
            observation space whose size is not ``2 n + 2``).
    """
    base = env.unwrapped
    system = getattr(base, "system", None)
    n = getattr(system, "n", None)
    space = env.observation_space
    if not isinstance(n, int) or not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise TypeError(
            f"env must be a releq_gym environment (a system and a flat Box observation), got {env}"
        )
    if space.shape[0] != 2 * n + 2:
        raise TypeError(
            f"env's observation has {space.shape[0]} components, expected 2 n + 2 = {2 * n + 2}"
        )
    own = getattr(base, "observation_layout", None)
    if isinstance(own, Mapping) and all(isinstance(own.get(g), slice) for g in OBSERVATION_GROUPS):
        return {g: own[g] for g in OBSERVATION_GROUPS}
    return {
        "xi": slice(0, n),
        "target": slice(n, n + 1),
        "phase": slice(n + 1, n + 3),
        "pose": slice(n + 3, 2 * n + 2),
    }


class _Perturbation(gym.Wrapper[Any, Any, Any, Any]):
    """Common seeding: a generator of the wrapper's own, reseeded by ``reset(seed=...)``."""

    _tag: int = 0

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self._rng: np.random.Generator | None = None

    @property
    def rng(self) -> np.random.Generator:
        """The wrapper's generator (created from OS entropy on first use if never seeded)."""
        if self._rng is None:
            self._rng = np.random.default_rng()
        return self._rng

    def _reseed(self, seed: int | None) -> None:
        if seed is not None:
            self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), self._tag]))


def _std(name: str, value: Any) -> float:
    """A standard deviation: a finite number >= 0, the error naming ``name``."""
    return nonnegative(name, value)


class ObservationNoise(_Perturbation):
    """Gaussian measurement noise on the observation and on the measured state in ``info``.

    Args:
        env: A single releq_gym environment.
        xi: Standard deviation of the noise on each velocity component (velocity units).
        target: On the observed target speed (speed units; observation only).
        phase: On the two phase-clock components (dimensionless; observation only).
        pose: On each transverse pose-error component (radians / length units) and on the
            measured configuration.
        perturb_info: Also perturb ``info["xi"]`` and ``info["g"]`` (what the scripted and MPC
            agents measure). Default ``True``.

    At every reset and step, with ``z ~ N(0, I)`` of the observation's size and ``zeta ~ N(0,
    I_n)`` (``n`` the algebra dimension), drawn in this order:

    * ``obs[group] += std[group] * z[group]``, then clipped into the observation space;
    * ``info["xi"] = xi + std_xi * z[xi]`` (the same ``z`` as the observation, not clipped);
    * ``obs[pose] += std_pose * zeta[T]`` and ``info["g"] = g exp(std_pose * zeta)``, with ``T``
      the coordinates other than ``xi_re``'s axis ``j = argmax |xi_re|`` (for ``xi_re = e_j``, the
      pose error of ``g exp(s zeta)`` is that of ``g`` plus ``s zeta[T]`` to first order near the
      reference: the observation and the measured configuration carry the same error).

    A group whose standard deviation is 0 is left exactly as the environment returns it.

    Raises:
        ValueError: If a standard deviation is negative or not finite (naming it).
    """

    _tag = _TAGS["ObservationNoise"]

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        xi: float = 0.0,
        target: float = 0.0,
        phase: float = 0.0,
        pose: float = 0.0,
        perturb_info: bool = True,
    ) -> None:
        super().__init__(env)
        self.std = {
            "xi": _std("xi", xi),
            "target": _std("target", target),
            "phase": _std("phase", phase),
            "pose": _std("pose", pose),
        }
        if not isinstance(perturb_info, bool):
            raise ArgumentTypeError(f"perturb_info must be a bool, got {perturb_info!r}")
        self.perturb_info = perturb_info
        self.layout = observation_layout(env)
        system = env.unwrapped.system  # type: ignore[attr-defined]
        self._group = system.group
        self._n = int(system.n)
        axis = int(np.argmax(np.abs(np.asarray(system.xi_re, dtype=float))))
        self._transverse = np.array([i for i in range(self._n) if i != axis], dtype=np.intp)
        space = env.observation_space
        assert isinstance(space, gym.spaces.Box)
        self._low = space.low
        self._high = space.high

    def _perturb(self, obs: np.ndarray, info: dict[str, Any]) -> tuple[np.ndarray, dict[str, Any]]:
        rng = self.rng
        z = rng.standard_normal((obs.shape[0],))
        zeta = rng.standard_normal((self._n,))
        std = self.std
        if not any(std.values()):
            return obs, info
        noisy = obs.astype(np.float64)
        for group in ("xi", "target", "phase"):
            if std[group] > 0.0:
                part = self.layout[group]
                noisy[part] += std[group] * z[part]
        if std["pose"] > 0.0:
            noisy[self.layout["pose"]] += std["pose"] * zeta[self._transverse]
        noisy = np.clip(noisy, self._low, self._high).astype(obs.dtype)
        if self.perturb_info:
            info = dict(info)
            if std["xi"] > 0.0 and "xi" in info:
                info["xi"] = np.asarray(info["xi"], dtype=float) + std["xi"] * z[self.layout["xi"]]
            if std["pose"] > 0.0 and "g" in info:
                info["g"] = self._group.mul_exp(
                    np.asarray(info["g"], dtype=float), std["pose"] * zeta
                )
        return noisy, info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._reseed(seed)
        return self._perturb(np.asarray(obs), info)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = self._perturb(np.asarray(obs), info)
        return obs, reward, terminated, truncated, info


def _action_shape(env: gym.Env[Any, Any]) -> tuple[int, ...]:
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"env must have a Box action space, got {space}")
    return tuple(space.shape)


class ActionNoise(_Perturbation):
    """Gaussian actuator noise: the environment receives ``clip(action + std * z, -1, 1)``.

    Args:
        env: A single environment with a ``Box(-1, 1)`` action space.
        std: Standard deviation in action units (``1`` is ``max_force``), ``z ~ N(0, I)`` per
            step. ``0`` (default) passes the action through unchanged.

    ``info["force"]`` is, as always, the force the environment applied (the noisy one).

    Raises:
        ValueError: If ``std`` is negative or not finite.
    """

    _tag = _TAGS["ActionNoise"]

    def __init__(self, env: gym.Env[Any, Any], std: float = 0.0) -> None:
        super().__init__(env)
        self.std = _std("std", std)
        self._shape = _action_shape(env)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        out = self.env.reset(seed=seed, options=options)
        self._reseed(seed)
        return out

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        z = self.rng.standard_normal(self._shape)
        if self.std > 0.0:
            action = np.clip(np.asarray(action, dtype=np.float64) + self.std * z, -1.0, 1.0)
        return self.env.step(action)


class ActionDelay(_Perturbation):
    """The action chosen at step ``t`` is applied at step ``t + steps`` (a FIFO of ``steps``).

    Args:
        env: A single environment with a Box action space.
        steps: The delay in control steps (an integer ``>= 0``; ``0``, the default, passes the
            action through). The first ``steps`` steps of an episode apply zero actions.

    Raises:
        TypeError: If ``steps`` is not an integer (a bool or a float is refused).
        ValueError: If ``steps`` is negative.
    """

    _tag = _TAGS["ActionDelay"]

    def __init__(self, env: gym.Env[Any, Any], steps: int = 0) -> None:
        super().__init__(env)
        self.steps = integer("steps", steps, minimum=0)
        self._shape = _action_shape(env)
        self._queue: deque[np.ndarray] = deque()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        out = self.env.reset(seed=seed, options=options)
        self._reseed(seed)
        zero = np.zeros(self._shape, dtype=np.float32)
        self._queue = deque(zero.copy() for _ in range(self.steps))
        return out

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self.steps == 0:
            return self.env.step(action)
        self._queue.append(np.array(action, dtype=np.float32, copy=True))
        return self.env.step(self._queue.popleft())


class ExternalDisturbance(_Perturbation):
    """An external force, constant or a random walk, on the input channels or on the whole body.

    ``channels="inputs"`` (default): the environment receives ``action + d / max_force``
    (``max_force`` of the unwrapped env) and clips it to ``[-1, 1]`` as every action: the
    disturbance ``d`` (force units, one component per input ``b_i``) acts through the input
    forces, i.e. it is a *matched* disturbance, and the total force never exceeds the bound.

    ``channels="body"``: ``d`` is a generalized body force of ``n`` components (torques about and
    forces along the body axes of ``env.unwrapped.system``, in the dual basis), held on the
    system through :meth:`releq_gym.envs.ReleqEnv.set_external_force` and added to the input
    force outside the bound: any direction, also one no input can push. ``direction="unmatched"``
    takes ``+-I xi_re / |I xi_re|`` (sign drawn per episode): a push or drag along the relative
    equilibrium's own direction, outside the span of the input forces (Assumption 2 makes
    ``xi_re`` independent of the ``b_i = I^-1 f_i``), i.e. straight at the speed the task
    controls.

    Per episode, at reset:

    * ``d_0 = magnitude * direction`` with ``direction`` the given unit vector, or, when
      ``direction`` is ``None`` (default), a uniformly random unit vector of ``R^m`` (``R^n`` for
      the body) drawn from the wrapper's generator;
    * then at every step ``d_{k+1} = d_k + walk_std * sqrt(dt) * z_k``, ``z_k ~ N(0, I)``
      (a Brownian force; ``walk_std = 0``: a constant one).

    ``info["disturbance"]`` is the ``d`` of the step (present when the wrapper is active);
    ``info["force"]`` stays the input force the environment applied (for ``"inputs"``: agent plus
    disturbance, after the clip).

    Args:
        env: A single releq_gym environment (needs ``max_force`` and ``dt``; for ``"body"``
            ``system`` and ``set_external_force``).
        magnitude: ``|d_0|`` in force units (``>= 0``).
        direction: Unit direction of ``d_0`` (length ``m``, or ``n`` for ``"body"``; normalised
            here), ``"unmatched"`` (``"body"`` only), or ``None``.
        walk_std: Random-walk intensity in force units per ``sqrt(time unit)`` (``>= 0``).
        channels: ``"inputs"`` or ``"body"``.

    Raises:
        ValueError: For a negative or non-finite ``magnitude`` / ``walk_std``, an unknown
            ``channels``, or a zero or non-finite ``direction`` of the wrong length.
    """

    _tag = _TAGS["Disturbance"]

    def __init__(
        self,
        env: gym.Env[Any, Any],
        magnitude: float = 0.0,
        *,
        direction: Sequence[float] | str | None = None,
        walk_std: float = 0.0,
        channels: str = "inputs",
    ) -> None:
        super().__init__(env)
        self.magnitude = nonnegative("magnitude", magnitude)
        self.walk_std = nonnegative("walk_std", walk_std)
        if channels not in ("inputs", "body"):
            raise ValueError(f"channels must be 'inputs' or 'body', got {channels!r}")
        self.channels = channels
        base = env.unwrapped
        self.max_force = float(base.max_force)  # type: ignore[attr-defined]
        self.dt = float(base.dt)  # type: ignore[attr-defined]
        self._unmatched: np.ndarray | None = None
        if channels == "body":
            system = getattr(base, "system", None)
            if system is None or not hasattr(base, "set_external_force"):
                raise TypeError(
                    f"channels='body' needs a releq_gym environment (set_external_force), got {env}"
                )
            self._shape: tuple[int, ...] = (int(system.n),)
            momentum = np.asarray(system.inertia, dtype=float) @ np.asarray(system.xi_re)
            self._unmatched = momentum / float(np.linalg.norm(momentum))
        else:
            self._shape = _action_shape(env)
        self.direction: np.ndarray | None = None
        self._use_unmatched = False
        if isinstance(direction, str):
            if direction != "unmatched" or channels != "body":
                raise ValueError(
                    "direction must be a vector, None, or 'unmatched' (with channels='body'), "
                    f"got {direction!r}"
                )
            self._use_unmatched = True
        elif direction is not None:
            d = finite_array("direction", direction, self._shape)
            norm = float(np.linalg.norm(d))
            if norm == 0.0:
                raise ValueError(f"direction must be a non-zero vector, got {direction!r}")
            self.direction = d / norm
        self.force = np.zeros(self._shape)

    @property
    def active(self) -> bool:
        """Whether the wrapper changes anything (a non-zero magnitude or walk)."""
        return self.magnitude > 0.0 or self.walk_std > 0.0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._reseed(seed)
        u = self.rng.standard_normal(self._shape)
        if self._use_unmatched:
            assert self._unmatched is not None
            unit = self._unmatched if u[0] >= 0.0 else -self._unmatched
        elif self.direction is not None:
            unit = self.direction
        else:
            norm = float(np.linalg.norm(u))
            unit = u / norm if norm > 0.0 else np.eye(self._shape[0])[0]
        self.force = self.magnitude * unit
        if self.active:
            info = dict(info)
            info["disturbance"] = np.zeros(self._shape)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        z = self.rng.standard_normal(self._shape)
        d = self.force
        if not self.active:
            return self.env.step(action)
        if self.channels == "body":
            self.env.unwrapped.set_external_force(d)  # type: ignore[attr-defined]
        else:
            action = np.asarray(action, dtype=np.float64) + d / self.max_force
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        info["disturbance"] = d.copy()
        if self.walk_std > 0.0:
            self.force = d + self.walk_std * math.sqrt(self.dt) * z
        return obs, reward, terminated, truncated, info


def observation_noise_stds(size: float, groups: Mapping[str, float]) -> dict[str, float]:
    """``{group: size * weight}`` for :class:`ObservationNoise` (the battery's scaling).

    Raises:
        ValueError: For a group not in :data:`OBSERVATION_GROUPS` or a bad weight.
    """
    out: dict[str, float] = {}
    for group, weight in groups.items():
        if group not in OBSERVATION_GROUPS:
            raise ValueError(
                f"observation noise group {group!r} unknown; known: {', '.join(OBSERVATION_GROUPS)}"
            )
        out[group] = nonnegative("size", size) * nonnegative(f"groups[{group!r}]", weight)
    return out


def physical_parameters(env: gym.Env[Any, Any]) -> dict[str, Any]:
    """The nominal physical keywords of a releq_gym environment (``env.unwrapped.
    physical_parameters``: ``mass``, ``inertia``, ``arm`` of the planar body, ...).

    Raises:
        TypeError: If the environment has none.
    """
    values = getattr(env.unwrapped, "physical_parameters", None)
    if not isinstance(values, Mapping) or not hasattr(env.unwrapped, "set_parameters"):
        raise TypeError(
            f"env must be a releq_gym environment with physical parameters "
            f"(physical_parameters and set_parameters), got {env}"
        )
    return {k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in values.items()}


class RandomizedParameters(_Perturbation):
    """Per-episode physical parameters (domain randomisation) on a single environment.

    For each physical keyword ``p`` with a relative half-width ``w_p`` in ``widths``, every reset
    draws ``p_true = p_nominal * (1 + w_p u)``, ``u ~ U(-1, 1)`` (one ``u`` per component of a
    tuple, in the order of ``widths``), from the wrapper's generator and simulates them through
    the environment's ``set_parameters(**drawn)`` before resetting it. ``env.unwrapped.system``
    stays the nominal system (the model the scripted and MPC agents use); ``info["parameters"]``
    holds the simulated values of the episode.

    All widths 0 (the default): ``set_parameters`` is never called and nothing changes. The
    environments' ``randomize`` keyword draws the same kind of parameters inside the compiled
    step, from the environment's own ``np_random`` and per sub-environment in the vector
    environment (:mod:`releq_gym.envs.randomize`); this wrapper keeps its own generator.

    Args:
        env: A single releq_gym environment (with ``physical_parameters`` / ``set_parameters``).
        widths: ``{keyword: relative half-width in [0, 1)}``.

    Raises:
        ValueError: For a keyword that is not a physical parameter of the environment, or a
            width that is negative, not finite or ``>= 1``.
        TypeError: If the environment has no physical parameters.
    """

    _tag = _TAGS["Parameters"]

    def __init__(self, env: gym.Env[Any, Any], widths: Mapping[str, float] | None = None) -> None:
        super().__init__(env)
        physical = physical_parameters(env)
        name_of_env = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
        self.widths: dict[str, float] = parameter_widths(
            dict(widths or {}), physical, name_of_env, where="widths"
        )
        self.nominal = {name: physical[name] for name in self.widths}
        self.parameters: dict[str, Any] = dict(self.nominal)

    @property
    def active(self) -> bool:
        """Whether some width is positive."""
        return any(self.widths.values())

    def _draw(self) -> dict[str, Any]:
        return draw_parameters(self.rng, self.nominal, self.widths)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        if not self.active:
            return self.env.reset(seed=seed, options=options)
        self._reseed(seed)
        self.parameters = self._draw()
        self.env.unwrapped.set_parameters(**self.parameters)  # type: ignore[attr-defined]
        return self.env.reset(seed=seed, options=options)
