"""The compiled task kernels for SE(3) (``n = 6``, ``m = 5``, 4x4 matrices): step and reset.

The twins of :mod:`releq_gym.envs.task_kernels` (same signature, same task, same clipping, reward,
termination and charge, documented in :mod:`releq_gym.envs.task`) on the layout
``task_layout(6, 5, 4)`` (:mod:`releq_gym.envs.layout`), with the integrator
:func:`releq_gym.mechanics.kernels.integrate_block_se3` fused into the pass over each block and the
evaluation vectorized across its lanes (the rotation's logarithm as straight-line code: its skew
part where the angle is at most pi/2, its symmetric part beyond, selected per lane). The rows move
between the state array and the block in groups of 8 lanes as 8x8 transposes
(:func:`releq_gym._transpose.transpose8`; a group holding rows due for an autoreset, which the
step leaves as they are, is stored so with those rows copied aside and put back), element by
element in a partial group. The single and the vector environment call the same kernel, so they
agree bit for bit.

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

import numpy as np

from .._numba import nb
from .._transpose import transpose8
from ..mechanics.kernels import (
    ATAN_P,
    ATAN_Q,
    BLOCK,
    FAST,
    PI_4,
    ROWS_SE3,
    TAN_PI_8,
    integrate_block_se3,
)
from .layout import task_layout
from .task_kernels import first_bad_action, gather_reset_rows, phase_clock, scatter_reset_rows
from .threads import chunk_blocks, run_step

__all__ = [
    "LAYOUT",
    "step_blocks_se3",
    "task_autoreset_se3",
    "task_outputs_se3",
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
_EXT = LAYOUT.col_ext
_M_I = LAYOUT.m_I
_M_IINV = LAYOUT.m_Iinv
_M_FORCES = LAYOUT.m_forces
_M_SPEED_ROW = LAYOUT.m_speed_row
_M_DIAGONAL = LAYOUT.m_diagonal
_P_XI_RE6 = LAYOUT.p_xi_re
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
_P_DIAGONAL = LAYOUT.p_diagonal
_P_PHASE_N = LAYOUT.p_phase_n
_PARAM_WIDTH = LAYOUT.param_width

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
_FAST_JIT: dict[str, Any] = dict(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
# the block rows of the integrator's inputs (releq_gym.mechanics.kernels.ROWS_SE3: g's top three
# rows (R | p) row-major, the order of the state row's columns 0..11)
_WG, _WX, _WF = ROWS_SE3["G"], ROWS_SE3["X"], ROWS_SE3["F"]
# The task's rows over the integrator's dead scratch (loaded or computed after it):
# * GR (12): g_ref's top three rows, row-major (as G);
# * O (23): the state row's columns step .. termination charge in their order (step, target,
#   reward, speed, transverse, pose error (5), the four costs, force (5), terminated, truncated,
#   diverged, charge), so that they go back to the row as whole groups of 8 columns;
# * Q (14): the observation's columns in their order (clipped xi (6), target, phase clock (2),
#   clipped pose error (5)).
# Before the integrator, the first five rows hold the force inputs u = max_force * clipped action.
_GR = ROWS_SE3["E"]
_U = _GR
_O = _GR + 12
_ST, _TG, _RW = _O, _O + LAYOUT.col_target - _STEP, _O + LAYOUT.col_reward - _STEP
_SP, _TR = _O + LAYOUT.col_speed - _STEP, _O + LAYOUT.col_transverse - _STEP
_E, _C = _O + LAYOUT.col_pose - _STEP, _O + LAYOUT.col_cost_speed - _STEP
_FO, _TM = _O + LAYOUT.col_force - _STEP, _O + LAYOUT.col_terminated - _STEP
_TC, _DV = _O + LAYOUT.col_truncated - _STEP, _O + LAYOUT.col_diverged - _STEP
_PN = _O + LAYOUT.col_penalty - _STEP
_OUTPUTS = LAYOUT.col_penalty + 1 - _STEP  # 23 rows
_Q = _O + _OUTPUTS
_OBS_AT = LAYOUT.observation_layout
_Y, _QT = _Q + _OBS_AT["xi"].start, _Q + _OBS_AT["target"].start
_PC, _P = _Q + _OBS_AT["phase"].start, _Q + _OBS_AT["pose"].start
_OBS_DIM = LAYOUT.obs_dim  # 14
# per-lane systems: I and I^-1 in the integrator's rows I, IINV, the speed row after them
_LI, _LV, _LS = ROWS_SE3["I"], ROWS_SE3["IINV"], ROWS_SE3["LANES_WIDTH"]
# the clipped action (5), past every row the integrator writes: read by the force, the cost
# and the outputs
_A = _LS + 6
_WIDTH = max(_A + 5, _Q + _OBS_DIM)
_B = BLOCK
# past the block's rows, the scratch where a group's inactive rows wait (state, observation and
# the three outputs of each of 8 rows)
_STATE_WIDTH = LAYOUT.state_width
_SAVE, _SAVE_ROW = _WIDTH * _B, _STATE_WIDTH + _OBS_DIM + 3
_W_SIZE = _SAVE + 8 * _SAVE_ROW
# Groups of 8 lanes move between the state rows and the block's rows as 8x8 transposes
# (releq_gym._transpose; the element-wise loops below do the partial groups and inactive lanes).
# The column groups and their masks follow from the layout, checked here once.
if not (
    LAYOUT.col_g == 0 and _XI == 16 and _G_REF == 22 and _EXT + 6 == LAYOUT.state_width
    and _OBS_DIM == 14 and _OUTPUTS == 23 and _EXT == _PN - _O + _STEP + 1
    and _QT == _Q + 6 and _P == _Q + 9
):  # fmt: skip
    raise ImportError("task_kernels_se3: the SE(3) layout no longer matches its transposes")
_T8 = transpose8()  # 8 columns to 8 rows (or back)
_T8_ROWS4 = transpose8(rows=0x0F)  # only the first 4 of the 8 (g's third row)
_T8_ROWS5 = transpose8(rows=0x1F)  # the first 5 (the action, rows of 5 side by side)
_T8_ROWS6 = transpose8(rows=0x3F)  # the first 6 (xi)
_T8_ROWS_LAST6 = transpose8(rows=0xFC)  # the last 6 (f_ext, the row's last 6 columns)
_T8_KEEP4 = transpose8(keep=0x0F)  # into the row: only the first 4 columns of 8 change
_T8_KEEP6 = transpose8(keep=0x3F)
_T8_KEEP7 = transpose8(keep=0x7F)
_T8_OBS = transpose8(float32=True)


@nb.njit(**_JIT, inline="always")
def _clip(x, limit):
    """``x`` clipped to ``[-limit, limit]``; NaN shows at the box's edge (as in task_kernels)."""
    return limit if x != x else min(max(x, -limit), limit)


