"""The compiled task kernels: one control step (clip, integrate, observe, reward, flag) over a batch.

:func:`task_step` advances every active row of a state array (:mod:`releq_gym.envs.layout`) by one
control step; :func:`task_reset` evaluates freshly written rows. The single environment calls them
with a batch of one and the vector environment with a batch of ``N``, so both produce the same
numbers bit for bit. The integrator is :func:`releq_gym.mechanics.kernels.integrate_block`, fused
with the task into one pass over each block of rows (its structure-of-arrays layout); the
pose error inlines the formulas of :mod:`releq_gym.mechanics.pose`; the reward, termination and its
charge are documented in :mod:`releq_gym.envs.task`.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from ..mechanics.kernels import BLOCK, FAST, ROWS_3, atan2, integrate_block
from .layout import (
    COL_COST_FORCE,
    COL_COST_POSE,
    COL_COST_SPEED,
    COL_COST_TRANSVERSE,
    COL_DIVERGED,
    COL_FORCE,
    COL_G_REF,
    COL_PENALTY,
    COL_POSE,
    COL_REWARD,
    COL_SPEED,
    COL_STEP,
    COL_TARGET,
    COL_TERMINATED,
    COL_TRANSVERSE,
    COL_TRUNCATED,
    COL_XI,
    P_DT,
    P_FORCES,
    P_MAX_FORCE,
    P_MAX_STEPS,
    P_POSE_LIMIT,
    P_SPEED_ROW,
    P_SUBSTEPS,
    P_WEIGHTS,
    P_XI_LIMIT,
    P_XI_RE,
)
from .threads import run_step

__all__ = ["task_reset", "task_step", "task_step_parallel", "task_step_serial"]

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
# the block rows of the integrator's inputs (releq_gym.mechanics.kernels.ROWS_3)
_G, _X, _F, _WIDTH = ROWS_3["G"], ROWS_3["X"], ROWS_3["F"], ROWS_3["WIDTH"]


# ---------------------------------------------------------------------------- kernels
@nb.njit(**_JIT)
def _clip(x, limit):
    if x != x:
        # NaN: the state has diverged (and the step terminates). The observation stays inside the
        # box at its edge, the largest error it can show: a diverged state never looks like
        # perfect tracking (0 would).
        return limit
    return min(max(x, -limit), limit)


@nb.njit(**_JIT, inline="always")
def _evaluate(code, P, state, i, obs, a0, a1, phase_c, phase_s):
    """Observation, cost terms and flags of row ``i`` after the action ``(a0, a1)`` (clipped)."""
    # --- transverse pose error (releq_gym.mechanics.pose, whose formulas this inlines)
    if code == 0:
        r0, r1, r2 = state[i, COL_G_REF + 2], state[i, COL_G_REF + 5], state[i, COL_G_REF + 8]
        q0 = state[i, 0] * r0 + state[i, 3] * r1 + state[i, 6] * r2
        q1 = state[i, 1] * r0 + state[i, 4] * r1 + state[i, 7] * r2
        q2 = state[i, 2] * r0 + state[i, 5] * r1 + state[i, 8] * r2
        s = math.sqrt(q0 * q0 + q1 * q1)
        theta = atan2(s, q2)
        if s > 0.0:
            f = theta / s
            e0, e1 = f * q1, -f * q0
        elif q2 >= 0.0:
            e0, e1 = 0.0, 0.0
        elif q2 < 0.0:
            e0, e1 = math.pi, 0.0
        else:
            e0, e1 = math.nan, math.nan
    else:
        c00, c01 = state[i, COL_G_REF + 0], state[i, COL_G_REF + 1]
        c10, c11 = state[i, COL_G_REF + 3], state[i, COL_G_REF + 4]
        h00 = c00 * state[i, 0] + c10 * state[i, 3]
        h10 = c01 * state[i, 0] + c11 * state[i, 3]
        e0 = atan2(h10, h00)
        if e0 == -math.pi:
            e0 = math.pi
        dx = state[i, 2] - state[i, COL_G_REF + 2]
        dy = state[i, 5] - state[i, COL_G_REF + 5]
        e1 = c00 * dx + c10 * dy
    x0, x1, x2 = state[i, COL_XI], state[i, COL_XI + 1], state[i, COL_XI + 2]
    sr0, sr1, sr2 = P[P_SPEED_ROW], P[P_SPEED_ROW + 1], P[P_SPEED_ROW + 2]
    z0, z1, z2 = P[P_XI_RE], P[P_XI_RE + 1], P[P_XI_RE + 2]
    speed = sr0 * x0 + sr1 * x1 + sr2 * x2
    d0, d1, d2 = x0 - speed * z0, x1 - speed * z1, x2 - speed * z2
    transverse = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    # --- what the agent sees (clipped into the box); the reward is a function of it
    L = P[P_XI_LIMIT]
    y0, y1, y2 = _clip(x0, L), _clip(x1, L), _clip(x2, L)
    p0, p1 = _clip(e0, P[P_POSE_LIMIT]), _clip(e1, P[P_POSE_LIMIT + 1])
    target = state[i, COL_TARGET]
    obs[i, 0], obs[i, 1], obs[i, 2] = y0, y1, y2
    obs[i, 3] = target
    obs[i, 4], obs[i, 5] = phase_c, phase_s
    obs[i, 6], obs[i, 7] = p0, p1
    speed_c = sr0 * y0 + sr1 * y1 + sr2 * y2
    d0, d1, d2 = y0 - speed_c * z0, y1 - speed_c * z1, y2 - speed_c * z2
    cost_speed = (speed_c - target) * (speed_c - target)
    cost_transverse = d0 * d0 + d1 * d1 + d2 * d2
    cost_pose = p0 * p0 + p1 * p1
    cost_force = a0 * a0 + a1 * a1
    w = P_WEIGHTS
    rate = (
        P[w] * cost_speed
        + P[w + 1] * cost_transverse
        + P[w + 2] * cost_pose
        + P[w + 3] * cost_force
    )
    state[i, COL_REWARD] = -P[P_DT] * rate
    state[i, COL_SPEED] = speed
    state[i, COL_TRANSVERSE] = transverse
    state[i, COL_POSE], state[i, COL_POSE + 1] = e0, e1
    state[i, COL_COST_SPEED] = cost_speed
    state[i, COL_COST_TRANSVERSE] = cost_transverse
    state[i, COL_COST_POSE] = cost_pose
    state[i, COL_COST_FORCE] = cost_force
    # --- divergence: a non-finite state or a velocity component beyond the bound
    finite = True
    for k in range(COL_G_REF):
        if not math.isfinite(state[i, k]):
            finite = False
    diverged = (not finite) or abs(x0) > L or abs(x1) > L or abs(x2) > L
    state[i, COL_DIVERGED] = 1.0 if diverged else 0.0
    state[i, COL_TERMINATED] = state[i, COL_DIVERGED]
    state[i, COL_TRUNCATED] = 1.0 if state[i, COL_STEP] >= P[P_MAX_STEPS] else 0.0
    # leaving the box ends the episode; charge its rest at this step's rate (releq_gym.envs.task)
    penalty = 0.0
    if diverged:
        penalty = max(P[P_MAX_STEPS] - state[i, COL_STEP], 0.0) * P[P_DT] * rate
    state[i, COL_PENALTY] = penalty
    state[i, COL_REWARD] -= penalty


def task_step(code, I, Iinv, P, state, action, obs, active, threads=1):
    """Advance every active row by one control step of ``action[i]`` (shape ``(N, 2)``).

    Returns -1, or the index of the first active row with a non-finite action (then nothing has
    been changed). Actions are clipped to ``[-1, 1]``; the force ``u = max_force * action`` is held
    over the step (``substeps`` internal RKMK4 steps). The rows go through the compiled pass in
    blocks of :data:`~releq_gym.mechanics.kernels.BLOCK`, split over ``threads`` threads when
    threads pay (:func:`releq_gym.envs.threads.run_step`, :func:`task_step_parallel`); a row's result does not
    depend on the thread count, its block or its lane.
    """
    args = (code, I, Iinv, P, state, action, obs, active)
    return run_step(task_step_serial, task_step_parallel, args, state.shape[0], threads)


@nb.njit(**_JIT)
def _first_bad_action(action, active):
    for i in range(action.shape[0]):
        if active[i]:
            if not (math.isfinite(action[i, 0]) and math.isfinite(action[i, 1])):
                return i
    return -1


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
def task_step_serial(code, I, Iinv, P, state, action, obs, active):
    """:func:`task_step` on the calling thread."""
    bad = _first_bad_action(action, active)
    if bad >= 0:
        return bad
    W = np.empty(_WIDTH * BLOCK)
    for i0 in range(0, state.shape[0], BLOCK):
        # one pass per group with a literal code: the group tests fold away
        if code == 0:
            _step_block(0, I, Iinv, P, state, action, obs, active, i0, W)
        else:
            _step_block(1, I, Iinv, P, state, action, obs, active, i0, W)
    return -1


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy", parallel=True)
def task_step_parallel(code, I, Iinv, P, state, action, obs, active, threads):
    """:func:`task_step` with the blocks split into ``threads`` contiguous chunks, one per thread
    (numba's ``prange``)."""
    bad = _first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + BLOCK - 1) // BLOCK
    for chunk in nb.prange(threads):
        W = np.empty(_WIDTH * BLOCK)
        for b in range(chunk * blocks // threads, (chunk + 1) * blocks // threads):
            if code == 0:
                _step_block(0, I, Iinv, P, state, action, obs, active, b * BLOCK, W)
            else:
                _step_block(1, I, Iinv, P, state, action, obs, active, b * BLOCK, W)
    return -1


@nb.njit(**_JIT, inline="always")
def _step_block(code, I, Iinv, P, state, action, obs, active, i0, W):
    """One control step of rows ``i0 .. i0 + BLOCK - 1`` (fewer at the end): load them into the
    block ``W``, integrate (:func:`~releq_gym.mechanics.kernels.integrate_block`), store and
    evaluate the active ones."""
    nb_ = min(BLOCK, state.shape[0] - i0)
    substeps = int(P[P_SUBSTEPS])
    mf = P[P_MAX_FORCE]
    for j in range(nb_):
        i = i0 + j
        u0 = mf * min(max(action[i, 0], -1.0), 1.0)
        u1 = mf * min(max(action[i, 1], -1.0), 1.0)
        for r in range(3):
            W[(_F + r) * BLOCK + j] = P[P_FORCES + 2 * r] * u0 + P[P_FORCES + 2 * r + 1] * u1
            W[(_X + r) * BLOCK + j] = state[i, COL_XI + r]
            for c in range(3):
                W[(_G + 3 * r + c) * BLOCK + j] = state[i, 3 * r + c]
    integrate_block(code, I, Iinv, W, nb_, P[P_DT] / substeps, substeps)
    for j in range(nb_):
        i = i0 + j
        if not active[i]:
            continue
        for r in range(3):
            state[i, COL_XI + r] = W[(_X + r) * BLOCK + j]
            for c in range(3):
                state[i, 3 * r + c] = W[(_G + 3 * r + c) * BLOCK + j]
        state[i, COL_STEP] += 1.0
    _evaluate_block(code, P, state, action, obs, active, i0, nb_)


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
def _evaluate_block(code, P, state, action, obs, active, i0, nb_):
    """:func:`_evaluate` of the active rows of a block (a compiled function per call site's group,
    called once per block; inlined into the step it would slow the integrator's loops)."""
    if code == 0:
        _evaluate_rows(0, P, state, action, obs, active, i0, nb_)
    else:
        _evaluate_rows(1, P, state, action, obs, active, i0, nb_)


@nb.njit(**_JIT, inline="always")
def _evaluate_rows(code, P, state, action, obs, active, i0, nb_):
    mf = P[P_MAX_FORCE]
    last = -1.0  # the phase clock of the last step count seen (rows in step are the rule)
    phase_c, phase_s = 1.0, 0.0
    for i in range(i0, i0 + nb_):
        if not active[i]:
            continue
        a0 = min(max(action[i, 0], -1.0), 1.0)
        a1 = min(max(action[i, 1], -1.0), 1.0)
        state[i, COL_FORCE], state[i, COL_FORCE + 1] = mf * a0, mf * a1
        step = state[i, COL_STEP]
        if step != last:
            half_t = 0.5 * step * P[P_DT]
            phase_c, phase_s = math.cos(half_t), math.sin(half_t)
            last = step
        _evaluate(code, P, state, i, obs, a0, a1, phase_c, phase_s)


@nb.njit(**_JIT)
def task_reset(code, P, state, obs, mask):
    """Evaluate freshly written rows (``g, xi, g_ref, target``; step 0): observation and info."""
    for i in range(state.shape[0]):
        if mask[i]:
            state[i, COL_STEP] = 0.0
            state[i, COL_FORCE], state[i, COL_FORCE + 1] = 0.0, 0.0
            _evaluate(code, P, state, i, obs, 0.0, 0.0, 1.0, 0.0)
            state[i, COL_REWARD] = 0.0
