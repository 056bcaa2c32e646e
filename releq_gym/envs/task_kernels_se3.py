"""The compiled task kernels for SE(3) (``n = 6``, ``m = 5``, 4x4 matrices): step and reset.

The twins of :mod:`releq_gym.envs.task_kernels` (same signature, same task, same clipping, reward,
termination and charge, documented in :mod:`releq_gym.envs.task`) on the layout
``task_layout(6, 5, 4)`` (:mod:`releq_gym.envs.layout`), with the integrator
:func:`releq_gym.mechanics.kernels.integrate_block_se3` fused into the pass over each block. The single and the vector environment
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

from ..mechanics.kernels import BLOCK, FAST, ROWS_SE3, atan2, integrate_block_se3
from .layout import task_layout
from .threads import run_step

__all__ = [
    "LAYOUT",
    "task_reset_se3",
    "task_step_se3",
    "task_step_se3_parallel",
    "task_step_se3_serial",
]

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
# the block rows of the integrator's inputs (releq_gym.mechanics.kernels.ROWS_SE3)
_WG, _WX, _WF, _WIDTH = ROWS_SE3["G"], ROWS_SE3["X"], ROWS_SE3["F"], ROWS_SE3["WIDTH"]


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
    theta = atan2(s, c)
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
def _evaluate(P, state, i, obs, act, phase_c, phase_s):
    """Observation, cost terms and flags of row ``i`` after the (clipped) action ``act``."""
    # --- pose error: h = g_ref^-1 g = (R_ref^T R, R_ref^T (p - p_ref))
    a00, a10, a20 = state[i, _G_REF], state[i, _G_REF + 4], state[i, _G_REF + 8]  # columns of R_ref
    a01, a11, a21 = state[i, _G_REF + 1], state[i, _G_REF + 5], state[i, _G_REF + 9]
    a02, a12, a22 = state[i, _G_REF + 2], state[i, _G_REF + 6], state[i, _G_REF + 10]
    b00, b01, b02 = state[i, 0], state[i, 1], state[i, 2]
    b10, b11, b12 = state[i, 4], state[i, 5], state[i, 6]
    b20, b21, b22 = state[i, 8], state[i, 9], state[i, 10]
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
    dx = state[i, 3] - state[i, _G_REF + 3]
    dy = state[i, 7] - state[i, _G_REF + 7]
    dz = state[i, 11] - state[i, _G_REF + 11]
    e3 = a01 * dx + a11 * dy + a21 * dz
    e4 = a02 * dx + a12 * dy + a22 * dz
    L = P[_P_XI_LIMIT]
    speed = 0.0
    for r in range(6):
        speed += P[_P_SPEED_ROW + r] * state[i, _XI + r]
    transverse = 0.0
    speed_c = 0.0
    for r in range(6):
        d = state[i, _XI + r] - speed * P[_P_XI_RE + r]
        transverse += d * d
        y = _clip(state[i, _XI + r], L)
        obs[i, r] = y
        speed_c += P[_P_SPEED_ROW + r] * y
    transverse = math.sqrt(transverse)
    cost_transverse = 0.0
    for r in range(6):
        d = _clip(state[i, _XI + r], L) - speed_c * P[_P_XI_RE + r]  # float64, not the float32 obs
        cost_transverse += d * d
    target = state[i, _TARGET]
    obs[i, 6] = target
    obs[i, 7], obs[i, 8] = phase_c, phase_s
    state[i, _POSE], state[i, _POSE + 1], state[i, _POSE + 2] = e0, e1, e2
    state[i, _POSE + 3], state[i, _POSE + 4] = e3, e4
    cost_pose = 0.0
    for r in range(5):
        p = _clip(state[i, _POSE + r], P[_P_POSE_LIMIT + r])
        obs[i, 9 + r] = p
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
    state[i, _REWARD] = -P[_P_DT] * rate
    state[i, _SPEED] = speed
    state[i, _TRANSVERSE] = transverse
    state[i, _COST] = cost_speed
    state[i, _COST + 1] = cost_transverse
    state[i, _COST + 2] = cost_pose
    state[i, _COST + 3] = cost_force
    diverged = False
    for k in range(_G_REF):
        if not math.isfinite(state[i, k]):
            diverged = True
    for r in range(6):
        if abs(state[i, _XI + r]) > L:
            diverged = True
    state[i, _DIVERGED] = 1.0 if diverged else 0.0
    state[i, _TERMINATED] = state[i, _DIVERGED]
    state[i, _TRUNCATED] = 1.0 if state[i, _STEP] >= P[_P_MAX_STEPS] else 0.0
    penalty = 0.0
    if diverged:
        penalty = max(P[_P_MAX_STEPS] - state[i, _STEP], 0.0) * P[_P_DT] * rate
    state[i, _PENALTY] = penalty
    state[i, _REWARD] -= penalty


def task_step_se3(code, I, Iinv, P, state, action, obs, active, threads=1):
    """:func:`releq_gym.envs.task_kernels.task_step` for SE(3) (``action`` of shape ``(N, 5)``;
    ``code`` is accepted for the common signature and must be SE(3)'s)."""
    args = (code, I, Iinv, P, state, action, obs, active)
    return run_step(task_step_se3_serial, task_step_se3_parallel, args, state.shape[0], threads)


@nb.njit(**_JIT)
def _first_bad_action(action, active):
    for i in range(action.shape[0]):
        if active[i]:
            for j in range(5):
                if not math.isfinite(action[i, j]):
                    return i
    return -1


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
def task_step_se3_serial(code, I, Iinv, P, state, action, obs, active):
    """:func:`task_step_se3` on the calling thread."""
    bad = _first_bad_action(action, active)
    if bad >= 0:
        return bad
    W = np.empty(_WIDTH * BLOCK)
    for i0 in range(0, state.shape[0], BLOCK):
        _step_block(I, Iinv, P, state, action, obs, active, i0, W)
    return -1


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy", parallel=True)
def task_step_se3_parallel(code, I, Iinv, P, state, action, obs, active, threads):
    """:func:`task_step_se3` over ``threads`` threads (contiguous chunks of blocks)."""
    bad = _first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + BLOCK - 1) // BLOCK
    for chunk in nb.prange(threads):
        W = np.empty(_WIDTH * BLOCK)
        for b in range(chunk * blocks // threads, (chunk + 1) * blocks // threads):
            _step_block(I, Iinv, P, state, action, obs, active, b * BLOCK, W)
    return -1


@nb.njit(**_JIT, inline="always")
def _step_block(I, Iinv, P, state, action, obs, active, i0, W):
    """One control step of the rows of block ``i0`` (see ``task_kernels._step_block``)."""
    nb_ = min(BLOCK, state.shape[0] - i0)
    substeps = int(P[_P_SUBSTEPS])
    mf = P[_P_MAX_FORCE]
    for j in range(nb_):
        i = i0 + j
        for r in range(6):
            f = 0.0
            for k in range(5):
                f += P[_P_FORCES + 5 * r + k] * (mf * min(max(action[i, k], -1.0), 1.0))
            W[(_WF + r) * BLOCK + j] = f
            W[(_WX + r) * BLOCK + j] = state[i, _XI + r]
        for r in range(3):
            for c in range(3):
                W[(_WG + 3 * r + c) * BLOCK + j] = state[i, 4 * r + c]
            W[(_WG + 9 + r) * BLOCK + j] = state[i, 4 * r + 3]
    integrate_block_se3(I, Iinv, W, nb_, P[_P_DT] / substeps, substeps)
    for j in range(nb_):
        i = i0 + j
        if not active[i]:
            continue
        for r in range(3):
            for c in range(3):
                state[i, 4 * r + c] = W[(_WG + 3 * r + c) * BLOCK + j]
            state[i, 4 * r + 3] = W[(_WG + 9 + r) * BLOCK + j]
        for r in range(6):
            state[i, _XI + r] = W[(_WX + r) * BLOCK + j]
        state[i, _STEP] += 1.0
    _evaluate_block(P, state, action, obs, active, i0, nb_)


@nb.njit(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
def _evaluate_block(P, state, action, obs, active, i0, nb_):
    """:func:`_evaluate` of the active rows of a block, the applied forces and the phase clock
    (computed once per step count; a compiled function called once per block)."""
    mf = P[_P_MAX_FORCE]
    A = np.empty(5)
    last = -1.0
    phase_c, phase_s = 1.0, 0.0
    for i in range(i0, i0 + nb_):
        if not active[i]:
            continue
        for k in range(5):
            A[k] = min(max(action[i, k], -1.0), 1.0)
            state[i, _FORCE + k] = mf * A[k]
        step = state[i, _STEP]
        if step != last:
            half_t = 0.5 * step * P[_P_DT]
            phase_c, phase_s = math.cos(half_t), math.sin(half_t)
            last = step
        _evaluate(P, state, i, obs, A, phase_c, phase_s)


@nb.njit(**_JIT)
def task_reset_se3(code, P, state, obs, mask):
    """Evaluate freshly written rows (``g, xi, g_ref, target``; step 0): observation and info."""
    A = np.zeros(5)
    for i in range(state.shape[0]):
        if mask[i]:
            state[i, _STEP] = 0.0
            for j in range(5):
                state[i, _FORCE + j] = 0.0
            _evaluate(P, state, i, obs, A, 1.0, 0.0)
            state[i, _REWARD] = 0.0