@nb.njit(**_JIT, inline="always")
def _angle_ratio(s, c):
    """``atan2(s, c)`` for ``s >= 0`` as a ratio ``T / D`` (``D > 0``), so that a caller dividing
    the angle by something divides once.

    As :func:`releq_gym.mechanics.kernels.atan2`: with ``n = min(s, |c|)``, ``d = max(s, |c|)``,
    ``atan(n / d)`` is ``atan u`` with ``u = N / D`` (``N, D = n, d``, or ``n - d, n + d`` when
    ``n > tan(pi/8) d``, and then ``pi/4`` added), and ``atan u = u + u z p(z) / q(z)`` (``z =
    u^2``) is ``N (Q + x P) / (D Q)`` with ``x = N^2`` and ``P = w^4 p(x/w)``, ``Q = w^5 q(x/w)``
    (``w = D^2``) the polynomials made homogeneous: the same approximation without the two
    divisions by ``d`` and by ``q``. For a rotation's ``s = sin t``, ``c = cos t``, ``d >= 1/sqrt
    2``, so no power overflows; ``s = c = 0`` gives ``0 / 1``."""
    ac = abs(c)
    swap = s > ac
    n = ac if swap else s
    d = s if swap else ac
    reduce = n > TAN_PI_8 * d
    N = n - d if reduce else n
    D = n + d if reduce else d
    if D == 0.0:
        N, D = 0.0, 1.0
    x, w = N * N, D * D
    w2 = w * w
    w3, w4 = w2 * w, w2 * w2
    w5 = w4 * w
    P = ATAN_P[0] * x + ATAN_P[1] * w
    P = P * x + ATAN_P[2] * w2
    P = P * x + ATAN_P[3] * w3
    P = P * x + ATAN_P[4] * w4
    Q = x + ATAN_Q[0] * w
    Q = Q * x + ATAN_Q[1] * w2
    Q = Q * x + ATAN_Q[2] * w3
    Q = Q * x + ATAN_Q[3] * w4
    Q = Q * x + ATAN_Q[4] * w5
    # atan(n / d) = base + r, r = N (Q + x P) / (D Q); the first quadrant's angle, then the second's
    r_num, den = N * (Q + x * P), D * Q
    # pi/4 and its multiples as the nearest doubles (PI_4 + PI_4_LO rounds to PI_4)
    base = PI_4 if reduce else 0.0
    sign = 1.0
    if swap:  # pi/2 - atan(n / d)
        base, sign = 2.0 * PI_4 - base, -1.0
    if c < 0.0:  # pi - the first quadrant's angle
        base, sign = 4.0 * PI_4 - base, -sign
    return base * den + sign * r_num, den


