"""Where a batched step's time goes: integrator, task evaluation, autoresets, row traffic, Python.

For each id at ``N`` sub-environments on one thread (random actions, autoresets included):

* ``step``: ``envs.step(actions)``, the median over repeats of ``calls`` steps;
* ``kernel``: the time spent inside the compiled vector step
  (``TaskConfig.vector_step_serial``: the task step, the autoresets and the flags) during those
  same steps, timed around each call;
* ``integrator``: the block integrator (:func:`releq_gym.mechanics.kernels.integrate_block`,
  ``integrate_block_se3``) once on each of ``N / BLOCK`` blocks loaded with the live state's
  velocities and one action's force, from compiled code as the kernel calls it (no Python
  dispatch per block), the blocks restored before each repeat so that no system drifts;
* ``evaluation``: the lane-wise task evaluation of ``N / BLOCK`` blocks, likewise;
* ``autoreset``: the draws and the compiled reset of as many rows as the timed steps reset on
  average, from compiled code (on a copy of the state; the draws advance the live generators).

``rows`` = kernel - integrator - evaluation - autoreset is the task's own loads and stores
(``g``, ``xi``, ``g_ref``, target, actions in; the outputs and the observation out), the phase
clock and the flags; ``python`` = step - kernel is the Python side of ``step`` (the action copy,
the thread policy, the returned arrays, ``info``).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numba as nb
import numpy as np

from releq_gym.envs import task_kernels, task_kernels_se3
from releq_gym.envs.uniforms import NEXT_DOUBLE, draw_rows
from releq_gym.mechanics.kernels import BLOCK, integrate_block, integrate_block_se3

__all__ = ["breakdown"]


@nb.njit(cache=True)
def _integrate_blocks(code, se3, I, Iinv, blocks, h, substeps, diagonal):  # noqa: ANN001, ANN202
    for b in range(blocks.shape[0]):
        if se3:
            integrate_block_se3(I, Iinv, blocks[b], BLOCK, h, substeps, False, diagonal)
        else:
            integrate_block(code, I, Iinv, blocks[b], BLOCK, h, substeps)


@nb.njit(cache=True)
def _evaluate_blocks(code, se3, P, blocks):  # noqa: ANN001, ANN202
    for b in range(blocks.shape[0]):
        if se3:
            task_kernels_se3._evaluate_lanes(P, blocks[b], BLOCK, False)
        else:
            task_kernels._evaluate_lanes(code, P, blocks[b], BLOCK, False)


@nb.njit(cache=True)
def _autoresets(se3, P, state, obs, M, rows, ranges, out, function, addresses, calls):  # noqa: ANN001, ANN202
    u = np.empty((rows.shape[0], 2))
    for _ in range(calls):
        draw_rows(function, addresses, rows, u)
        if se3:
            task_kernels_se3.task_autoreset_se3(2, P, state, obs, M, rows, u, ranges, out)
        else:
            task_kernels.task_autoreset(0, P, state, obs, M, rows, u, ranges, out)


def _median_ns(
    function: Callable[[], Any],
    per: int,
    repeats: int,
    calls: int,
    restart: Callable[[], Any] | None = None,
) -> float:
    function()
    samples = []
    for _ in range(repeats):
        if restart is not None:
            restart()
        start = time.perf_counter()
        for _ in range(calls):
            function()
        samples.append((time.perf_counter() - start) / calls / per * 1e9)
    return float(statistics.median(samples))


class _Timed:
    """Wraps a callable and adds up the wall time of its calls."""

    def __init__(self, function: Callable[..., Any]) -> None:
        self.function = function
        self.seconds = 0.0

    def __call__(self, *args: Any) -> Any:
        start = time.perf_counter()
        try:
            return self.function(*args)
        finally:
            self.seconds += time.perf_counter() - start


def breakdown(
    ids: Sequence[str], num_envs: int = 1024, repeats: int = 7, calls: int = 30
) -> list[dict[str, Any]]:
    """One row per id: ns per env-step of each part (see the module docstring)."""
    return [_one(env_id, num_envs, repeats, calls) for env_id in ids]


def _one(env_id: str, num_envs: int, repeats: int, calls: int) -> dict[str, Any]:
    import gymnasium as gym

    from releq_gym.mechanics.kernels import ROWS_3, ROWS_SE3, SE3_CODE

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
    xi_all = state[:, k * k : k * k + system.n]
    action64 = np.asarray(actions[0], dtype=float)
    force = action64[0] * config.max_force @ system.forces.T
    blocks = -(-num_envs // BLOCK)
    se3 = config.code == SE3_CODE
    rows = ROWS_SE3 if se3 else ROWS_3
    block0 = np.zeros(rows["LANES_WIDTH"] * BLOCK)
    # g = identity: R's diagonal rows (R row-major; on SE(3) rows of (R | p))
    for r in (0, 5, 10) if se3 else (0, 4, 8):
        block0[(rows["G"] + r) * BLOCK : (rows["G"] + r + 1) * BLOCK] = 1.0
    for r in range(system.n):
        block0[(rows["F"] + r) * BLOCK : (rows["F"] + r + 1) * BLOCK] = force[r]
    stack0 = np.tile(block0, (blocks, 1))
    for b in range(blocks):  # each block: the velocities of its own rows
        xi = xi_all[b * BLOCK : (b + 1) * BLOCK]
        for r in range(system.n):
            stack0[b, (rows["X"] + r) * BLOCK : (rows["X"] + r) * BLOCK + xi.shape[0]] = xi[:, r]
    stack = stack0.copy()
    h = config.dt / config.substeps
    diagonal = bool(config.params[config.layout.p_diagonal])
    width = (task_kernels_se3._WIDTH if se3 else task_kernels._WIDTH) * BLOCK
    evaluation_blocks = np.zeros((blocks, width))

    def integrator() -> None:
        _integrate_blocks(
            config.code, se3, config.I, config.Iinv, stack, h, config.substeps, diagonal
        )

    def evaluation() -> None:
        _evaluate_blocks(config.code, se3, config.params, evaluation_blocks)

    def restart() -> None:
        np.copyto(stack, stack0)

    # the step, with the kernel's share timed inside the same calls
    kernel = _Timed(config.vector_step_serial)
    config.vector_step_serial = kernel
    resets = 0
    try:
        step_samples, kernel_samples = [], []
        env.step(actions[0])
        index = 0
        for _ in range(repeats):
            kernel.seconds = 0.0
            start = time.perf_counter()
            for _ in range(calls):
                env.step(actions[index % 8])
                resets += int(np.count_nonzero(native._autoreset))
                index += 1
            scale = 1e9 / calls / num_envs
            step_samples.append((time.perf_counter() - start) * scale)
            kernel_samples.append(kernel.seconds * scale)
    finally:
        config.vector_step_serial = kernel.function
    # as many rows as a step resets on average (those due after a step, counted over the steps)
    count = max(1, round(resets / (repeats * calls)))
    reset_rows = np.sort(np.random.default_rng(0).choice(num_envs, count, replace=False))
    copies = (state.copy(), native._obs.copy(), native._model, native._out.copy())

    def autoresets() -> None:
        _autoresets(
            se3, config.params, copies[0], copies[1], copies[2], reset_rows, config.reset_ranges,
            copies[3], NEXT_DOUBLE, native._rng_addresses, calls,
        )  # fmt: skip

    ns = {
        "step": float(statistics.median(step_samples)),
        "kernel": float(statistics.median(kernel_samples)),
        "integrator": _median_ns(integrator, num_envs, 3 * repeats, 1, restart),
        "evaluation": _median_ns(evaluation, num_envs, repeats, calls),
        "autoreset": _median_ns(autoresets, num_envs * calls, repeats, 1),
    }
    env.close()
    return {
        "env_id": env_id,
        "num_envs": num_envs,
        **{f"{name}_ns": value for name, value in ns.items()},
        "rows_ns": ns["kernel"] - ns["integrator"] - ns["evaluation"] - ns["autoreset"],
        "python_ns": ns["step"] - ns["kernel"],
    }
