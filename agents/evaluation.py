"""The one evaluation loop used by every agent, its task metrics, and the seed scheme.

Every agent -- zero, random, scripted, MPC, or a Stable-Baselines3 model through
:class:`agents.loading.SB3Agent` -- is run by :func:`run_episode` on a single
(un-normalised, unwrapped-reward) environment from ``gym.make``; returns are therefore always
**raw** returns of the environment's documented reward.

Seed scheme (disjoint by construction)
--------------------------------------
* Training: a training run with seed ``s`` seeds its ``n_envs`` sub-environments with
  ``s + rank``; :func:`check_training_seed` requires ``0 <= s`` and ``s + n_envs <= 5_000``.
* Validation (periodic evaluation during training, Optuna trials): episode ``k`` uses seed
  ``5_000 + k`` (:func:`validation_seeds`), ``k < 5_000``.
* Test (``releq evaluate``, the benchmark): evaluation seed ``S`` and episode ``k`` use
  ``10_000 + 1_000 * S + k`` (:func:`evaluation_seeds`), ``S >= 0``, ``k < 1_000``.

So no test episode starts from a seed any training or validation episode used, and model
selection during training never sees test seeds.

Metrics (one dict per episode, :data:`METRIC_DOCS`)
---------------------------------------------------
Time is the environment's ``info["t"]``; ``u`` is the applied force ``info["force"]``; speed
quantities come from ``info["speed"]`` and ``info["target_speed"]``. ``final_*`` values are read
after the last step; ``mean_*`` values are time averages over the steps of the episode.
The speed tolerance of ``time_to_target`` is :data:`SPEED_TOLERANCE` (absolute, in speed units)
unless the caller passes another.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

__all__ = [
    "Agent",
    "METRIC_DOCS",
    "SPEED_TOLERANCE",
    "SATURATION_TOLERANCE",
    "TRAIN_SEED_LIMIT",
    "VALIDATION_SEED_BASE",
    "EVALUATION_SEED_BASE",
    "EvaluationResult",
    "check_training_seed",
    "validation_seeds",
    "evaluation_seeds",
    "run_episode",
    "evaluate",
    "summarize",
]

#: Absolute speed tolerance of ``time_to_target``: ``|speed - target_speed| <= SPEED_TOLERANCE``.
SPEED_TOLERANCE: float = 1e-2
#: A force component counts as saturated when ``|u_i| >= (1 - SATURATION_TOLERANCE) * max_force``.
SATURATION_TOLERANCE: float = 1e-6
#: Training seeds ``s + rank`` must stay below this bound.
TRAIN_SEED_LIMIT: int = 5_000
#: First seed of the validation episodes (periodic evaluation during training, tuning).
VALIDATION_SEED_BASE: int = 5_000
#: First seed of the test episodes (``releq evaluate``, benchmark).
EVALUATION_SEED_BASE: int = 10_000
_EPISODES_PER_EVAL_SEED = 1_000

#: Name -> meaning of every per-episode metric.
METRIC_DOCS: dict[str, str] = {
    "return": "sum of the environment's raw rewards over the episode",
    "length": "number of steps",
    "duration": "simulated time of the episode (time units)",
    "diverged": "1 if the episode ended by divergence (info['diverged']), else 0",
    "final_speed_error": "|speed - target_speed| after the last step",
    "time_to_target": (
        "first time from which |speed - target_speed| <= tolerance holds until the end "
        "(0 if it holds from reset; inf if it does not hold at the last step)"
    ),
    "final_transverse_velocity": "|xi - speed xi_re| after the last step",
    "mean_transverse_velocity": "time average of |xi - speed xi_re| over the steps",
    "final_pose_error": "Euclidean norm of the transverse pose error after the last step",
    "mean_pose_error": "time average of the pose-error norm over the steps",
    "control_effort": "integral of |u|^2 dt (u the applied force, zero-order hold)",
    "peak_force": "max over steps of max_i |u_i| (same units as max_force)",
    "saturation_fraction": "fraction of steps at which some |u_i| >= (1 - 1e-6) max_force",
    "wall_per_time_unit": "wall seconds (agent + environment) per simulated time unit",
    "agent_wall_per_time_unit": "wall seconds spent in agent.act per simulated time unit",
}


@runtime_checkable
class Agent(Protocol):
    """The interface every agent implements."""

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode from the environment's first observation and info."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Return the action for the current observation and info."""


# --------------------------------------------------------------------------------------- seeds
def check_training_seed(seed: int, n_envs: int = 1) -> None:
    """Raise ``ValueError`` unless training seeds ``seed .. seed + n_envs - 1`` are in range.

    Args:
        seed: The training run's seed.
        n_envs: Number of sub-environments (seeded ``seed + rank``).
    """
    if seed < 0 or seed + n_envs > TRAIN_SEED_LIMIT:
        raise ValueError(
            f"training seed {seed} with n_envs={n_envs} leaves the training range "
            f"[0, {TRAIN_SEED_LIMIT}) (seeds above it are reserved for evaluation)"
        )