@nb.njit(**_JIT, inline="always")
def _so3_log(R00, R01, R02, R10, R11, R12, R20, R21, R22):
    """Rotation vector of ``R`` (norm in ``[0, pi]``): from the skew part where the angle is at
    most pi/2 (``c = cos t >= 0``), from the symmetric part beyond (accurate near pi).

    The skew part ``v = sin(t) a`` gives ``t v / |v|``. The symmetric part: ``(R + R^T)/2 - c I
    = (1 - c) a a^T``, so with ``p`` the largest diagonal entry (``R_pp - c >= (1 - c)/3 > 0``)
    and ``m = 1/sqrt((R_pp - c)(1 - c))`` the unit axis is ``a_p = (R_pp - c) m``, ``a_k = (R_pk +
    R_kp)/2 m``, the sign that of ``v``. The angle ``t = atan2(|v|, c)`` comes as a ratio
    (:func:`_angle_ratio`), so that ``t / |v|`` or ``t m`` takes one division: with two square
    roots, all the log divides (a vector division costs as much as a dozen multiplications).

    Straight-line code: both parts are computed in every lane and the result selected (the
    symmetric part's pivot too), so that the evaluation's loop stays vectorized when the lanes
    differ (random actions turn many vehicles past pi/2)."""
    v0, v1, v2 = 0.5 * (R21 - R12), 0.5 * (R02 - R20), 0.5 * (R10 - R01)  # sin(t) a
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = 0.5 * (R00 + R11 + R22 - 1.0)
    T, D = _angle_ratio(s, c)
    skew = c >= 0.0
    p0 = (R00 >= R11) & (R00 >= R22)
    p1 = (not p0) & (R11 >= R22)
    p2 = (not p0) & (not p1)
    k = (R00 if p0 else (R11 if p1 else R22)) - c
    # skew: f = t / s (1 at s = 0); symmetric: f = t m
    den = D * (s if skew else math.sqrt(max(k * (1.0 - c), 0.0)))
    f = T / den if den > 0.0 else 1.0
    s01, s02, s12 = 0.5 * (R01 + R10), 0.5 * (R02 + R20), 0.5 * (R12 + R21)
    a0 = k if p0 else (s01 if p1 else s02)
    a1 = k if p1 else (s01 if p0 else s12)
    a2 = k if p2 else (s02 if p0 else s12)
    if a0 * v0 + a1 * v1 + a2 * v2 < 0.0:
        a0, a1, a2 = -a0, -a1, -a2
    return (
        f * v0 if skew else f * a0,
        f * v1 if skew else f * a1,
        f * v2 if skew else f * a2,
    )


def task_step_se3(
    code, I, Iinv, P, state, action, obs, active, threads=1, model=None, out=None, outputs=True
):
    """:func:`releq_gym.envs.task_kernels.task_step` for SE(3) (``action`` of shape ``(N, 5)``;
    ``code`` is accepted for the common signature and must be SE(3)'s)."""
    M = np.zeros((0, LAYOUT.model_width)) if model is None else model
    O = np.zeros((3, state.shape[0])) if out is None else out
    args = (code, I, Iinv, P, state, action, obs, active, M, O, outputs)
    return run_step(task_step_se3_serial, task_step_se3_parallel, args, state.shape[0], threads)


@nb.njit(**_FAST_JIT)
def task_step_se3_serial(code, I, Iinv, P, state, action, obs, active, M, out, outputs):
    """:func:`task_step_se3` on the calling thread."""
    bad = first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + _B - 1) // _B
    step_blocks_se3(I, Iinv, P, state, action, obs, active, 0, blocks, M, out, outputs)
    return -1


@nb.njit(**_FAST_JIT)
def step_blocks_se3(I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs):
    """Blocks ``b0 .. b1 - 1`` (see ``task_kernels.step_blocks``)."""
    W = np.empty(_W_SIZE)
    for b in range(b0, b1):
        _step_block(I, Iinv, P, state, action, obs, active, b * _B, W, M, out, outputs)


@nb.njit(**_FAST_JIT, parallel=True)
def task_step_se3_parallel(code, I, Iinv, P, state, action, obs, active, M, out, outputs, threads):
    """:func:`task_step_se3` over ``threads`` threads (contiguous chunks of blocks)."""
    bad = first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + _B - 1) // _B
    for chunk in nb.prange(threads):
        b0, b1 = chunk_blocks(chunk, blocks, threads)
        step_blocks_se3(I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs)
    return -1


@nb.njit(**_JIT, inline="always")
def _force_rows(lanes, P, M, W, i0, nb_):
    """``F u + f_ext`` into the ``F`` rows (which hold ``f_ext``), with ``u`` from the ``U``
    rows: in a loop over the lanes alone (vectorized) with the shared forces, reading each row's
    forces from ``M`` with ``lanes`` (a literal)."""
    for r in range(6):  # row r of F (read once per row: a loop over the lanes alone)
        q, qm = _P_FORCES + 5 * r, _M_FORCES + 5 * r
        p0, p1, p2, p3, p4 = P[q], P[q + 1], P[q + 2], P[q + 3], P[q + 4]
        for j in range(nb_):
            u0, u1, u2, u3, u4 = _row5(W, _U, j)
            if lanes:
                i = i0 + j
                p0, p1, p2 = M[i, qm], M[i, qm + 1], M[i, qm + 2]
                p3, p4 = M[i, qm + 3], M[i, qm + 4]
            f = 0.0 + p0 * u0 + p1 * u1 + p2 * u2
            f = f + p3 * u3 + p4 * u4
            W[(_WF + r) * _B + j] = f + W[(_WF + r) * _B + j]


