"""Where a batched step's time goes: integrator, task evaluation, row traffic, Python.

For each id at ``N`` sub-environments on one thread, the medians of interleaved repeats of:

* ``step``: ``envs.step(actions)`` (random actions, autoresets included);
* ``kernel``: the compiled task step alone on the same state (``task_step_serial``);
* ``integrator``: :func:`releq_gym.mechanics.kernels.rkmk4_batch` over the same ``N`` systems;
* ``evaluation``: the lane-wise task evaluation of ``N / BLOCK`` blocks.

``rows`` = kernel - integrator - evaluation is the loading and storing of the state rows (the
array-of-structs state read into and written back from the blocks, memory traffic) and the phase
clock; ``python`` = step - kernel is the Python side of ``step`` (action copy, autoresets, the
returned arrays).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["breakdown"]


def _median_ns(function: Callable[[], Any], per: int, repeats: int, calls: int) -> float:
    function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        samples.append((time.perf_counter() - start) / calls / per * 1e9)
    return float(statistics.median(samples))


def breakdown(
    ids: Sequence[str], num_envs: int = 1024, repeats: int = 7, calls: int = 30
) -> list[dict[str, Any]]:
    """One row per id: ns per env-step of each part (see the module docstring)."""
    return [_one(env_id, num_envs, repeats, calls) for env_id in ids]


def _one(env_id: str, num_envs: int, repeats: int, calls: int) -> dict[str, Any]:
    import gymnasium as gym

    from releq_gym.envs import task_kernels, task_kernels_se3
    from releq_gym.mechanics.kernels import BLOCK, SE3_CODE, rkmk4_batch

    env = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode=None, num_threads=1, info="none"
    )
    native: Any = env.unwrapped
    config, system = native._config, native.system
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(8)]
    env.reset(seed=0)
    for action in actions * 4:
        env.step(action)
    k = system.group.matrix_dim
    state = native._state
    g = state[:, : k * k].reshape(num_envs, k, k).copy()
    xi = state[:, k * k : k * k + system.n].copy()
    action64 = np.asarray(actions[0], dtype=float)
    force = action64 * config.max_force @ system.forces.T
    blocks = -(-num_envs // BLOCK)
    se3 = config.code == SE3_CODE
    W = np.zeros((task_kernels_se3._WIDTH if se3 else task_kernels._WIDTH) * BLOCK)
    counter = iter(range(10**9))

    def evaluation() -> None:
        for _ in range(blocks):
            if se3:
                task_kernels_se3._evaluate_lanes(config.params, W, BLOCK, False)
            else:
                task_kernels._evaluate_lanes(config.code, config.params, W, BLOCK, False)

    parts: dict[str, Callable[[], Any]] = {
        "step": lambda: env.step(actions[next(counter) % 8]),
        "kernel": lambda: config.task_step_serial(
            config.code,
            config.I,
            config.Iinv,
            config.params,
            state,
            action64,
            native._obs,
            native._all,
            config.no_model,
            native._out,
        ),  # fmt: skip
        "integrator": lambda: rkmk4_batch(
            config.code, config.I, config.Iinv, g, xi, force, config.dt, config.substeps
        ),
        "evaluation": evaluation,
    }
    ns = {name: _median_ns(f, num_envs, repeats, calls) for name, f in parts.items()}
    env.close()
    return {
        "env_id": env_id,
        "num_envs": num_envs,
        **{f"{name}_ns": value for name, value in ns.items()},
        "rows_ns": ns["kernel"] - ns["integrator"] - ns["evaluation"],
        "python_ns": ns["step"] - ns["kernel"],
    }