def validation_seeds(episodes: int) -> list[int]:
    """Seeds of the validation episodes used during training and tuning.

    Args:
        episodes: Number of episodes.

    Returns:
        ``[5_000, 5_001, ...]``.
    """
    if not 0 < episodes <= EVALUATION_SEED_BASE - VALIDATION_SEED_BASE:
        raise ValueError(f"episodes must be in [1, 5000], got {episodes}")
    return [VALIDATION_SEED_BASE + k for k in range(episodes)]


def evaluation_seeds(seed: int, episodes: int) -> list[int]:
    """Seeds of the test episodes for evaluation seed ``seed``.

    Args:
        seed: Evaluation seed ``S >= 0``.
        episodes: Number of episodes ``K <= 1000``.

    Returns:
        ``[10_000 + 1_000 S + k for k < K]``.
    """
    if seed < 0:
        raise ValueError(f"evaluation seed must be >= 0, got {seed}")
    if not 0 < episodes <= _EPISODES_PER_EVAL_SEED:
        raise ValueError(f"episodes must be in [1, {_EPISODES_PER_EVAL_SEED}], got {episodes}")
    base = EVALUATION_SEED_BASE + _EPISODES_PER_EVAL_SEED * seed
    return [base + k for k in range(episodes)]


# ------------------------------------------------------------------------------------ episodes
def _attr(env: gym.Env, name: str) -> Any:
    return getattr(env.unwrapped, name, None)


def run_episode(
    env: gym.Env,
    agent: Agent,
    seed: int | None,
    options: Mapping[str, Any] | None = None,
    speed_tolerance: float = SPEED_TOLERANCE,
) -> dict[str, float]:
    """Run one episode of ``agent`` in ``env`` and compute its metrics.

    Task metrics need the environment contract's ``info`` keys (``speed``, ``target_speed``,
    ``force``, ``transverse_velocity``, ``pose_error``, ``t``) and the unwrapped attributes
    ``dt`` and ``max_force``; for other environments they are ``nan`` and only ``return``,
    ``length`` and the wall-time figures are meaningful.

    Args:
        env: A single environment (typically from ``gym.make``), not normalised.
        agent: Any object with ``reset(obs, info)`` and ``act(obs, info)``. If it also has
            ``episode_metrics()`` or an ``episode_stats`` mapping (counters since the last
            ``reset``), their numeric values are added with the prefix ``agent_`` (e.g. the MPC
            agent's ``n_failures`` and ``solve_seconds_mean``).
        seed: Seed passed to ``env.reset``.
        options: Options passed to ``env.reset``.
        speed_tolerance: Tolerance of ``time_to_target``.

    Returns:
        A dict of floats, keys as in :data:`METRIC_DOCS` plus ``seed``.
    """
    obs, info = env.reset(seed=seed, options=dict(options) if options else None)
    agent.reset(obs, info)
    dt = _attr(env, "dt")
    max_force = _attr(env, "max_force")
    task = "speed" in info and "target_speed" in info
    t_start = float(info.get("t", 0.0))

    def speed_error(i: Mapping[str, Any]) -> float:
        return abs(float(i["speed"]) - float(i["target_speed"]))

    total_return = 0.0
    steps = 0
    agent_seconds = 0.0
    effort = 0.0
    peak = 0.0
    saturated_steps = 0
    transverse_sum = 0.0
    pose_sum = 0.0
    time_sum = 0.0
    # time_to_target: the time after the last step that violated the tolerance
    t_enter = t_start if (task and speed_error(info) <= speed_tolerance) else math.inf
    t_prev = t_start
    wall_start = time.perf_counter()
    terminated = truncated = False
    while not (terminated or truncated):
        a0 = time.perf_counter()
        action = agent.act(obs, info)
        agent_seconds += time.perf_counter() - a0
        obs, reward, terminated, truncated, info = env.step(action)
        total_return += float(reward)
        steps += 1
        if task:
            t_now = float(info["t"])
            step_dt = t_now - t_prev if dt is None else float(dt)
            t_prev = t_now
            u = np.asarray(info["force"], dtype=np.float64)
            effort += float(u @ u) * step_dt
            u_max = float(np.max(np.abs(u))) if u.size else 0.0
            peak = max(peak, u_max)
            if max_force is not None and u_max >= (1.0 - SATURATION_TOLERANCE) * float(max_force):
                saturated_steps += 1
            transverse_sum += float(info["transverse_velocity"]) * step_dt
            pose_sum += float(np.linalg.norm(info["pose_error"])) * step_dt
            time_sum += step_dt
            if speed_error(info) > speed_tolerance:
                t_enter = math.inf
            elif math.isinf(t_enter):
                t_enter = t_now - t_start
    wall = time.perf_counter() - wall_start
    nan = math.nan
    if task:
        duration = float(info["t"]) - t_start
        metrics = {
            "final_speed_error": speed_error(info),
            "time_to_target": t_enter,
            "final_transverse_velocity": float(info["transverse_velocity"]),
            "mean_transverse_velocity": transverse_sum / time_sum if time_sum else nan,
            "final_pose_error": float(np.linalg.norm(info["pose_error"])),
            "mean_pose_error": pose_sum / time_sum if time_sum else nan,
            "control_effort": effort,
            "peak_force": peak,
            "saturation_fraction": saturated_steps / steps if steps else nan,
            "diverged": float(bool(info.get("diverged", False))),
        }
    else:
        duration = steps * float(dt) if dt is not None else float(steps)
        metrics = {k: nan for k in METRIC_DOCS if k not in ("return", "length", "duration")}
        metrics["diverged"] = float(bool(terminated))
    result: dict[str, float] = {
        "seed": float(seed) if seed is not None else nan,
        "return": total_return,
        "length": float(steps),
        "duration": duration,
        **metrics,
        "wall_per_time_unit": wall / duration if duration > 0 else nan,
        "agent_wall_per_time_unit": agent_seconds / duration if duration > 0 else nan,
    }
    extra = getattr(agent, "episode_metrics", None)
    if extra is None:
        extra = getattr(agent, "episode_stats", None)
    if callable(extra):
        extra = extra()
    if isinstance(extra, Mapping):
        for key, value in extra.items():
            if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
                value, bool
            ):
                result[f"agent_{key}"] = float(value)
    return result