@nb.njit(**_FAST_JIT)
def _forces(P, M, W, i0, nb_):
    _force_rows(False, P, M, W, i0, nb_)


@nb.njit(**_FAST_JIT)
def _forces_lanes(P, M, W, i0, nb_):
    _force_rows(True, P, M, W, i0, nb_)


@nb.njit(**_JIT, inline="always")
def _load_state(state, i, W, j):
    for k in range(12):
        W[(_WG + k) * _B + j] = state[i, k]
    for r in range(6):
        W[(_WX + r) * _B + j] = state[i, _XI + r]


@nb.njit(**_JIT, inline="always")
def _load_state8(state, i, W, j):
    """:func:`_load_state` and ``f_ext`` of rows ``i .. i + 7`` into lanes ``j .. j + 7``."""
    s, w = i * state.shape[1], state.shape[1]
    _T8(state, s, w, W, _WG * _B + j, _B)
    _T8_ROWS4(state, s + 8, w, W, (_WG + 8) * _B + j, _B)
    _T8_ROWS6(state, s + _XI, w, W, _WX * _B + j, _B)
    _T8_ROWS_LAST6(state, s + _EXT - 2, w, W, (_WF - 2) * _B + j, _B)


@nb.njit(**_JIT, inline="always")
def _load_action(action, i, W, j, lanes):
    """The actions of rows ``i .. i + lanes - 1`` into lanes ``j ..`` of the rows ``A``."""
    for q in range(lanes):
        for k in range(5):
            W[(_A + k) * _B + j + q] = action[i + q, k]


@nb.njit(**_JIT, inline="always")
def _load_task(state, i, W, j, step):
    for k in range(12):
        W[(_GR + k) * _B + j] = state[i, _G_REF + k]
    W[_TG * _B + j] = state[i, _TARGET]
    W[_ST * _B + j] = step


@nb.njit(**_JIT, inline="always")
def _load_task8(state, i, W, j):
    """:func:`_load_task` of rows ``i .. i + 7`` into lanes ``j .. j + 7``, one step on."""
    s, w = i * state.shape[1], state.shape[1]
    _T8(state, s + _G_REF, w, W, _GR * _B + j, _B)
    _T8_ROWS4(state, s + _G_REF + 8, w, W, (_GR + 8) * _B + j, _B)
    for k in range(8):
        W[_TG * _B + j + k] = state[i + k, _TARGET]
        W[_ST * _B + j + k] = state[i + k, _STEP] + 1.0


@nb.njit(**_JIT, inline="always")
def _step_block(I, Iinv, P, state, action, obs, active, i0, W, M, out, outputs):
    """One control step of the rows of block ``i0`` (see ``task_kernels._step_block``)."""
    nb_ = min(_B, state.shape[0] - i0)
    substeps = int(P[_P_SUBSTEPS])
    lanes = M.shape[0] > 0
    # the shared matrices' flag (set once by the config), or every lane's (from their rows)
    diagonal = lanes or P[_P_DIAGONAL] != 0.0
    mf = P[_P_MAX_FORCE]
    for j in range(0, nb_ - 7, 8):
        i = i0 + j
        _load_state8(state, i, W, j)
        if (i + 7) * 5 + 8 <= action.size:  # 8 values from each row stay inside the array
            _T8_ROWS5(action, i * 5, 5, W, _A * _B + j, _B)
        else:
            _load_action(action, i, W, j, 8)
    for j in range(nb_ & ~7, nb_):
        i = i0 + j
        _load_state(state, i, W, j)
        for r in range(6):
            W[(_WF + r) * _B + j] = state[i, _EXT + r]
        _load_action(action, i, W, j, 1)
    for k in range(5):  # the clipped action (A) and the force inputs (U), a row at a time
        for j in range(nb_):  # (a loop over the lanes alone: vectorized)
            a = min(max(W[(_A + k) * _B + j], -1.0), 1.0)
            W[(_A + k) * _B + j] = a
            W[(_U + k) * _B + j] = mf * a
    if lanes:  # per-lane systems
        for j in range(nb_):
            i = i0 + j
            for r in range(6):
                W[(_LS + r) * _B + j] = M[i, _M_SPEED_ROW + r]
            for k in range(36):
                W[(_LI + k) * _B + j] = M[i, _M_I + k]
                W[(_LV + k) * _B + j] = M[i, _M_IINV + k]
            diagonal = diagonal and M[i, _M_DIAGONAL] != 0.0
    if lanes:
        _forces_lanes(P, M, W, i0, nb_)
    else:
        _forces(P, M, W, i0, nb_)
    integrate_block_se3(I, Iinv, W, nb_, P[_P_DT] / substeps, substeps, lanes, diagonal)
    for j in range(0, nb_ - 7, 8):
        _load_task8(state, i0 + j, W, j)
    for j in range(nb_ & ~7, nb_):
        i = i0 + j
        _load_task(state, i, W, j, state[i, _STEP] + 1.0)
    _evaluate_lanes(P, W, nb_, lanes, outputs)
    _store(P, state, obs, active, i0, nb_, W, True, out, outputs)


