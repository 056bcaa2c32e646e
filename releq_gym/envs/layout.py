"""The task's array layouts: the state row, the parameter vector, the observation and ``info``.

One float64 row per environment (``state[i]``): ``g`` (9, row-major), ``xi`` (3), ``g_ref`` (9),
the step count, the target speed, then the outputs of the last step: reward, speed, transverse
velocity, pose error (2), the four cost terms, the applied force (2), terminated, truncated,
diverged, termination charge, then the external body force (3, an input the environment holds
until it is set again: :meth:`releq_gym.envs.ReleqEnv.set_external_force`). Observations go to a
separate ``(N, OBS_DIM)`` float32 array.

A *model row* (``model[i]``, :data:`MODEL_WIDTH` floats) carries a sub-environment's own physical
data when its parameters are drawn per episode (the ``randomize`` keyword): ``I`` (9), ``I^{-1}``
(9), the body forces (6, as ``P_FORCES``), the speed row (3, as ``P_SPEED_ROW``) and a flag that
``I`` is diagonal. The kernels read it instead of the shared ``I``, ``I^{-1}`` and parameters when
the model array has rows; an empty one (0 rows) means the shared system for every row.

The module constants are the layout of ``n = 3`` (group dimension), ``m = 2`` (inputs) and 3x3
matrices (SE(2), SO(3)), used as compile-time constants by :mod:`releq_gym.envs.task_kernels`.
:func:`task_layout` gives the same layout for any ``(n, m, k)`` (``k x k`` matrices; the columns in
the same order, their widths ``k^2``, ``n``, ``n - 1``, ``m``), which the SE(3) kernels
(:mod:`releq_gym.envs.task_kernels_se3`, ``n = 6``, ``m = 5``, ``k = 4``) and the ``info`` builders
use. :data:`INFO_FIELDS` is the one table from which every ``info`` dict is built
(:mod:`releq_gym.envs.info`); :meth:`TaskLayout.info_fields` is its twin for any layout.
"""

from __future__ import annotations

from dataclasses import dataclass

# ---------------------------------------------------------------------------- state row
COL_G = 0  # 9 entries, row-major
COL_XI = 9  # 3
COL_G_REF = 12  # 9
COL_STEP = 21
COL_TARGET = 22
COL_REWARD = 23
COL_SPEED = 24
COL_TRANSVERSE = 25
COL_POSE = 26  # 2
COL_COST_SPEED = 28
COL_COST_TRANSVERSE = 29
COL_COST_POSE = 30
COL_COST_FORCE = 31
COL_FORCE = 32  # 2
COL_TERMINATED = 34
COL_TRUNCATED = 35
COL_DIVERGED = 36
COL_PENALTY = 37  # termination charge of the last step (0 unless it terminated)
COL_EXT = 38  # 3: external body force (dual basis), added to F u
STATE_WIDTH = 41

# ---------------------------------------------------------------------------- parameters
P_DT = 0
P_MAX_FORCE = 1
P_SUBSTEPS = 2
P_MAX_STEPS = 3
P_XI_LIMIT = 4
P_POSE_LIMIT = 5  # 2
P_WEIGHTS = 7  # 4: speed, transverse, pose, force
P_SPEED_ROW = 11  # 3: speed = P[11:14] . xi
P_XI_RE = 14  # 3
P_FORCES = 17  # 6: F[r, j] at 17 + 2 r + j  (body forces f_j, dual basis)
P_DIAGONAL = 23  # 1.0 if I and I^-1 are diagonal (set once by the config)
P_PHASE_N = 24  # entries of the phase-clock table that follows the fixed part (0: none)
PARAM_WIDTH = 25  # the fixed part; the table (cos, sin of t/2 per step count) follows

# ---------------------------------------------------------------------------- model row
M_I = 0  # 9: I row-major
M_IINV = 9  # 9: I^-1 row-major
M_FORCES = 18  # 6: as P_FORCES
M_SPEED_ROW = 24  # 3: as P_SPEED_ROW
M_DIAGONAL = 27  # 1.0 if I and I^-1 are diagonal
MODEL_WIDTH = 28

# ---------------------------------------------------------------------------- observation
OBS_DIM = 8
#: Where each part of the observation sits (``obs[OBSERVATION_LAYOUT["xi"]]`` is ``xi``, clipped).
OBSERVATION_LAYOUT: dict[str, slice] = {
    "xi": slice(0, 3),
    "target": slice(3, 4),
    "phase": slice(4, 6),
    "pose": slice(6, 8),
}

# ---------------------------------------------------------------------------- info
#: ``(key, first column, shape, kind)`` of every ``info`` entry; ``kind`` is ``"array"`` (a view of
#: a private copy of the state), ``"float"``, ``"bool"`` (a nonzero test) or ``"time"`` (the step
#: count times ``dt``).
INFO_FIELDS: tuple[tuple[str, int, tuple[int, ...], str], ...] = (
    ("g", COL_G, (3, 3), "array"),
    ("xi", COL_XI, (3,), "array"),
    ("g_ref", COL_G_REF, (3, 3), "array"),
    ("t", COL_STEP, (), "time"),
    ("speed", COL_SPEED, (), "float"),
    ("target_speed", COL_TARGET, (), "float"),
    ("force", COL_FORCE, (2,), "array"),
    ("transverse_velocity", COL_TRANSVERSE, (), "float"),
    ("pose_error", COL_POSE, (2,), "array"),
    ("cost_speed", COL_COST_SPEED, (), "float"),
    ("cost_transverse", COL_COST_TRANSVERSE, (), "float"),
    ("cost_pose", COL_COST_POSE, (), "float"),
    ("cost_force", COL_COST_FORCE, (), "float"),
    ("diverged", COL_DIVERGED, (), "bool"),
    ("termination_penalty", COL_PENALTY, (), "float"),
)
INFO_KEYS: tuple[str, ...] = tuple(field[0] for field in INFO_FIELDS)