@dataclass
class EvaluationResult:
    """Per-episode metrics of one evaluation.

    Attributes:
        agent: Name of the agent.
        env_id: Environment id.
        episodes: One metrics dict per episode, in seed order.
        env_kwargs: Keyword arguments the environment was made with.
        agent_info: What the agent reports about itself (``agent.describe()``, if it has one):
            for a trained model the model file, the statistics used (``normalization``: the
            ``VecNormalize`` file, or ``None`` for raw observations) and the env it was trained on.
    """

    agent: str
    env_id: str
    episodes: list[dict[str, float]] = field(default_factory=list)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    agent_info: dict[str, Any] = field(default_factory=dict)

    def column(self, key: str) -> np.ndarray:
        """Return one metric over the episodes as an array."""
        return np.array([e.get(key, math.nan) for e in self.episodes], dtype=np.float64)

    def summary(self) -> dict[str, float]:
        """Mean return and the median of every other metric over the episodes."""
        return summarize(self.episodes)


def summarize(episodes: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Mean return (and its std) and the median of every other metric over episodes.

    Args:
        episodes: Per-episode metric dicts from :func:`run_episode`.

    Returns:
        ``{"return_mean", "return_std", "<metric>_median", ...}``.
    """
    if not episodes:
        return {}
    keys = [k for k in episodes[0] if k != "seed"]
    out: dict[str, float] = {}
    for key in keys:
        values = np.array([e.get(key, math.nan) for e in episodes], dtype=np.float64)
        if key == "return":
            out["return_mean"] = float(np.mean(values))
            out["return_std"] = float(np.std(values))
        elif np.all(np.isnan(values)):
            out[f"{key}_median"] = math.nan
        else:
            out[f"{key}_median"] = float(np.median(values[~np.isnan(values)]))
    return out


def evaluate(
    env: gym.Env,
    agent: Agent,
    seeds: Iterable[int],
    *,
    agent_name: str = "agent",
    env_id: str = "",
    options: Mapping[str, Any] | None = None,
    speed_tolerance: float = SPEED_TOLERANCE,
    progress: Callable[[int, dict[str, float]], None] | None = None,
) -> EvaluationResult:
    """Run ``agent`` for one episode per seed.

    Args:
        env: The environment (reset with each seed in turn).
        agent: The agent.
        seeds: Episode seeds, e.g. :func:`evaluation_seeds` or :func:`validation_seeds`.
        agent_name: Name recorded in the result.
        env_id: Environment id recorded in the result.
        options: ``reset`` options applied to every episode.
        speed_tolerance: Tolerance of ``time_to_target``.
        progress: Called as ``progress(k, metrics)`` after episode ``k``.

    Returns:
        The per-episode metrics.

    Before the first episode the environment is reset and stepped once with zero action (a
    warm-up for compiled kernels); every episode then starts from ``env.reset(seed=seed)``.
    """
    describe = getattr(agent, "describe", None)
    result = EvaluationResult(
        agent=agent_name,
        env_id=env_id or _env_id(env),
        agent_info=dict(describe()) if callable(describe) else {},
    )
    seeds = list(seeds)
    if seeds:
        _warm_up(env, seeds[0], options)
    for k, seed in enumerate(seeds):
        metrics = run_episode(env, agent, seed, options=options, speed_tolerance=speed_tolerance)
        result.episodes.append(metrics)
        if progress is not None:
            progress(k, metrics)
    return result


def _warm_up(env: gym.Env, seed: int, options: Mapping[str, Any] | None) -> None:
    """One reset and one zero-action step, so that compiling kernels (numba) on first use is not
    charged to the first episode's ``wall_per_time_unit``. Episodes reset with their own seed
    afterwards, so the results do not depend on it."""
    env.reset(seed=seed, options=dict(options) if options else None)
    space = env.action_space
    if isinstance(space, gym.spaces.Box):
        env.step(np.zeros(space.shape, dtype=space.dtype))


def _env_id(env: gym.Env) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(env.unwrapped).__name__
