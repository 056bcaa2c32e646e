"""The vector environment's whole step in one compiled call: the task step, the autoresets, the flags.

:func:`vector_step_serial` (and :func:`vector_step_parallel`, the same over threads, each doing
all three for its chunk of rows) does what :meth:`releq_gym.envs.ReleqVectorEnv.step` would
otherwise do with several calls from Python, with the same numbers:

1. the task step of every row not due for an autoreset (:func:`~.task_kernels.task_step_serial`
   or its SE(3) twin, by ``code``);
2. the autoreset of the rows due for one (those that ended at the last step; NEXT_STEP mode):
   the two uniforms of each from its sub-environment's PCG64 generator
   (:func:`~.uniforms.draw_rows`), then :func:`~.task_kernels.task_autoreset`. With ``function
   = 0`` this is left to the caller (a perturbed or randomized reset, a generator other than
   PCG64: drawn in Python);
3. the returned rewards and ``(terminated, truncated)`` flags, fresh arrays the caller passes
   (0 and ``False`` for the rows reset), and ``auto``: the rows due for an autoreset at the next
   step.

It returns the first row with a non-finite action (then nothing has been changed), or -1.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._numba import nb
from ..mechanics.kernels import BLOCK, SE3_CODE
from .task_kernels import first_bad_action, step_blocks, task_autoreset, task_step_serial
from .task_kernels_se3 import step_blocks_se3, task_autoreset_se3, task_step_se3_serial
from .threads import chunk_blocks
from .uniforms import draw_rows

__all__ = ["vector_step_parallel", "vector_step_serial"]

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")


@nb.njit(**_JIT)
def vector_step_serial(
    code, I, Iinv, P, state, action, obs, auto, M, out, outputs, function, addresses, ranges,
    rewards, flags,
):  # fmt: skip
    """The vector environment's step on the calling thread (see the module docstring)."""
    active = ~auto
    if code == SE3_CODE:
        bad = task_step_se3_serial(code, I, Iinv, P, state, action, obs, active, M, out, outputs)
    else:
        bad = task_step_serial(code, I, Iinv, P, state, action, obs, active, M, out, outputs)
    if bad >= 0:
        return bad
    due = _due(auto, function)
    _after_step(code, P, state, obs, M, out, function, addresses, ranges, auto, due,
                np.empty((due.shape[0], 2)), rewards, flags, 0, state.shape[0])  # fmt: skip
    return -1


@nb.njit(**_JIT, parallel=True)
def vector_step_parallel(
    code, I, Iinv, P, state, action, obs, auto, M, out, outputs, function, addresses, ranges,
    rewards, flags, threads,
):  # fmt: skip
    """:func:`vector_step_serial` over ``threads`` threads: each takes a contiguous chunk of blocks
    (``threads.chunk_blocks``, the split of the parallel task step) and does the whole step of its
    rows: the task step, the autoresets of its rows due for one, their rewards and flags (the same
    numbers: every row's work depends on that row alone)."""
    active = ~auto
    bad = first_bad_action(action, active)
    if bad >= 0:
        return bad
    due = _due(auto, function)
    u = np.empty((due.shape[0], 2))
    rows = state.shape[0]
    blocks = (rows + BLOCK - 1) // BLOCK
    for chunk in nb.prange(threads):
        b0, b1 = chunk_blocks(chunk, blocks, threads)
        if code == SE3_CODE:
            step_blocks_se3(I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs)
        else:
            step_blocks(code, I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs)
        _after_step(code, P, state, obs, M, out, function, addresses, ranges, auto, due, u,
                    rewards, flags, min(rows, b0 * BLOCK), min(rows, b1 * BLOCK))  # fmt: skip
    return -1


@nb.njit(**_JIT, inline="always")
def _due(auto, function):
    """The rows due for an autoreset that the compiled step does (none when ``function`` is 0:
    the caller draws them)."""
    return np.flatnonzero(auto) if function != 0 else np.empty(0, dtype=np.int64)


@nb.njit(**_JIT, inline="always")
def _after_step(
    code, P, state, obs, M, out, function, addresses, ranges, auto, due, u, rewards, flags, lo, hi
):  # fmt: skip
    """After the task step of rows ``lo .. hi - 1``: the autoreset of those of ``due`` (sorted)
    among them (their uniforms into the same rows of ``u``, from their generators), then the
    rows' rewards and flags."""
    r0, r1 = np.searchsorted(due, lo), np.searchsorted(due, hi)
    if r1 > r0:
        rows, draws = due[r0:r1], u[r0:r1]
        draw_rows(function, addresses, rows, draws)
        if code == SE3_CODE:
            task_autoreset_se3(code, P, state, obs, M, rows, draws, ranges, out)
        else:
            task_autoreset(code, P, state, obs, M, rows, draws, ranges, out)
    _finish(out, auto, rewards, flags, lo, hi)


@nb.njit(**_JIT, inline="always")
def _finish(out, auto, rewards, flags, lo, hi):
    """The step's rewards and flags of rows ``lo .. hi - 1`` (a row reset in it: 0, ``False``),
    and ``auto`` becomes the rows that ended (due for an autoreset next)."""
    for i in range(lo, hi):
        if auto[i]:
            rewards[i] = 0.0
            flags[0, i] = False
            flags[1, i] = False
            auto[i] = False
        else:
            terminated = out[1, i] != 0.0
            truncated = out[2, i] != 0.0
            rewards[i] = out[0, i]
            flags[0, i] = terminated
            flags[1, i] = truncated
            auto[i] = terminated or truncated