# ---------------------------------------------------------------------------- any (n, m, k)
@dataclass(frozen=True)
class TaskLayout:
    """Offsets of the state row, parameter vector and observation for ``n``, ``m``, ``k x k``.

    The columns are those of the module constants in the same order; :func:`task_layout` builds
    it, and ``task_layout(3, 2, 3)`` reproduces the constants exactly (tested).
    """

    n: int
    m: int
    k: int
    col_g: int
    col_xi: int
    col_g_ref: int
    col_step: int
    col_target: int
    col_reward: int
    col_speed: int
    col_transverse: int
    col_pose: int
    col_cost_speed: int
    col_cost_transverse: int
    col_cost_pose: int
    col_cost_force: int
    col_force: int
    col_terminated: int
    col_truncated: int
    col_diverged: int
    col_penalty: int
    col_ext: int
    state_width: int
    p_dt: int
    p_max_force: int
    p_substeps: int
    p_max_steps: int
    p_xi_limit: int
    p_pose_limit: int
    p_weights: int
    p_speed_row: int
    p_xi_re: int
    p_forces: int
    p_diagonal: int
    p_phase_n: int
    param_width: int
    m_I: int
    m_Iinv: int
    m_forces: int
    m_speed_row: int
    m_diagonal: int
    model_width: int
    obs_dim: int

    @property
    def observation_layout(self) -> dict[str, slice]:
        """``xi`` (n), ``target`` (1), ``phase`` (2), ``pose`` (n - 1)."""
        n = self.n
        return {
            "xi": slice(0, n),
            "target": slice(n, n + 1),
            "phase": slice(n + 1, n + 3),
            "pose": slice(n + 3, 2 * n + 2),
        }

    def info_fields(self) -> tuple[tuple[str, int, tuple[int, ...], str], ...]:
        """:data:`INFO_FIELDS` for this layout (same keys and order; shapes from n, m, k)."""
        k, n, m = self.k, self.n, self.m
        return (
            ("g", self.col_g, (k, k), "array"),
            ("xi", self.col_xi, (n,), "array"),
            ("g_ref", self.col_g_ref, (k, k), "array"),
            ("t", self.col_step, (), "time"),
            ("speed", self.col_speed, (), "float"),
            ("target_speed", self.col_target, (), "float"),
            ("force", self.col_force, (m,), "array"),
            ("transverse_velocity", self.col_transverse, (), "float"),
            ("pose_error", self.col_pose, (n - 1,), "array"),
            ("cost_speed", self.col_cost_speed, (), "float"),
            ("cost_transverse", self.col_cost_transverse, (), "float"),
            ("cost_pose", self.col_cost_pose, (), "float"),
            ("cost_force", self.col_cost_force, (), "float"),
            ("diverged", self.col_diverged, (), "bool"),
            ("termination_penalty", self.col_penalty, (), "float"),
        )


def task_layout(n: int, m: int, k: int) -> TaskLayout:
    """The state/parameter/observation layout of a system with ``n``, ``m`` and ``k x k`` matrices."""
    col: dict[str, int] = {}
    at = 0
    for name, width in (
        ("col_g", k * k), ("col_xi", n), ("col_g_ref", k * k), ("col_step", 1),
        ("col_target", 1), ("col_reward", 1), ("col_speed", 1), ("col_transverse", 1),
        ("col_pose", n - 1), ("col_cost_speed", 1), ("col_cost_transverse", 1),
        ("col_cost_pose", 1), ("col_cost_force", 1), ("col_force", m), ("col_terminated", 1),
        ("col_truncated", 1), ("col_diverged", 1), ("col_penalty", 1), ("col_ext", n),
    ):  # fmt: skip
        col[name] = at
        at += width
    col["state_width"] = at
    at = 0
    for name, width in (
        ("p_dt", 1), ("p_max_force", 1), ("p_substeps", 1), ("p_max_steps", 1),
        ("p_xi_limit", 1), ("p_pose_limit", n - 1), ("p_weights", 4), ("p_speed_row", n),
        ("p_xi_re", n), ("p_forces", n * m), ("p_diagonal", 1), ("p_phase_n", 1),
    ):  # fmt: skip
        col[name] = at
        at += width
    col["param_width"] = at
    at = 0
    for name, width in (
        ("m_I", n * n), ("m_Iinv", n * n), ("m_forces", n * m), ("m_speed_row", n),
        ("m_diagonal", 1),
    ):  # fmt: skip
        col[name] = at
        at += width
    col["model_width"] = at
    return TaskLayout(n=n, m=m, k=k, obs_dim=2 * n + 2, **col)


#: The layout of the module constants (n = 3, m = 2, 3x3 matrices).
LAYOUT_3 = task_layout(3, 2, 3)
