"""The compiled task kernels: one control step (clip, integrate, observe, reward, flag) over a batch.

:func:`task_step` advances every active row of a state array (:mod:`releq_gym.envs.layout`) by one
control step; :func:`task_reset` evaluates freshly written rows. The single environment calls them
with a batch of one and the vector environment with a batch of ``N``, so both produce the same
numbers bit for bit. The integrator is :func:`releq_gym.mechanics.kernels.step_body` (inlined); the
pose error inlines the formulas of :mod:`releq_gym.mechanics.pose`; the reward, termination and its
charge are documented in :mod:`releq_gym.envs.task`.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from ..mechanics.kernels import step_body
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

__all__ = ["task_reset", "task_step"]

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
# The step kernel may reorder and contract floating-point arithmetic (not nnan/ninf: the NaN and
# non-finite tests must stay). Single and batched environments run this same machine code.
_FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}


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
def _evaluate(code, P, row, obs, a0, a1):
    """Observation, cost terms and flags of ``row`` after the action ``(a0, a1)`` (clipped)."""
    # --- transverse pose error (releq_gym.mechanics.pose, whose formulas this inlines)
    if code == 0:
        r0, r1, r2 = row[COL_G_REF + 2], row[COL_G_REF + 5], row[COL_G_REF + 8]
        q0 = row[0] * r0 + row[3] * r1 + row[6] * r2
        q1 = row[1] * r0 + row[4] * r1 + row[7] * r2
        q2 = row[2] * r0 + row[5] * r1 + row[8] * r2
        s = math.sqrt(q0 * q0 + q1 * q1)
        theta = math.atan2(s, q2)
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
        c00, c01 = row[COL_G_REF + 0], row[COL_G_REF + 1]
        c10, c11 = row[COL_G_REF + 3], row[COL_G_REF + 4]
        h00 = c00 * row[0] + c10 * row[3]
        h10 = c01 * row[0] + c11 * row[3]
        e0 = math.atan2(h10, h00)
        if e0 == -math.pi:
            e0 = math.pi
        dx = row[2] - row[COL_G_REF + 2]
        dy = row[5] - row[COL_G_REF + 5]
        e1 = c00 * dx + c10 * dy
    x0, x1, x2 = row[COL_XI], row[COL_XI + 1], row[COL_XI + 2]
    sr0, sr1, sr2 = P[P_SPEED_ROW], P[P_SPEED_ROW + 1], P[P_SPEED_ROW + 2]
    z0, z1, z2 = P[P_XI_RE], P[P_XI_RE + 1], P[P_XI_RE + 2]
    speed = sr0 * x0 + sr1 * x1 + sr2 * x2
    d0, d1, d2 = x0 - speed * z0, x1 - speed * z1, x2 - speed * z2
    transverse = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    # --- what the agent sees (clipped into the box); the reward is a function of it
    L = P[P_XI_LIMIT]
    y0, y1, y2 = _clip(x0, L), _clip(x1, L), _clip(x2, L)
    p0, p1 = _clip(e0, P[P_POSE_LIMIT]), _clip(e1, P[P_POSE_LIMIT + 1])
    target = row[COL_TARGET]
    half_t = 0.5 * row[COL_STEP] * P[P_DT]
    obs[0], obs[1], obs[2] = y0, y1, y2
    obs[3] = target
    obs[4], obs[5] = math.cos(half_t), math.sin(half_t)
    obs[6], obs[7] = p0, p1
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
    row[COL_REWARD] = -P[P_DT] * rate
    row[COL_SPEED] = speed
    row[COL_TRANSVERSE] = transverse
    row[COL_POSE], row[COL_POSE + 1] = e0, e1
    row[COL_COST_SPEED] = cost_speed
    row[COL_COST_TRANSVERSE] = cost_transverse
    row[COL_COST_POSE] = cost_pose
    row[COL_COST_FORCE] = cost_force
    # --- divergence: a non-finite state or a velocity component beyond the bound
    finite = True
    for k in range(COL_G_REF):
        if not math.isfinite(row[k]):
            finite = False
    diverged = (not finite) or abs(x0) > L or abs(x1) > L or abs(x2) > L
    row[COL_DIVERGED] = 1.0 if diverged else 0.0
    row[COL_TERMINATED] = row[COL_DIVERGED]
    row[COL_TRUNCATED] = 1.0 if row[COL_STEP] >= P[P_MAX_STEPS] else 0.0
    # leaving the box ends the episode; charge its rest at this step's rate (releq_gym.envs.task)
    penalty = 0.0
    if diverged:
        penalty = max(P[P_MAX_STEPS] - row[COL_STEP], 0.0) * P[P_DT] * rate
    row[COL_PENALTY] = penalty
    row[COL_REWARD] -= penalty


@nb.njit(cache=True, fastmath=_FAST, nogil=True, error_model="numpy")
def task_step(code, I, Iinv, P, state, action, obs, active):
    """Advance every active row by one control step of ``action[i]`` (shape ``(N, 2)``).

    Returns -1, or the index of the first active row with a non-finite action (then nothing has
    been changed). Actions are clipped to ``[-1, 1]``; the force ``u = max_force * action`` is held
    over the step (``substeps`` internal RKMK4 steps). The integrator's body and the evaluation are
    inlined into the loop (no per-environment calls; a call would cost about 100 ns).
    """
    n = state.shape[0]
    for i in range(n):
        if active[i]:
            if not (math.isfinite(action[i, 0]) and math.isfinite(action[i, 1])):
                return i
    # one loop per group with a literal code: the group tests fold away (about 15% faster than a
    # runtime code, at the price of compiling the loop twice, once, into numba's on-disk cache)
    if code == 0:
        _step_rows(0, I, Iinv, P, state, action, obs, active)
    else:
        _step_rows(1, I, Iinv, P, state, action, obs, active)
    return -1


@nb.njit(**_JIT, inline="always")
def _step_rows(code, I, Iinv, P, state, action, obs, active):
    G = np.empty((3, 3))
    X = np.empty(3)
    F = np.empty(3)
    substeps = int(P[P_SUBSTEPS])
    h = P[P_DT] / substeps
    mf = P[P_MAX_FORCE]
    for i in range(state.shape[0]):
        if not active[i]:
            continue
        row = state[i]
        a0 = min(max(action[i, 0], -1.0), 1.0)
        a1 = min(max(action[i, 1], -1.0), 1.0)
        u0, u1 = mf * a0, mf * a1
        for r in range(3):
            F[r] = P[P_FORCES + 2 * r] * u0 + P[P_FORCES + 2 * r + 1] * u1
            for c in range(3):
                G[r, c] = row[3 * r + c]
            X[r] = row[COL_XI + r]
        step_body(code, I, Iinv, G, X, F, h, substeps)
        for r in range(3):
            for c in range(3):
                row[3 * r + c] = G[r, c]
            row[COL_XI + r] = X[r]
        row[COL_STEP] += 1.0
        row[COL_FORCE], row[COL_FORCE + 1] = u0, u1
        _evaluate(code, P, row, obs[i], a0, a1)


@nb.njit(**_JIT)
def task_reset(code, P, state, obs, mask):
    """Evaluate freshly written rows (``g, xi, g_ref, target``; step 0): observation and info."""
    for i in range(state.shape[0]):
        if mask[i]:
            row = state[i]
            row[COL_STEP] = 0.0
            row[COL_FORCE], row[COL_FORCE + 1] = 0.0, 0.0
            _evaluate(code, P, row, obs[i], 0.0, 0.0)
            row[COL_REWARD] = 0.0