@nb.njit(**_JIT, inline="always")
def _store(P, state, obs, active, i0, nb_, W, stepped, out, outputs):
    """Write lanes back into the active rows (see ``task_kernels._store``); after a step, groups
    of 8 active lanes as transposes."""
    last = -1.0
    phase_c, phase_s = 1.0, 0.0
    for j in range(nb_):  # the phase clock's rows (Q)
        step = W[_ST * _B + j]
        if step != last:
            phase_c, phase_s = phase_clock(P, _P_PHASE_N, _PARAM_WIDTH, step, P[_P_DT])
            last = step
        W[_PC * _B + j] = phase_c
        W[(_PC + 1) * _B + j] = phase_s
    w, ow = state.shape[1], obs.shape[1]
    j = 0
    while j < nb_:
        i = i0 + j
        if stepped and j + 8 <= nb_:
            # a group of 8 as transposes, the rows of its inactive lanes (due for an autoreset: a
            # few) saved before and written back after, so that they stay as they were
            mask = _active_mask(active, i)
            if mask != 0:
                if mask != 0xFF:
                    _save_rows(state, obs, out, i, mask, W)
                _store_group(state, obs, out, i, j, W, outputs, w, ow)
                if mask != 0xFF:
                    _restore_rows(state, obs, out, i, mask, W)
            j += 8
            continue
        if active[i]:
            _store_lane(P, state, obs, i, W, j, stepped, out, outputs)
        j += 1


@nb.njit(**_JIT, inline="always")
def _active_mask(active, i):
    """Bit ``k`` set when row ``i + k`` is active (k = 0..7)."""
    mask = 0
    for k in range(8):
        mask |= (1 << k) if active[i + k] else 0
    return mask


@nb.njit(**_JIT, inline="always")
def _store_group(state, obs, out, i, j, W, outputs, w, ow):
    """Lanes ``j .. j + 7`` into rows ``i .. i + 7`` as transposes."""
    s = i * w
    _T8(W, _WG * _B + j, _B, state, s, w)
    _T8_KEEP4(W, (_WG + 8) * _B + j, _B, state, s + 8, w)
    _T8_KEEP6(W, _WX * _B + j, _B, state, s + _XI, w)
    if outputs:
        _T8(W, _O * _B + j, _B, state, s + _STEP, w)
        _T8(W, (_O + 8) * _B + j, _B, state, s + _STEP + 8, w)
        _T8_KEEP7(W, (_O + 16) * _B + j, _B, state, s + _STEP + 16, w)
    _T8_OBS(W, _Q * _B + j, _B, obs, i * ow, ow)
    _T8_OBS(W, (_Q + 6) * _B + j, _B, obs, i * ow + 6, ow)
    for k in range(8):
        if not outputs:
            state[i + k, _STEP] = W[_ST * _B + j + k]
        out[0, i + k] = W[_RW * _B + j + k]
        out[1, i + k] = W[_DV * _B + j + k]
        out[2, i + k] = W[_TC * _B + j + k]


@nb.njit(**_JIT, inline="always")
def _save_rows(state, obs, out, i, mask, W):
    """The state, observation and output rows of the inactive lanes of the group at row ``i``
    into the scratch past the block's rows."""
    for k in range(8):
        if not (mask >> k) & 1:
            q = _SAVE + k * _SAVE_ROW
            for c in range(_STATE_WIDTH):
                W[q + c] = state[i + k, c]
            for c in range(_OBS_DIM):
                W[q + _STATE_WIDTH + c] = obs[i + k, c]
            W[q + _SAVE_ROW - 3] = out[0, i + k]
            W[q + _SAVE_ROW - 2] = out[1, i + k]
            W[q + _SAVE_ROW - 1] = out[2, i + k]


@nb.njit(**_JIT, inline="always")
def _restore_rows(state, obs, out, i, mask, W):
    """:func:`_save_rows` undone: the rows as they were."""
    for k in range(8):
        if not (mask >> k) & 1:
            q = _SAVE + k * _SAVE_ROW
            for c in range(_STATE_WIDTH):
                state[i + k, c] = W[q + c]
            for c in range(_OBS_DIM):
                obs[i + k, c] = W[q + _STATE_WIDTH + c]
            out[0, i + k] = W[q + _SAVE_ROW - 3]
            out[1, i + k] = W[q + _SAVE_ROW - 2]
            out[2, i + k] = W[q + _SAVE_ROW - 1]


