"""One cell of the benchmark grid: train (if the agent is trained, resuming) and evaluate.

:func:`execute_run` is what every backend runs, in whichever process or machine: it reads
nothing but its :class:`~experiments.benchmark.config.RunSpec` and writes nothing outside the
cell's own directory, where its ``evaluation.json`` is written atomically last. A cell that dies
midway leaves no ``evaluation.json`` (a trained agent leaves its last atomic checkpoint, from which
the rerun resumes), so running a cell again is always safe.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.env_factory import make_eval_env
from agents.evaluation import evaluate, evaluation_seeds
from agents.io import atomic_write_text
from agents.registry import make_agent

from .config import RunSpec, hyperparams_entry

__all__ = ["execute_run"]


def execute_run(spec: RunSpec, out: str | os.PathLike[str], threads: int = 1) -> str:
    """Train (if needed, resuming) and evaluate one cell; write its ``evaluation.json``.

    Args:
        spec: The cell.
        out: Benchmark output directory.
        threads: Torch threads.

    Returns:
        The path of ``evaluation.json``.
    """
    cpu_start = time.process_time()
    out = Path(out)
    directory = spec.directory(out)
    directory.mkdir(parents=True, exist_ok=True)
    train_info: dict[str, Any] = {}
    agent_kwargs = dict(spec.agent.kwargs)
    if spec.agent.trained:
        from agents.training import train

        assert spec.seed is not None
        hyperparams = hyperparams_entry(spec.agent, spec.env_id)
        result = train(
            spec.agent.name,
            spec.env_id,
            directory,
            timesteps=spec.agent.timesteps,
            seed=spec.seed,
            hyperparams=hyperparams,
            env_kwargs=spec.env_kwargs,
            resume=True,
            eval_freq=spec.agent.eval_freq,
            eval_episodes=spec.agent.eval_episodes,
            checkpoint_freq=spec.agent.checkpoint_freq,
            threads=threads,
        )
        train_info = {"timesteps": result.timesteps, "train_seconds": result.train_seconds}
    env = make_eval_env(spec.env_id, spec.env_kwargs)
    agent = make_agent(
        spec.agent.name,
        env,
        model=str(directory) if spec.agent.trained else None,
        seed=spec.eval_seed,
        **agent_kwargs,
    )
    start = time.perf_counter()
    evaluation = evaluate(
        env,
        agent,
        evaluation_seeds(spec.eval_seed, spec.episodes),
        agent_name=spec.agent.label,
        env_id=spec.env_id,
        speed_tolerance=spec.speed_tolerance,
    )
    env.close()
    record = {
        "fingerprint": spec.fingerprint(),
        "agent": spec.agent.label,
        "algo": spec.agent.name,
        "env_id": spec.env_id,
        "seed": spec.seed,
        "eval_seed": spec.eval_seed,
        "env_kwargs": dict(spec.env_kwargs),
        "eval_seconds": time.perf_counter() - start,
        "cpu_seconds": time.process_time() - cpu_start,  # this process, training included
        **train_info,
        "agent_info": dict(getattr(evaluation, "agent_info", None) or {}),
        "episodes": evaluation.episodes,
    }
    file = directory / "evaluation.json"
    atomic_write_text(file, json.dumps(record, indent=1, default=_json_default))
    return str(file)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
