"""The compiled task kernels for SE(3) (``n = 6``, ``m = 5``, 4x4 matrices): step and reset.

The twins of :mod:`releq_gym.envs.task_kernels` (same signature, same task, same clipping, reward,
termination and charge, documented in :mod:`releq_gym.envs.task`) on the layout
``task_layout(6, 5, 4)`` (:mod:`releq_gym.envs.layout`), with the integrator
:func:`releq_gym.mechanics.kernels.step_body_se3` inlined. The single and the vector environment
call the same kernel, so they agree bit for bit.

Pose error (``xi_re`` along ``e4``, a steady translation along the first body axis; a general
translational ``xi_re`` is brought there by a change of body frame, :mod:`releq_gym.envs.config`):
with ``h = g_ref^{-1} g = (R_h, p_h)`` the class of ``h`` modulo left multiplication by
``exp(s e4)`` (which adds ``s e1`` to ``p_h``) is ``(R_h, p_h[1], p_h[2])``; the five components are
the rotation vector ``log(R_h)`` (norm in ``[0, pi]``) and the two transverse offsets. This is
:func:`releq_gym.mechanics.pose.pose_error` for SE(3), tested to agree.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from ..mechanics.kernels import step_body_se3
from .layout import task_layout

__all__ = ["LAYOUT", "task_reset_se3", "task_step_se3"]

#: The layout these kernels are compiled for.
LAYOUT = task_layout(6, 5, 4)
# compile-time constants (numba freezes module globals)
_XI = LAYOUT.col_xi
_G_REF = LAYOUT.col_g_ref
_STEP = LAYOUT.col_step
_TARGET = LAYOUT.col_target
_REWARD = LAYOUT.col_reward
_SPEED = LAYOUT.col_speed
_TRANSVERSE = LAYOUT.col_transverse
_POSE = LAYOUT.col_pose
_COST = LAYOUT.col_cost_speed  # 4: speed, transverse, pose, force
_FORCE = LAYOUT.col_force
_TERMINATED = LAYOUT.col_terminated
_TRUNCATED = LAYOUT.col_truncated
_DIVERGED = LAYOUT.col_diverged
_PENALTY = LAYOUT.col_penalty
_P_DT = LAYOUT.p_dt
_P_MAX_FORCE = LAYOUT.p_max_force
_P_SUBSTEPS = LAYOUT.p_substeps
_P_MAX_STEPS = LAYOUT.p_max_steps
_P_XI_LIMIT = LAYOUT.p_xi_limit
_P_POSE_LIMIT = LAYOUT.p_pose_limit
_P_WEIGHTS = LAYOUT.p_weights
_P_SPEED_ROW = LAYOUT.p_speed_row
_P_XI_RE = LAYOUT.p_xi_re
_P_FORCES = LAYOUT.p_forces

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
_FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}


@nb.njit(**_JIT)
def _clip(x, limit):
    if x != x:  # NaN: shown at the edge of its box (as in task_kernels)
        return limit
    return min(max(x, -limit), limit)


@nb.njit(**_JIT, inline="always")
def _so3_log(R00, R01, R02, R10, R11, R12, R20, R21, R22):
    """Rotation vector of ``R`` (norm in ``[0, pi]``): from the skew part for angles up to pi/2,
    from the symmetric part beyond (accurate near pi)."""
    v0, v1, v2 = 0.5 * (R21 - R12), 0.5 * (R02 - R20), 0.5 * (R10 - R01)  # sin(t) a
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = 0.5 * (R00 + R11 + R22 - 1.0)
    theta = math.atan2(s, c)
    if c >= 0.0:
        f = theta / s if s > 0.0 else 1.0
        return f * v0, f * v1, f * v2
    # (R + R^T)/2 - c I = (1 - c) a a^T
    q = 1.0 / (1.0 - c)
    d0, d1, d2 = (R00 - c) * q, (R11 - c) * q, (R22 - c) * q
    if d0 >= d1 and d0 >= d2:
        a0 = math.sqrt(max(d0, 0.0))
        a1 = 0.5 * (R01 + R10) * q / a0
        a2 = 0.5 * (R02 + R20) * q / a0
    elif d1 >= d2:
        a1 = math.sqrt(max(d1, 0.0))
        a0 = 0.5 * (R01 + R10) * q / a1
        a2 = 0.5 * (R12 + R21) * q / a1
    else:
        a2 = math.sqrt(max(d2, 0.0))
        a0 = 0.5 * (R02 + R20) * q / a2
        a1 = 0.5 * (R12 + R21) * q / a2
    if a0 * v0 + a1 * v1 + a2 * v2 < 0.0:
        a0, a1, a2 = -a0, -a1, -a2
    return theta * a0, theta * a1, theta * a2


@nb.njit(**_JIT, inline="always")
def _evaluate(P, row, obs, act):
    """Observation, cost terms and flags of ``row`` after the (clipped) action ``act``."""
    # --- pose error: h = g_ref^-1 g = (R_ref^T R, R_ref^T (p - p_ref))
    a00, a10, a20 = row[_G_REF], row[_G_REF + 4], row[_G_REF + 8]  # columns of R_ref
    a01, a11, a21 = row[_G_REF + 1], row[_G_REF + 5], row[_G_REF + 9]
    a02, a12, a22 = row[_G_REF + 2], row[_G_REF + 6], row[_G_REF + 10]
    b00, b01, b02 = row[0], row[1], row[2]
    b10, b11, b12 = row[4], row[5], row[6]
    b20, b21, b22 = row[8], row[9], row[10]
    e0, e1, e2 = _so3_log(
        a00 * b00 + a10 * b10 + a20 * b20,
        a00 * b01 + a10 * b11 + a20 * b21,
        a00 * b02 + a10 * b12 + a20 * b22,
        a01 * b00 + a11 * b10 + a21 * b20,
        a01 * b01 + a11 * b11 + a21 * b21,
        a01 * b02 + a11 * b12 + a21 * b22,
        a02 * b00 + a12 * b10 + a22 * b20,
        a02 * b01 + a12 * b11 + a22 * b21,
        a02 * b02 + a12 * b12 + a22 * b22,
    )
    dx = row[3] - row[_G_REF + 3]
    dy = row[7] - row[_G_REF + 7]
    dz = row[11] - row[_G_REF + 11]
    e3 = a01 * dx + a11 * dy + a21 * dz
    e4 = a02 * dx + a12 * dy + a22 * dz
    L = P[_P_XI_LIMIT]
    speed = 0.0
    for r in range(6):
        speed += P[_P_SPEED_ROW + r] * row[_XI + r]
    transverse = 0.0
    speed_c = 0.0
    for r in range(6):
        d = row[_XI + r] - speed * P[_P_XI_RE + r]
        transverse += d * d
        y = _clip(row[_XI + r], L)
        obs[r] = y
        speed_c += P[_P_SPEED_ROW + r] * y
    transverse = math.sqrt(transverse)
    cost_transverse = 0.0
    for r in range(6):
        d = _clip(row[_XI + r], L) - speed_c * P[_P_XI_RE + r]  # float64, not the float32 obs
        cost_transverse += d * d
    target = row[_TARGET]
    half_t = 0.5 * row[_STEP] * P[_P_DT]
    obs[6] = target
    obs[7], obs[8] = math.cos(half_t), math.sin(half_t)
    row[_POSE], row[_POSE + 1], row[_POSE + 2] = e0, e1, e2
    row[_POSE + 3], row[_POSE + 4] = e3, e4
    cost_pose = 0.0
    for r in range(5):
        p = _clip(row[_POSE + r], P[_P_POSE_LIMIT + r])
        obs[9 + r] = p
        cost_pose += p * p
    cost_speed = (speed_c - target) * (speed_c - target)
    cost_force = 0.0
    for j in range(5):
        cost_force += act[j] * act[j]
    w = _P_WEIGHTS
    rate = (
        P[w] * cost_speed
        + P[w + 1] * cost_transverse
        + P[w + 2] * cost_pose
        + P[w + 3] * cost_force
    )
    row[_REWARD] = -P[_P_DT] * rate
    row[_SPEED] = speed
    row[_TRANSVERSE] = transverse
    row[_COST] = cost_speed
    row[_COST + 1] = cost_transverse
    row[_COST + 2] = cost_pose
    row[_COST + 3] = cost_force
    diverged = False
    for k in range(_G_REF):
        if not math.isfinite(row[k]):
            diverged = True
    for r in range(6):
        if abs(row[_XI + r]) > L:
            diverged = True
    row[_DIVERGED] = 1.0 if diverged else 0.0
    row[_TERMINATED] = row[_DIVERGED]
    row[_TRUNCATED] = 1.0 if row[_STEP] >= P[_P_MAX_STEPS] else 0.0
    penalty = 0.0
    if diverged:
        penalty = max(P[_P_MAX_STEPS] - row[_STEP], 0.0) * P[_P_DT] * rate
    row[_PENALTY] = penalty
    row[_REWARD] -= penalty


@nb.njit(cache=True, fastmath=_FAST, nogil=True, error_model="numpy")
def task_step_se3(code, I, Iinv, P, state, action, obs, active):
    """:func:`releq_gym.envs.task_kernels.task_step` for SE(3) (``action`` of shape ``(N, 5)``;
    ``code`` is accepted for the common signature and must be SE(3)'s)."""
    n = state.shape[0]
    for i in range(n):
        if active[i]:
            for j in range(5):
                if not math.isfinite(action[i, j]):
                    return i
    G = np.empty((4, 4))
    X = np.empty(6)
    F = np.empty(6)
    A = np.empty(5)
    U = np.empty(5)
    W = np.empty((16, 12))
    substeps = int(P[_P_SUBSTEPS])
    h = P[_P_DT] / substeps
    mf = P[_P_MAX_FORCE]
    for i in range(n):
        if not active[i]:
            continue
        row = state[i]
        for j in range(5):
            A[j] = min(max(action[i, j], -1.0), 1.0)
            U[j] = mf * A[j]
        for r in range(6):
            f = 0.0
            for j in range(5):
                f += P[_P_FORCES + 5 * r + j] * U[j]
            F[r] = f
            X[r] = row[_XI + r]
        for r in range(4):
            for c in range(4):
                G[r, c] = row[4 * r + c]
        step_body_se3(I, Iinv, G, X, F, h, substeps, W)
        for r in range(4):
            for c in range(4):
                row[4 * r + c] = G[r, c]
        for r in range(6):
            row[_XI + r] = X[r]
        row[_STEP] += 1.0
        for j in range(5):
            row[_FORCE + j] = U[j]
        _evaluate(P, row, obs[i], A)
    return -1


@nb.njit(**_JIT)
def task_reset_se3(code, P, state, obs, mask):
    """Evaluate freshly written rows (``g, xi, g_ref, target``; step 0): observation and info."""
    A = np.zeros(5)
    for i in range(state.shape[0]):
        if mask[i]:
            row = state[i]
            row[_STEP] = 0.0
            for j in range(5):
                row[_FORCE + j] = 0.0
            _evaluate(P, row, obs[i], A)
            row[_REWARD] = 0.0