@nb.njit(**_JIT, inline="always")
def _store_lane(P, state, obs, i, W, j, stepped, out, outputs):
    """Lane ``j`` into row ``i``, element by element."""
    if stepped:
        for k in range(12):
            state[i, k] = W[(_WG + k) * _B + j]
        for r in range(6):
            state[i, _XI + r] = W[(_WX + r) * _B + j]
        out[0, i] = W[_RW * _B + j]
        out[1, i] = W[_DV * _B + j]
        out[2, i] = W[_TC * _B + j]
    state[i, _STEP] = W[_ST * _B + j]
    if outputs:
        _store_outputs(P, state, i, W, j, stepped)
    for r in range(_OBS_DIM):
        obs[i, r] = W[(_Q + r) * _B + j]


@nb.njit(**_JIT, inline="always")
def _store_outputs(P, state, i, W, j, stepped):
    """The output columns of row ``i`` from lane ``j`` (see ``task_kernels._store_outputs``):
    the rows ``O`` but the step count, and no reward before a step."""
    for r in range(1, _OUTPUTS):
        state[i, _STEP + r] = W[(_O + r) * _B + j]
    if not stepped:
        state[i, _REWARD] = 0.0


@nb.njit(**_JIT, inline="always")
def _relative_rotation(W, j):
    """``R_h = R_ref^T R`` of lane ``j`` (a 9-tuple, row-major)."""
    a = (
        W[_GR * _B + j], W[(_GR + 1) * _B + j], W[(_GR + 2) * _B + j],
        W[(_GR + 4) * _B + j], W[(_GR + 5) * _B + j], W[(_GR + 6) * _B + j],
        W[(_GR + 8) * _B + j], W[(_GR + 9) * _B + j], W[(_GR + 10) * _B + j],
    )  # fmt: skip
    b = (
        W[_WG * _B + j], W[(_WG + 1) * _B + j], W[(_WG + 2) * _B + j],
        W[(_WG + 4) * _B + j], W[(_WG + 5) * _B + j], W[(_WG + 6) * _B + j],
        W[(_WG + 8) * _B + j], W[(_WG + 9) * _B + j], W[(_WG + 10) * _B + j],
    )  # fmt: skip
    return (
        a[0] * b[0] + a[3] * b[3] + a[6] * b[6],
        a[0] * b[1] + a[3] * b[4] + a[6] * b[7],
        a[0] * b[2] + a[3] * b[5] + a[6] * b[8],
        a[1] * b[0] + a[4] * b[3] + a[7] * b[6],
        a[1] * b[1] + a[4] * b[4] + a[7] * b[7],
        a[1] * b[2] + a[4] * b[5] + a[7] * b[8],
        a[2] * b[0] + a[5] * b[3] + a[8] * b[6],
        a[2] * b[1] + a[5] * b[4] + a[8] * b[7],
        a[2] * b[2] + a[5] * b[5] + a[8] * b[8],
    )


@nb.njit(**_FAST_JIT)
def _evaluate_lanes(P, W, nb_, lanes, outputs=True):
    """Observation, cost terms and flags of every lane (the pose error's rotation vector by
    :func:`_so3_log`), vectorized across the lanes; without ``outputs`` only the rows the step
    stores then (reward, flags, step, observation: see :func:`_costs_body`)."""
    for j in range(nb_):
        h = _relative_rotation(W, j)
        e0, e1, e2 = _so3_log(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8])
        W[_E * _B + j], W[(_E + 1) * _B + j], W[(_E + 2) * _B + j] = e0, e1, e2
        dx = W[(_WG + 3) * _B + j] - W[(_GR + 3) * _B + j]
        dy = W[(_WG + 7) * _B + j] - W[(_GR + 7) * _B + j]
        dz = W[(_WG + 11) * _B + j] - W[(_GR + 11) * _B + j]
        W[(_E + 3) * _B + j] = (
            W[(_GR + 1) * _B + j] * dx + W[(_GR + 5) * _B + j] * dy + W[(_GR + 9) * _B + j] * dz
        )
        W[(_E + 4) * _B + j] = (
            W[(_GR + 2) * _B + j] * dx + W[(_GR + 6) * _B + j] * dy + W[(_GR + 10) * _B + j] * dz
        )
    if lanes:
        if outputs:
            _costs_lanes(P, W, nb_)
        else:
            _costs_lanes_lazy(P, W, nb_)
    elif outputs:
        _costs(P, W, nb_)
    else:
        _costs_lazy(P, W, nb_)


