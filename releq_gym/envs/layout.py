"""The task's array layouts: the state row, the parameter vector, the observation and ``info``.

One float64 row per environment (``state[i]``): ``g`` (9, row-major), ``xi`` (3), ``g_ref`` (9),
the step count, the target speed, then the outputs of the last step: reward, speed, transverse
velocity, pose error (2), the four cost terms, the applied force (2), terminated, truncated,
diverged, termination charge. Observations go to a separate ``(N, OBS_DIM)`` float32 array.

The layout is fixed at ``n = 3`` (group dimension) and ``m = 2`` (inputs), the two systems of the
paper; every offset below is named, so a layout for other ``n``, ``m`` changes this module and the
kernels only. :data:`INFO_FIELDS` is the one table from which every ``info`` dict is built
(:mod:`releq_gym.envs.info`).
"""

from __future__ import annotations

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
STATE_WIDTH = 38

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
PARAM_WIDTH = 23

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
