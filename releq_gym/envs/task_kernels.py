"""The compiled task kernels: one control step (clip, integrate, observe, reward, flag) over a batch.

:func:`task_step` advances every active row of a state array (:mod:`releq_gym.envs.layout`) by one
control step; :func:`task_reset` evaluates freshly written rows. The single environment calls them
with a batch of one and the vector environment with a batch of ``N``, so both produce the same
numbers bit for bit.

One pass per block of :data:`~releq_gym.mechanics.kernels.BLOCK` rows: the rows' ``g``, ``xi`` and
forces are loaded into the block's structure-of-arrays scratch, integrated
(:func:`releq_gym.mechanics.kernels.integrate_block`), then the task's inputs (``g_ref``, target,
step, clipped action) are loaded into the integrator's dead scratch rows and the observation, cost
terms and flags of every lane are computed in one vectorized loop (:func:`_evaluate_lanes`: the
pose error of :mod:`releq_gym.mechanics.pose` and :func:`~releq_gym.mechanics.kernels.atan2`,
every branch a select), and stored into the rows. The reward, termination and its charge are
documented in :mod:`releq_gym.envs.task`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._numba import nb
from ..mechanics.kernels import BLOCK, FAST, ROWS_3, atan2, integrate_block
from .layout import (
    COL_COST_FORCE,
    COL_COST_POSE,
    COL_COST_SPEED,
    COL_COST_TRANSVERSE,
    COL_DIVERGED,
    COL_EXT,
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
    M_FORCES,
    M_I,
    M_IINV,
    M_SPEED_ROW,
    MODEL_WIDTH,
    P_DT,
    P_FORCES,
    P_MAX_FORCE,
    P_MAX_STEPS,
    P_PHASE_N,
    P_POSE_LIMIT,
    P_SPEED_ROW,
    P_SUBSTEPS,
    P_WEIGHTS,
    P_XI_LIMIT,
    P_XI_RE,
    PARAM_WIDTH,
)
from .threads import chunk_blocks, run_step

__all__ = [
    "no_model",
    "phase_clock",
    "phase_table",
    "gather_reset_rows",
    "scatter_reset_rows",
    "step_blocks",
    "task_autoreset",
    "task_outputs",
    "task_reset",
    "task_step",
    "task_step_parallel",
    "task_step_serial",
]

_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
_FAST_JIT: dict[str, Any] = dict(cache=True, fastmath=FAST, nogil=True, error_model="numpy")

# the block rows of the integrator's inputs (releq_gym.mechanics.kernels.ROWS_3)
_G, _X, _F = ROWS_3["G"], ROWS_3["X"], ROWS_3["F"]
# the task's rows, over the integrator's scratch (dead once a step is integrated): inputs g_ref (9),
# target, step, clipped action (2); outputs clipped xi (3), clipped pose error (2), pose error
# (2), speed, transverse, reward, the four costs, diverged, truncated, termination charge
_GR = ROWS_3["E"]
_TG, _ST, _A = _GR + 9, _GR + 10, _GR + 11
_Y, _P, _E = _GR + 13, _GR + 16, _GR + 18
_SP, _TR, _RW, _C, _DV, _TC, _PN = (
    _GR + 20,
    _GR + 21,
    _GR + 22,
    _GR + 23,
    _GR + 27,
    _GR + 28,
    _GR + 29,
)
# per-lane systems (a model array with rows): I and I^-1 in the integrator's rows I, IINV, the
# speed row after them
_LI, _LV, _LS = ROWS_3["I"], ROWS_3["IINV"], ROWS_3["LANES_WIDTH"]
_WIDTH = max(_LS + 3, _GR + 30)
_B = BLOCK


# ---------------------------------------------------------------------------- kernels
def no_model(width: int = MODEL_WIDTH) -> np.ndarray:
    """The empty model array: every row simulates the shared system."""
    return np.zeros((0, width))


def task_step(
    code, I, Iinv, P, state, action, obs, active, threads=1, model=None, out=None, outputs=True
):
    """Advance every active row by one control step of ``action[i]`` (shape ``(N, 2)``).

    Returns -1, or the index of the first active row with a non-finite action (then nothing has
    been changed). Actions are clipped to ``[-1, 1]``; the force ``F u + f_ext`` (``u = max_force *
    action``, ``f_ext`` the row's external force columns) is held over the step (``substeps``
    internal RKMK4 steps). ``model`` (``(N, MODEL_WIDTH)``, :mod:`releq_gym.envs.layout`) gives
    every row a system of its own (``I``, ``I^{-1}``, forces, speed row); ``None`` or an empty one:
    the shared ``I``, ``Iinv`` and ``P`` for all. The rows go through the compiled pass in
    blocks, split over ``threads`` threads when threads pay (:func:`releq_gym.envs.threads.run_step`,
    :func:`task_step_parallel`); a row's result does not depend on the thread count, its block or
    its lane. ``out`` (``(3, N)``, optional) receives each stepped row's reward, termination and
    truncation flags (1.0 or 0.0), as contiguous rows the vector environment returns.
    ``outputs=False`` leaves the output columns of the state (the ``info`` values: force, pose
    error, speed, costs, reward, flags) as they were: :func:`task_outputs` computes them later
    from the state and ``action``, the same numbers.
    """
    M = no_model() if model is None else model
    O = np.zeros((3, state.shape[0])) if out is None else out
    args = (code, I, Iinv, P, state, action, obs, active, M, O, outputs)
    return run_step(task_step_serial, task_step_parallel, args, state.shape[0], threads)


@nb.njit(**_JIT)
def first_bad_action(action, active):
    """The first active row of ``action`` with a non-finite entry, or -1: a branch-free pass over
    every entry first (a vectorized loop), the rows scanned only when it finds one."""
    flat = action.ravel()
    finite = True
    for k in range(flat.size):
        finite = finite & math.isfinite(flat[k])
    if finite:
        return -1
    for i in range(action.shape[0]):
        if active[i]:
            for j in range(action.shape[1]):
                if not math.isfinite(action[i, j]):
                    return i
    return -1


@nb.njit(**_FAST_JIT)
def task_step_serial(code, I, Iinv, P, state, action, obs, active, M, out, outputs):
    """:func:`task_step` on the calling thread."""
    bad = first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + _B - 1) // _B
    step_blocks(code, I, Iinv, P, state, action, obs, active, 0, blocks, M, out, outputs)
    return -1


@nb.njit(**_FAST_JIT)
def step_blocks(code, I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs):
    """Blocks ``b0 .. b1 - 1``: the serial step, and each thread's chunk of the parallel one (a
    function of its own, so that the chunk is compiled as the serial step is: inlined into the
    ``prange`` body, the same code ran slower per row than the serial step)."""
    W = np.empty(_WIDTH * _B)
    for b in range(b0, b1):
        _step_block(code, I, Iinv, P, state, action, obs, active, b * _B, W, M, out, outputs)


@nb.njit(**_FAST_JIT, parallel=True)
def task_step_parallel(code, I, Iinv, P, state, action, obs, active, M, out, outputs, threads):
    """:func:`task_step` with the blocks split into ``threads`` contiguous chunks, one per thread
    (numba's ``prange``)."""
    bad = first_bad_action(action, active)
    if bad >= 0:
        return bad
    blocks = (state.shape[0] + _B - 1) // _B
    for chunk in nb.prange(threads):
        b0, b1 = chunk_blocks(chunk, blocks, threads)
        step_blocks(code, I, Iinv, P, state, action, obs, active, b0, b1, M, out, outputs)
    return -1


@nb.njit(**_JIT, inline="always")
def _step_block(code, I, Iinv, P, state, action, obs, active, i0, W, M, out, outputs):
    """One control step of rows ``i0 .. i0 + BLOCK - 1`` (fewer at the end)."""
    nb_ = min(_B, state.shape[0] - i0)
    substeps = int(P[P_SUBSTEPS])
    lanes = M.shape[0] > 0
    for j in range(nb_):  # the rows into the lanes: clipped action (in the A rows), external force
        i = i0 + j
        W[_A * _B + j] = min(max(action[i, 0], -1.0), 1.0)
        W[(_A + 1) * _B + j] = min(max(action[i, 1], -1.0), 1.0)
        for r in range(3):
            if lanes:
                W[(_LS + r) * _B + j] = M[i, M_SPEED_ROW + r]
            W[(_F + r) * _B + j] = state[i, COL_EXT + r]
            W[(_X + r) * _B + j] = state[i, COL_XI + r]
            for c in range(3):
                W[(_G + 3 * r + c) * _B + j] = state[i, 3 * r + c]
        if lanes:
            for k in range(9):
                W[(_LI + k) * _B + j] = M[i, M_I + k]
                W[(_LV + k) * _B + j] = M[i, M_IINV + k]
    if lanes:
        _forces_lanes(P, M, W, i0, nb_)
    else:
        _forces(P, M, W, i0, nb_)
    integrate_block(code, I, Iinv, W, nb_, P[P_DT] / substeps, substeps, lanes)
    for j in range(nb_):
        i = i0 + j
        _load_task(state, i, W, j, state[i, COL_STEP] + 1.0)
        W[_A * _B + j] = min(max(action[i, 0], -1.0), 1.0)
        W[(_A + 1) * _B + j] = min(max(action[i, 1], -1.0), 1.0)
    _evaluate_lanes(code, P, W, nb_, lanes, outputs)
    _store(P, state, obs, active, i0, nb_, W, True, out, outputs)


@nb.njit(**_JIT, inline="always")
def _force_rows(lanes, P, M, W, i0, nb_):
    """``F u + f_ext`` into the ``F`` rows (which hold ``f_ext``), with ``u = max_force`` times the
    clipped action of the ``A`` rows: in a loop over the lanes alone (vectorized) with the shared
    forces, reading each row's forces from ``M`` with ``lanes`` (a literal)."""
    mf = P[P_MAX_FORCE]
    for r in range(3):  # row r of F (read once per row: a loop over the lanes alone)
        q, qm = P_FORCES + 2 * r, M_FORCES + 2 * r
        p0, p1 = P[q], P[q + 1]
        for j in range(nb_):
            u0, u1 = mf * W[_A * _B + j], mf * W[(_A + 1) * _B + j]
            if lanes:
                i = i0 + j
                p0, p1 = M[i, qm], M[i, qm + 1]
            W[(_F + r) * _B + j] = (p0 * u0 + p1 * u1) + W[(_F + r) * _B + j]


@nb.njit(**_FAST_JIT)
def _forces(P, M, W, i0, nb_):
    _force_rows(False, P, M, W, i0, nb_)


@nb.njit(**_FAST_JIT)
def _forces_lanes(P, M, W, i0, nb_):
    _force_rows(True, P, M, W, i0, nb_)


@nb.njit(**_JIT, inline="always")
def _load_task(state, i, W, j, step):
    for k in range(9):
        W[(_GR + k) * _B + j] = state[i, COL_G_REF + k]
    W[_TG * _B + j] = state[i, COL_TARGET]
    W[_ST * _B + j] = step


@nb.njit(**_JIT, inline="always")
def _store(P, state, obs, active, i0, nb_, W, stepped, out, outputs):
    """Write lanes ``0 .. nb_ - 1`` back into the active rows ``i0 + j``: the integrated ``g`` and
    ``xi`` (``stepped``), the step count, the observation (its phase clock ``cos``/``sin`` of
    ``t/2`` computed once per distinct step count), the step's reward and flags into ``out``
    (``stepped``), and the output columns (:func:`_store_outputs`) when ``outputs``."""
    last = -1.0
    phase_c, phase_s = 1.0, 0.0
    for j in range(nb_):
        i = i0 + j
        if not active[i]:
            continue
        if stepped:
            for k in range(9):
                state[i, k] = W[(_G + k) * _B + j]
            for k in range(3):
                state[i, COL_XI + k] = W[(_X + k) * _B + j]
            out[0, i] = W[_RW * _B + j]
            out[1, i] = W[_DV * _B + j]
            out[2, i] = W[_TC * _B + j]
        step = W[_ST * _B + j]
        state[i, COL_STEP] = step
        if outputs:
            _store_outputs(P, state, i, W, j, stepped)
        if step != last:
            phase_c, phase_s = phase_clock(P, P_PHASE_N, PARAM_WIDTH, step, P[P_DT])
            last = step
        obs[i, 0] = W[_Y * _B + j]
        obs[i, 1] = W[(_Y + 1) * _B + j]
        obs[i, 2] = W[(_Y + 2) * _B + j]
        obs[i, 3] = W[_TG * _B + j]
        obs[i, 4], obs[i, 5] = phase_c, phase_s
        obs[i, 6] = W[_P * _B + j]
        obs[i, 7] = W[(_P + 1) * _B + j]


@nb.njit(**_JIT, inline="always")
def _store_outputs(P, state, i, W, j, stepped):
    """The output columns of row ``i`` (force, pose error, speed, transverse velocity, costs,
    reward, flags, termination charge) from lane ``j``; the reward is 0 unless ``stepped``."""
    mf = P[P_MAX_FORCE]
    state[i, COL_FORCE] = mf * W[_A * _B + j]
    state[i, COL_FORCE + 1] = mf * W[(_A + 1) * _B + j]
    state[i, COL_POSE] = W[_E * _B + j]
    state[i, COL_POSE + 1] = W[(_E + 1) * _B + j]
    state[i, COL_SPEED] = W[_SP * _B + j]
    state[i, COL_TRANSVERSE] = W[_TR * _B + j]
    state[i, COL_COST_SPEED] = W[_C * _B + j]
    state[i, COL_COST_TRANSVERSE] = W[(_C + 1) * _B + j]
    state[i, COL_COST_POSE] = W[(_C + 2) * _B + j]
    state[i, COL_COST_FORCE] = W[(_C + 3) * _B + j]
    state[i, COL_REWARD] = W[_RW * _B + j] if stepped else 0.0
    state[i, COL_DIVERGED] = W[_DV * _B + j]
    state[i, COL_TERMINATED] = W[_DV * _B + j]
    state[i, COL_TRUNCATED] = W[_TC * _B + j]
    state[i, COL_PENALTY] = W[_PN * _B + j]


@nb.njit(**_JIT)
def phase_table(P, at, count, dt):
    """Write ``cos, sin`` of ``t/2 = 0.5 k dt`` for ``k = 0 .. count - 1`` into ``P[at:]`` (pairs),
    the same numbers :func:`phase_clock` computes without the table."""
    for k in range(count):
        half_t = 0.5 * float(k) * dt
        P[at + 2 * k] = math.cos(half_t)
        P[at + 2 * k + 1] = math.sin(half_t)


@nb.njit(**_JIT, inline="always")
def phase_clock(P, n_at, at, step, dt):
    """``(cos, sin)`` of ``t/2`` at the step count ``step``: from the table in ``P`` when it has
    that entry (``P[n_at]`` entries from ``P[at]``), else computed."""
    if step < P[n_at]:
        k = at + 2 * int(step)
        return P[k], P[k + 1]
    half_t = 0.5 * step * dt
    return math.cos(half_t), math.sin(half_t)


@nb.njit(**_JIT, inline="always")
def _clip(x, limit):
    """``x`` clipped to ``[-limit, limit]``; NaN (a diverged state) shows at the box's edge, the
    largest error it can show: a diverged state never looks like perfect tracking (0 would)."""
    return limit if x != x else min(max(x, -limit), limit)


@nb.njit(**_FAST_JIT)
def _evaluate_lanes(code, P, W, nb_, lanes, outputs=True):
    """:func:`_evaluate_body` for the block's group (a compiled function per group, called once per
    block: inlined into the step it would slow the integrator's loops); ``outputs=False`` for a step
    that leaves the output columns to :func:`task_outputs`."""
    if outputs:
        _evaluate_group(code, True, P, W, nb_, lanes)
    else:
        _evaluate_group(code, False, P, W, nb_, lanes)


@nb.njit(**_JIT, inline="always")
def _evaluate_group(code, outputs, P, W, nb_, lanes):
    """:func:`_evaluate_body` with the group (``code``) and ``lanes`` as literals."""
    if lanes:
        if code == 0:
            _evaluate_body(0, True, outputs, P, W, nb_)
        else:
            _evaluate_body(1, True, outputs, P, W, nb_)
    elif code == 0:
        _evaluate_body(0, False, outputs, P, W, nb_)
    else:
        _evaluate_body(1, False, outputs, P, W, nb_)


@nb.njit(**_JIT, inline="always")
def _evaluate_body(code, lanes, outputs, P, W, nb_):
    """Observation, cost terms and flags of every lane: straight-line code (branches as selects),
    vectorized across the lanes (``lanes``: each lane's speed row from its rows). Without
    ``outputs`` (a literal) only the rows the step stores then: the observation's, the reward,
    the flags (not the pose error, the speed, the transverse velocity, the costs)."""
    L = P[P_XI_LIMIT]
    lim0, lim1 = P[P_POSE_LIMIT], P[P_POSE_LIMIT + 1]
    sr0, sr1, sr2 = P[P_SPEED_ROW], P[P_SPEED_ROW + 1], P[P_SPEED_ROW + 2]
    z0, z1, z2 = P[P_XI_RE], P[P_XI_RE + 1], P[P_XI_RE + 2]
    w0, w1, w2, w3 = P[P_WEIGHTS], P[P_WEIGHTS + 1], P[P_WEIGHTS + 2], P[P_WEIGHTS + 3]
    dt, max_steps = P[P_DT], P[P_MAX_STEPS]
    for j in range(nb_):
        g0, g1, g2 = W[_G * _B + j], W[(_G + 1) * _B + j], W[(_G + 2) * _B + j]
        g3, g4, g5 = W[(_G + 3) * _B + j], W[(_G + 4) * _B + j], W[(_G + 5) * _B + j]
        g6, g7, g8 = W[(_G + 6) * _B + j], W[(_G + 7) * _B + j], W[(_G + 8) * _B + j]
        x0, x1, x2 = W[_X * _B + j], W[(_X + 1) * _B + j], W[(_X + 2) * _B + j]
        # --- transverse pose error (releq_gym.mechanics.pose, whose formulas this inlines)
        if code == 0:
            # q = R^T R_ref e3; the error is the rotation vector (theta / s) (q1, -q0) of angle
            # theta = angle(q, e3) (pose.pose_error on SO(3)); at s = 0: 0, or pi about e1
            r0, r1, r2 = W[(_GR + 2) * _B + j], W[(_GR + 5) * _B + j], W[(_GR + 8) * _B + j]
            q0 = g0 * r0 + g3 * r1 + g6 * r2
            q1 = g1 * r0 + g4 * r1 + g7 * r2
            q2 = g2 * r0 + g5 * r1 + g8 * r2
            s = math.sqrt(q0 * q0 + q1 * q1)
            theta = atan2(s, q2)
            f = theta / s
            positive = s > 0.0
            e0 = f * q1 if positive else (0.0 if q2 >= 0.0 else (math.pi if q2 < 0.0 else q2))
            e1 = -f * q0 if positive else (0.0 if q2 == q2 else q2)
        else:
            c00, c01 = W[_GR * _B + j], W[(_GR + 1) * _B + j]
            c10, c11 = W[(_GR + 3) * _B + j], W[(_GR + 4) * _B + j]
            h00 = c00 * g0 + c10 * g3
            h10 = c01 * g0 + c11 * g3
            e0 = atan2(h10, h00)
            e0 = math.pi if e0 == -math.pi else e0
            dx = g2 - W[(_GR + 2) * _B + j]
            dy = g5 - W[(_GR + 5) * _B + j]
            e1 = c00 * dx + c10 * dy
        if lanes:
            q0, q1, q2 = W[_LS * _B + j], W[(_LS + 1) * _B + j], W[(_LS + 2) * _B + j]
        else:
            q0, q1, q2 = sr0, sr1, sr2
        # --- what the agent sees (clipped into the box); the reward is a function of it
        y0, y1, y2 = _clip(x0, L), _clip(x1, L), _clip(x2, L)
        p0, p1 = _clip(e0, lim0), _clip(e1, lim1)
        target = W[_TG * _B + j]
        a0, a1 = W[_A * _B + j], W[(_A + 1) * _B + j]
        speed_c = q0 * y0 + q1 * y1 + q2 * y2
        d0, d1, d2 = y0 - speed_c * z0, y1 - speed_c * z1, y2 - speed_c * z2
        cost_speed = (speed_c - target) * (speed_c - target)
        cost_transverse = d0 * d0 + d1 * d1 + d2 * d2
        cost_pose = p0 * p0 + p1 * p1
        cost_force = a0 * a0 + a1 * a1
        rate = w0 * cost_speed + w1 * cost_transverse + w2 * cost_pose + w3 * cost_force
        # --- divergence: a non-finite state or a velocity component beyond the bound
        finite = (
            math.isfinite(g0) & math.isfinite(g1) & math.isfinite(g2) & math.isfinite(g3)
            & math.isfinite(g4) & math.isfinite(g5) & math.isfinite(g6) & math.isfinite(g7)
            & math.isfinite(g8) & math.isfinite(x0) & math.isfinite(x1) & math.isfinite(x2)
        )  # fmt: skip
        diverged = (not finite) | (abs(x0) > L) | (abs(x1) > L) | (abs(x2) > L)
        step = W[_ST * _B + j]
        # leaving the box ends the episode; charge its rest at this step's rate (envs.task)
        penalty = max(max_steps - step, 0.0) * dt * rate if diverged else 0.0
        W[_Y * _B + j], W[(_Y + 1) * _B + j], W[(_Y + 2) * _B + j] = y0, y1, y2
        W[_P * _B + j], W[(_P + 1) * _B + j] = p0, p1
        W[_RW * _B + j] = -dt * rate - penalty
        W[_DV * _B + j] = 1.0 if diverged else 0.0
        W[_TC * _B + j] = 1.0 if step >= max_steps else 0.0
        if outputs:
            speed = q0 * x0 + q1 * x1 + q2 * x2
            d0, d1, d2 = x0 - speed * z0, x1 - speed * z1, x2 - speed * z2
            W[_E * _B + j], W[(_E + 1) * _B + j] = e0, e1
            W[_SP * _B + j] = speed
            W[_TR * _B + j] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            W[_C * _B + j] = cost_speed
            W[(_C + 1) * _B + j] = cost_transverse
            W[(_C + 2) * _B + j] = cost_pose
            W[(_C + 3) * _B + j] = cost_force
            W[_PN * _B + j] = penalty


@nb.njit(**_FAST_JIT)
def task_reset(code, P, state, obs, M):
    """Evaluate every row of ``state``, freshly written (``g, xi, g_ref, target``; step 0):
    observation and info (reward 0, no force); ``M`` the rows' model array (as in
    :func:`task_step`). :meth:`releq_gym.envs.config.TaskConfig.reset_rows` gathers the rows a
    reset concerns."""
    mask = np.ones(state.shape[0], dtype=np.bool_)
    lanes = M.shape[0] > 0
    no_out = np.empty((3, 0))
    no_action = np.empty((0, 2))
    W = np.empty(_WIDTH * _B)
    for i0 in range(0, state.shape[0], _B):
        nb_ = min(_B, state.shape[0] - i0)
        for j in range(nb_):
            _load_lane(state, i0 + j, W, j, 0.0, no_action, M, lanes)
        _evaluate_lanes(code, P, W, nb_, lanes)
        _store(P, state, obs, mask, i0, nb_, W, False, no_out, True)


@nb.njit(**_FAST_JIT)
def task_outputs(code, P, state, action, M):
    """Compute the output columns of every row (what :func:`task_step` with ``outputs=False``
    leaves out) from its ``g``, ``xi``, ``g_ref``, target and step count and its last action
    ``action[i]`` (none for a row at step 0, freshly reset): the numbers the step or the reset
    would have stored. The observation is not touched."""
    lanes = M.shape[0] > 0
    W = np.empty(_WIDTH * _B)
    for i0 in range(0, state.shape[0], _B):
        nb_ = min(_B, state.shape[0] - i0)
        for j in range(nb_):
            i = i0 + j
            _load_lane(state, i, W, j, state[i, COL_STEP], action, M, lanes)
        _evaluate_lanes(code, P, W, nb_, lanes)
        for j in range(nb_):
            i = i0 + j
            _store_outputs(P, state, i, W, j, state[i, COL_STEP] > 0.0)


@nb.njit(**_JIT, inline="always")
def _load_lane(state, i, W, j, step, action, M, lanes):
    """Lane ``j`` of an evaluation of row ``i`` at the step count ``step``: ``g``, ``xi``, the
    task's inputs and the clipped ``action[i]`` (0 at step 0: a reset has no force)."""
    for r in range(3):
        W[(_X + r) * _B + j] = state[i, COL_XI + r]
        for c in range(3):
            W[(_G + 3 * r + c) * _B + j] = state[i, 3 * r + c]
    _load_task(state, i, W, j, step)
    stepped = step > 0.0
    W[_A * _B + j] = min(max(action[i, 0], -1.0), 1.0) if stepped else 0.0
    W[(_A + 1) * _B + j] = min(max(action[i, 1], -1.0), 1.0) if stepped else 0.0
    if lanes:
        for r in range(3):
            W[(_LS + r) * _B + j] = M[i, M_SPEED_ROW + r]


@nb.njit(**_FAST_JIT)
def task_autoreset(code, P, state, obs, M, rows, u, ranges, out):
    """Reset the rows ``rows`` onto the relative equilibrium and evaluate them, in place: row
    ``rows[r]`` gets ``g = g_ref = I``, ``xi = s0 xi_re`` and the target ``s1`` with
    ``s0 = lo0 + (hi0 - lo0) u[r, 0]``, ``s1 = lo1 + (hi1 - lo1) u[r, 1]`` (``ranges = (lo0, hi0,
    lo1, hi1)``), the same numbers as :meth:`releq_gym.envs.config.TaskConfig.sample_reset`'s fast
    path followed by :func:`task_reset`; the other columns (the external force) are kept. The
    rows' entries of ``out`` (:func:`task_step`) become 0: a reset row's step has reward 0 and
    neither flag."""
    sub, sub_obs, sub_model = gather_reset_rows(
        P, state, obs, M, rows, u, ranges, 3, 3, COL_G_REF, COL_XI, COL_TARGET, P_XI_RE
    )
    task_reset(code, P, sub, sub_obs, sub_model)
    scatter_reset_rows(state, obs, out, rows, sub, sub_obs)


@nb.njit(**_JIT, inline="always")
def gather_reset_rows(
    P, state, obs, M, rows, u, ranges, k, n, col_g_ref, col_xi, col_target, p_xi_re
):
    """Copies of the rows ``rows`` (state, observation, model) reset onto the relative
    equilibrium as :func:`task_autoreset` describes (``k x k`` matrices ``g`` at column 0 and
    ``g_ref`` at ``col_g_ref``, ``n`` velocities at ``col_xi``, the target at ``col_target``,
    ``xi_re`` at ``P[p_xi_re:]``), for either task layout."""
    count = rows.shape[0]
    sub = state[:count].copy()
    sub_obs = obs[:count].copy()
    lanes = M.shape[0] > 0
    sub_model = M[:count].copy() if lanes else M
    lo0, hi0, lo1, hi1 = ranges[0], ranges[1], ranges[2], ranges[3]
    for r in range(count):
        i = rows[r]
        sub[r, :] = state[i, :]
        if lanes:
            sub_model[r, :] = M[i, :]
        speed0 = lo0 + (hi0 - lo0) * u[r, 0]
        for a in range(k):
            for b in range(k):
                one = 1.0 if a == b else 0.0
                sub[r, k * a + b] = one
                sub[r, col_g_ref + k * a + b] = one
        for a in range(n):
            sub[r, col_xi + a] = speed0 * P[p_xi_re + a]
        sub[r, col_target] = lo1 + (hi1 - lo1) * u[r, 1]
    return sub, sub_obs, sub_model


@nb.njit(**_JIT, inline="always")
def scatter_reset_rows(state, obs, out, rows, sub, sub_obs):
    """Write the evaluated copies back into the rows ``rows``; their step's reward and flags in
    ``out`` become 0."""
    for r in range(rows.shape[0]):
        i = rows[r]
        state[i, :] = sub[r, :]
        obs[i, :] = sub_obs[r, :]
        out[0, i] = 0.0
        out[1, i] = 0.0
        out[2, i] = 0.0