@nb.njit(**_JIT, inline="always")
def _row6(W, row, j):
    q = row * _B + j
    return W[q], W[q + _B], W[q + 2 * _B], W[q + 3 * _B], W[q + 4 * _B], W[q + 5 * _B]


@nb.njit(**_JIT, inline="always")
def _row5(W, row, j):
    q = row * _B + j
    return W[q], W[q + _B], W[q + 2 * _B], W[q + 3 * _B], W[q + 4 * _B]


@nb.njit(**_FAST_JIT)
def _costs(P, W, nb_):
    """The rest of the evaluation, from the pose error rows (vectorized across the lanes; the
    parameters are read once, before the loop, so that the loop touches ``W`` alone)."""
    _costs_body(False, True, P, W, nb_)


@nb.njit(**_FAST_JIT)
def _costs_lanes(P, W, nb_):
    """:func:`_costs` with each lane's speed row from its rows."""
    _costs_body(True, True, P, W, nb_)


@nb.njit(**_FAST_JIT)
def _costs_lazy(P, W, nb_):
    """:func:`_costs` without the output rows."""
    _costs_body(False, False, P, W, nb_)


@nb.njit(**_FAST_JIT)
def _costs_lanes_lazy(P, W, nb_):
    """:func:`_costs_lanes` without the output rows."""
    _costs_body(True, False, P, W, nb_)


@nb.njit(**_JIT, inline="always")
def _costs_body(lanes, outputs, P, W, nb_):
    """The cost terms, reward, flags and observation rows of every lane; with ``outputs`` (a
    literal) also the rows only the output columns take (the unclipped speed, the transverse
    velocity, the four costs, the force, ``terminated``, the charge): a step without them
    stores none (``info`` computes them on its first read, :func:`task_outputs_se3`)."""
    L = P[_P_XI_LIMIT]
    dt, max_steps = P[_P_DT], P[_P_MAX_STEPS]
    w0, w1, w2, w3 = P[_P_WEIGHTS], P[_P_WEIGHTS + 1], P[_P_WEIGHTS + 2], P[_P_WEIGHTS + 3]
    s0, s1, s2 = P[_P_SPEED_ROW], P[_P_SPEED_ROW + 1], P[_P_SPEED_ROW + 2]
    s3, s4, s5 = P[_P_SPEED_ROW + 3], P[_P_SPEED_ROW + 4], P[_P_SPEED_ROW + 5]
    z0, z1, z2 = P[_P_XI_RE], P[_P_XI_RE + 1], P[_P_XI_RE + 2]
    z3, z4, z5 = P[_P_XI_RE + 3], P[_P_XI_RE + 4], P[_P_XI_RE + 5]
    m0, m1, m2 = P[_P_POSE_LIMIT], P[_P_POSE_LIMIT + 1], P[_P_POSE_LIMIT + 2]
    m3, m4 = P[_P_POSE_LIMIT + 3], P[_P_POSE_LIMIT + 4]
    mf = P[_P_MAX_FORCE]
    for j in range(nb_):
        x0, x1, x2, x3, x4, x5 = _row6(W, _WX, j)
        if lanes:
            q0, q1, q2, q3, q4, q5 = _row6(W, _LS, j)
        else:
            q0, q1, q2, q3, q4, q5 = s0, s1, s2, s3, s4, s5
        y0, y1, y2 = _clip(x0, L), _clip(x1, L), _clip(x2, L)
        y3, y4, y5 = _clip(x3, L), _clip(x4, L), _clip(x5, L)
        speed_c = q0 * y0 + q1 * y1 + q2 * y2 + q3 * y3 + q4 * y4 + q5 * y5
        d0, d1, d2 = y0 - speed_c * z0, y1 - speed_c * z1, y2 - speed_c * z2
        d3, d4, d5 = y3 - speed_c * z3, y4 - speed_c * z4, y5 - speed_c * z5
        cost_transverse = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3 + d4 * d4 + d5 * d5
        e0, e1, e2, e3, e4 = _row5(W, _E, j)
        p0, p1, p2 = _clip(e0, m0), _clip(e1, m1), _clip(e2, m2)
        p3, p4 = _clip(e3, m3), _clip(e4, m4)
        cost_pose = p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3 + p4 * p4
        target = W[_TG * _B + j]
        cost_speed = (speed_c - target) * (speed_c - target)
        a0, a1, a2, a3, a4 = _row5(W, _A, j)
        cost_force = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3 + a4 * a4
        rate = w0 * cost_speed + w1 * cost_transverse + w2 * cost_pose + w3 * cost_force
        finite = (
            math.isfinite(x0) & math.isfinite(x1) & math.isfinite(x2)
            & math.isfinite(x3) & math.isfinite(x4) & math.isfinite(x5)
        )  # fmt: skip
        for r in range(12):
            finite = finite & math.isfinite(W[(_WG + r) * _B + j])
        out = (abs(x0) > L) | (abs(x1) > L) | (abs(x2) > L)
        out = out | (abs(x3) > L) | (abs(x4) > L) | (abs(x5) > L)
        diverged = (not finite) | out
        step = W[_ST * _B + j]
        penalty = max(max_steps - step, 0.0) * dt * rate if diverged else 0.0
        W[_Y * _B + j], W[(_Y + 1) * _B + j], W[(_Y + 2) * _B + j] = y0, y1, y2
        W[(_Y + 3) * _B + j], W[(_Y + 4) * _B + j], W[(_Y + 5) * _B + j] = y3, y4, y5
        W[_P * _B + j], W[(_P + 1) * _B + j], W[(_P + 2) * _B + j] = p0, p1, p2
        W[(_P + 3) * _B + j], W[(_P + 4) * _B + j] = p3, p4
        W[_RW * _B + j] = -dt * rate - penalty
        W[_DV * _B + j] = 1.0 if diverged else 0.0
        W[_TC * _B + j] = 1.0 if step >= max_steps else 0.0
        W[_QT * _B + j] = target
        if outputs:
            speed = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
            d0, d1, d2 = x0 - speed * z0, x1 - speed * z1, x2 - speed * z2
            d3, d4, d5 = x3 - speed * z3, x4 - speed * z4, x5 - speed * z5
            transverse = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3 + d4 * d4 + d5 * d5
            W[_SP * _B + j] = speed
            W[_TR * _B + j] = math.sqrt(transverse)
            W[_C * _B + j] = cost_speed
            W[(_C + 1) * _B + j] = cost_transverse
            W[(_C + 2) * _B + j] = cost_pose
            W[(_C + 3) * _B + j] = cost_force
            W[_TM * _B + j] = 1.0 if diverged else 0.0
            W[_PN * _B + j] = penalty
            W[_FO * _B + j], W[(_FO + 1) * _B + j] = mf * a0, mf * a1
            W[(_FO + 2) * _B + j], W[(_FO + 3) * _B + j] = mf * a2, mf * a3
            W[(_FO + 4) * _B + j] = mf * a4


