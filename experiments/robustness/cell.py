"""One cell of the battery: make the (perturbed) environment, build the agent, run the one
evaluation loop, write the cell's result file atomically.

:func:`execute_cell` reads nothing but its :class:`~experiments.robustness.config.CellSpec` and
writes nothing but ``<out>/cells/<env id>/<agent>/<kind>_<size>.json`` (last, atomically): a cell
that dies midway leaves no file and is simply run again on the next invocation.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.env_factory import make_eval_env
from agents.evaluation import evaluate, evaluation_seeds
from agents.io import atomic_write_text
from agents.registry import make_agent

from .config import CellSpec

__all__ = ["execute_cell", "make_cell_env", "run_cell", "success"]


def make_cell_env(spec: CellSpec) -> gym.Env[Any, Any]:
    """The evaluation environment of a cell: ``gym.make`` with the battery's keywords, wrapped in
    the cell's perturbation (:mod:`releq_gym.wrappers`).

    A ``steps_per_period`` cell of ``k`` steps also sets ``substeps = ceil(64 s / k)`` (``s`` the
    nominal substeps, 2), so that the integrator's step stays at most the nominal one and only
    the control step changes.
    """
    from releq_gym.envs import episode_steps
    from releq_gym.wrappers import (
        ActionDelay,
        ActionNoise,
        ExternalDisturbance,
        ObservationNoise,
        RandomizedParameters,
        observation_noise_stds,
        physical_parameters,
    )

    kwargs = dict(spec.env_kwargs)
    steps = 64
    if spec.kind == "steps_per_period":
        steps = int(spec.size)
        kwargs["steps_per_period"] = steps
        # the world stays the same: the simulation step dt / substeps is kept at (or below) the
        # nominal one, only the zero-order hold of the control changes
        nominal = int(kwargs.get("substeps", 2)) * 64
        kwargs["substeps"] = max(1, math.ceil(nominal / steps))
    if "duration" in kwargs or spec.kind == "steps_per_period":
        # the registered TimeLimit would cut a finer control step short
        kwargs["max_episode_steps"] = episode_steps(
            float(kwargs.get("duration", 64.0 * math.pi)), steps
        )
    env = make_eval_env(spec.env_id, kwargs)
    size = spec.size
    if spec.kind == "observation_noise":
        std = observation_noise_stds(size, dict(spec.groups))
        return ObservationNoise(
            env,
            xi=std.get("xi", 0.0),
            target=std.get("target", 0.0),
            phase=std.get("phase", 0.0),
            pose=std.get("pose", 0.0),
        )
    if spec.kind == "action_noise":
        return ActionNoise(env, std=size)
    if spec.kind == "action_delay":
        return ActionDelay(env, steps=int(size))
    if spec.kind in ("disturbance", "disturbance_walk"):
        max_force = float(env.unwrapped.max_force)  # type: ignore[attr-defined]
        if spec.kind == "disturbance":
            return ExternalDisturbance(env, magnitude=size * max_force)
        return ExternalDisturbance(env, walk_std=size * max_force)
    if spec.kind == "disturbance_unmatched":
        max_force = float(env.unwrapped.max_force)  # type: ignore[attr-defined]
        return ExternalDisturbance(
            env, magnitude=size * max_force, channels="body", direction="unmatched"
        )
    if spec.kind == "parameters":
        return RandomizedParameters(env, {name: size for name in physical_parameters(env)})
    return env


def success(episode: dict[str, float], tolerance: float) -> bool:
    """An episode succeeds when it did not diverge and ended within ``tolerance`` of the target."""
    error = episode.get("final_speed_error", math.nan)
    return not episode.get("diverged", 1.0) and bool(error <= tolerance)


def execute_cell(spec: CellSpec, out: str | os.PathLike[str], tolerance: float) -> str:
    """Run one cell and write its result file; returns the file's path.

    Trained agents with several runs (training seeds) split the cell's episodes between them in
    turn: episode ``k`` is played by run ``k mod R``; every agent plays the same episode seeds
    (:func:`agents.evaluation.evaluation_seeds` of the battery's seed).
    """
    if spec.agent.trained:
        import torch

        torch.set_num_threads(1)
    file = spec.file(Path(out))
    seeds = evaluation_seeds(spec.seed, spec.episodes)
    start = time.perf_counter()
    env = make_cell_env(spec)
    options = dict(spec.agent.kwargs)
    episodes: list[dict[str, float]] = []
    agent_info: dict[str, Any] = {}
    try:
        if spec.agent.trained:
            runs = list(spec.models)
            for r, model in enumerate(runs):
                mine = seeds[r :: len(runs)]
                if not mine:
                    continue
                agent = make_agent(spec.agent.name, env, model=model, **options)
                result = evaluate(env, agent, mine, agent_name=spec.agent.label)
                for e in result.episodes:
                    e["run"] = float(r)
                episodes.extend(result.episodes)
                agent_info[Path(model).name] = dict(getattr(result, "agent_info", {}) or {})
            episodes.sort(key=lambda e: e["seed"])
        else:
            agent = make_agent(spec.agent.name, env, seed=spec.seed, **options)
            result = evaluate(env, agent, seeds, agent_name=spec.agent.label)
            episodes = result.episodes
    finally:
        env.close()
    for e in episodes:
        e["success"] = float(success(e, tolerance))
    record = {
        "fingerprint": spec.fingerprint(),
        "agent": spec.agent.label,
        "algo": spec.agent.name,
        "env_id": spec.env_id,
        "kind": spec.kind,
        "size": spec.size,
        "groups": dict(spec.groups),
        "env_kwargs": dict(spec.env_kwargs),
        "models": list(spec.models),
        "success_tolerance": tolerance,
        "seconds": time.perf_counter() - start,
        "agent_info": agent_info,
        "episodes": episodes,
    }
    atomic_write_text(file, json.dumps(record, indent=1, default=_json_default, allow_nan=True))
    return str(file)


def run_cell(spec: CellSpec, out: str | os.PathLike[str], threads: int = 1) -> str:
    """:func:`execute_cell` with the cell's own success tolerance, in the form the benchmark's
    backends call (``function(cell, out, threads)``; trained agents use one torch thread)."""
    return execute_cell(spec, out, spec.success_tolerance)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