@nb.njit(**_FAST_JIT)
def task_reset_se3(code, P, state, obs, M):
    """Evaluate every row of ``state``, freshly written (``g, xi, g_ref, target``; step 0):
    observation and info (reward 0, no force). :meth:`releq_gym.envs.config.TaskConfig.reset_rows`
    gathers the rows a reset concerns."""
    mask = np.ones(state.shape[0], dtype=np.bool_)
    lanes = M.shape[0] > 0
    no_out = np.empty((3, 0))
    no_action = np.empty((0, 5))
    W = np.empty(_W_SIZE)
    for i0 in range(0, state.shape[0], _B):
        nb_ = min(_B, state.shape[0] - i0)
        for j in range(nb_):
            _load_lane(state, i0 + j, W, j, 0.0, no_action, M, lanes)
        _evaluate_lanes(P, W, nb_, lanes)
        _store(P, state, obs, mask, i0, nb_, W, False, no_out, True)


@nb.njit(**_FAST_JIT)
def task_outputs_se3(code, P, state, action, M):
    """:func:`releq_gym.envs.task_kernels.task_outputs` for SE(3)."""
    lanes = M.shape[0] > 0
    W = np.empty(_W_SIZE)
    for i0 in range(0, state.shape[0], _B):
        nb_ = min(_B, state.shape[0] - i0)
        for j in range(nb_):
            i = i0 + j
            _load_lane(state, i, W, j, state[i, _STEP], action, M, lanes)
        _evaluate_lanes(P, W, nb_, lanes)
        for j in range(nb_):
            i = i0 + j
            _store_outputs(P, state, i, W, j, state[i, _STEP] > 0.0)


@nb.njit(**_JIT, inline="always")
def _load_lane(state, i, W, j, step, action, M, lanes):
    """Lane ``j`` of an evaluation of row ``i`` (see ``task_kernels._load_lane``)."""
    _load_state(state, i, W, j)
    _load_task(state, i, W, j, step)
    stepped = step > 0.0
    for k in range(5):
        W[(_A + k) * _B + j] = min(max(action[i, k], -1.0), 1.0) if stepped else 0.0
    if lanes:
        for r in range(6):
            W[(_LS + r) * _B + j] = M[i, _M_SPEED_ROW + r]


@nb.njit(**_FAST_JIT)
def task_autoreset_se3(code, P, state, obs, M, rows, u, ranges, out):
    """:func:`releq_gym.envs.task_kernels.task_autoreset` for SE(3) (4x4 ``g``, 6-vector ``xi``)."""
    sub, sub_obs, sub_model = gather_reset_rows(
        P, state, obs, M, rows, u, ranges, 4, 6, _G_REF, _XI, _TARGET, _P_XI_RE6
    )
    task_reset_se3(code, P, sub, sub_obs, sub_model)
    scatter_reset_rows(state, obs, out, rows, sub, sub_obs)
