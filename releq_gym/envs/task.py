"""The task: observation, reward, termination and info, defined once for every environment.

An environment is a mechanical system (:mod:`releq_gym.systems`) plus this task: start on the
relative equilibrium ``xi = initial_speed * xi_re``, reach and hold ``target_speed`` along ``xi_re``
while keeping the transverse velocity and the transverse pose error small with little force.

Everything per step runs in one compiled kernel over a batch (:func:`task_step`): clip the action,
integrate (:func:`releq_gym.mechanics.kernels.step_one`), observe, reward, flag. The single
environment calls it with a batch of one and the vector environment with a batch of ``N``, so both
produce the same numbers bit for bit.

State layout
------------
One float64 row per environment (``state[i]``, see the ``COL_*`` constants): ``g`` (9, row-major),
``xi`` (3), ``g_ref`` (9), the step count, the target speed, and the outputs of the last step:
reward, speed, transverse velocity, pose error (2), the four cost terms, the applied force (2),
terminated, truncated, diverged, termination charge. Observations go to a separate ``(N, 8)``
float32 array.

Termination
-----------
The episode terminates when the state leaves the velocity box (a component of ``xi`` beyond
``xi_limit``, or a non-finite state). Every reward is negative, so an episode that simply stopped
there would let an agent escape the rest of its cost by leaving the box on purpose (PPO found
exactly that on the satellite: spin up past the bound within ~3 time units). The terminating step
therefore also charges the rest of the episode at that step's cost rate, as if the state stayed
there: ``reward -= (max_steps - step) * dt * rate``. When a velocity component leaves the box its
clipped value is ``xi_limit = 5``, so the rate is at least 25 (transverse weight 1), against at
most ``100 * 0.2^2 = 4`` for doing nothing from any initial speed of the default range: spinning
out of the box costs far more than not trying. The charge is ``info["termination_penalty"]`` (0 on
every other step).

Pose error (why this side of the quotient)
------------------------------------------
With ``h = g_ref^{-1} g`` the reference set is ``{exp(s xi_re)}``; we write
``g = g_ref exp(s xi_re) g_e`` and observe the class of ``h`` modulo *left* multiplication by
``exp(s xi_re)``. Left translations commute with the left-invariant dynamics ``h_dot = h xi``, so
this class evolves as a function of itself and ``xi`` only: the observation is Markov. (The class
modulo right multiplication would change with the unobserved along-track coordinate ``s``.)

* SE(2), ``xi_re = e3`` (the body's second axis): the heading error ``atan2(h_10, h_00)`` in
  ``(-pi, pi]`` and the lateral offset ``h_02`` (the signed distance of the centre of mass from the
  line ``{g_ref exp(s e3)}`` along ``g_ref``'s first axis); both are invariant under
  ``h -> exp(s e3) h``.
* SO(3), ``xi_re = e3``: ``a = h^T e3`` is the reference spin axis in body coordinates; the tilt
  vector is ``theta (a_2, -a_1) / sin(theta)`` with ``theta = atan2(|(a_1, a_2)|, a_3)`` the tilt
  angle, i.e. the rotation vector taking ``a`` to the body's ``e3``. To first order both are the
  first two components of ``log(g_ref^{-1} g)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba as nb
import numpy as np

from ..mechanics import MechanicalSystem
from ..mechanics.kernels import kernel_arrays, step_body

# ---------------------------------------------------------------------------- layouts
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
COL_PENALTY = 37  # termination charge of the last step (0 unless it terminated): Termination
STATE_WIDTH = 38

OBS_DIM = 8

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

_JIT = dict(cache=True, fastmath=False, nogil=True, error_model="numpy")
# The step kernel may reorder and contract floating-point arithmetic (not nnan/ninf: the NaN and
# non-finite tests must stay). Single and batched environments run this same machine code.
_FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}


# ---------------------------------------------------------------------------- kernels
@nb.njit(**_JIT)
def _clip(x, limit):
    if x != x:  # NaN: the state has diverged; keep the observation inside the box
        return 0.0
    return min(max(x, -limit), limit)


@nb.njit(**_JIT, inline="always")
def _evaluate(code, P, row, obs, a0, a1):
    """Observation, cost terms and flags of ``row`` after the action ``(a0, a1)`` (clipped)."""
    # --- transverse pose error, see the module docstring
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
    # leaving the box ends the episode; charge its rest at this step's rate (module docstring)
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


# ---------------------------------------------------------------------------- configuration
DEFAULT_REWARD_WEIGHTS = {"speed": 100.0, "transverse": 1.0, "pose": 1.0, "force": 0.1}
DEFAULT_STEPS_PER_PERIOD = 64
DEFAULT_SUBSTEPS = 2
ACCURATE_SUBSTEPS = 4
DEFAULT_DURATION = 64.0 * math.pi
DEFAULT_SPEED_RANGE = (0.2, 0.4)
DEFAULT_XI_LIMIT = 5.0


def _finite(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def _positive(name: str, value: Any) -> float:
    x = _finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return x


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def speed_range(name: str, value: Any, limit: float) -> tuple[float, float]:
    """A number or a ``(low, high)`` pair, validated, as ``(low, high)``."""
    if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, str):
        if len(value) != 2:
            raise ValueError(f"{name} must be a number or a (low, high) pair, got {value!r}")
        low, high = _finite(f"{name}[0]", value[0]), _finite(f"{name}[1]", value[1])
    else:
        low = high = _finite(name, value)
    if low > high:
        raise ValueError(f"{name} = {value!r}: low must not exceed high")
    if max(abs(low), abs(high)) >= limit:
        raise ValueError(
            f"{name} = {value!r} must lie strictly inside (-xi_limit, xi_limit) = ±{limit}"
        )
    return low, high


def _weights(value: Any) -> dict[str, float]:
    out = dict(DEFAULT_REWARD_WEIGHTS)
    if value is None:
        return out
    if isinstance(value, Mapping):
        unknown = set(value) - set(out)
        if unknown:
            raise ValueError(f"reward_weights: unknown terms {sorted(unknown)}; known {list(out)}")
        items = dict(value)
    else:
        seq = list(value)
        if len(seq) != 4:
            raise ValueError(
                f"reward_weights must be a mapping or 4 numbers {list(out)}, got {value!r}"
            )
        items = dict(zip(out, seq, strict=True))
    for k, v in items.items():
        x = _finite(f"reward_weights[{k!r}]", v)
        if x < 0.0:
            raise ValueError(f"reward_weights[{k!r}] must be non-negative, got {v!r}")
        out[k] = x
    return out


def episode_steps(
    duration: float = DEFAULT_DURATION, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
) -> int:
    """The environment's own time limit ``round(duration / dt)``, ``dt = 2 pi / steps_per_period``.

    Pass it as ``max_episode_steps`` to ``gym.make`` when changing ``steps_per_period`` or
    ``duration``, so that Gymnasium's ``TimeLimit`` and the environment agree.
    """
    return max(1, int(round(duration / (2.0 * math.pi / steps_per_period))))


@dataclass(eq=False)
class TaskConfig:
    """Validated task settings shared by the single and the vector environment."""

    system: MechanicalSystem
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
    substeps: int = DEFAULT_SUBSTEPS
    duration: float = DEFAULT_DURATION
    max_force: float = 1.0
    initial_speed: Any = DEFAULT_SPEED_RANGE
    target_speed: Any = DEFAULT_SPEED_RANGE
    perturbation: float = 0.0
    reward_weights: Any = None
    xi_limit: float = DEFAULT_XI_LIMIT
    pose_limit: tuple[float, float] = (math.pi, math.pi)
    max_episode_steps: int | None = None
    # derived
    dt: float = field(init=False)
    time_limit: int = field(init=False)
    code: int = field(init=False)
    I: np.ndarray = field(init=False, repr=False)
    Iinv: np.ndarray = field(init=False, repr=False)
    params: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        s = self.system
        if s.m != 2 or s.n != 3:
            raise ValueError(
                f"the task needs n = 3 and m = 2 (Assumption 5), got n = {s.n}, m = {s.m}"
            )
        if not np.array_equal(s.xi_re, [0.0, 0.0, 1.0]):
            raise ValueError(f"the task's pose error assumes xi_re = e3, got {s.xi_re.tolist()}")
        s.require("standing", "assumption_5")
        self.steps_per_period = _positive_int("steps_per_period", self.steps_per_period)
        self.substeps = _positive_int("substeps", self.substeps)
        self.duration = _positive("duration", self.duration)
        self.max_force = _positive("max_force", self.max_force)
        self.xi_limit = _positive("xi_limit", self.xi_limit)
        self.pose_limit = (
            _positive("pose_limit[0]", self.pose_limit[0]),
            _positive("pose_limit[1]", self.pose_limit[1]),
        )
        self.initial_speed = speed_range("initial_speed", self.initial_speed, self.xi_limit)
        self.target_speed = speed_range("target_speed", self.target_speed, self.xi_limit)
        self.perturbation = _finite("perturbation", self.perturbation)
        if self.perturbation < 0.0:
            raise ValueError(f"perturbation must be non-negative, got {self.perturbation!r}")
        self.reward_weights = _weights(self.reward_weights)
        self.dt = 2.0 * math.pi / self.steps_per_period
        self.time_limit = episode_steps(self.duration, self.steps_per_period)
        if self.max_episode_steps is not None and self.max_episode_steps != -1:
            cap = _positive_int("max_episode_steps", self.max_episode_steps)
            self.time_limit = min(self.time_limit, cap)
        self.code, self.I, self.Iinv = kernel_arrays(s)
        P = np.zeros(PARAM_WIDTH)
        P[P_DT] = self.dt
        P[P_MAX_FORCE] = self.max_force
        P[P_SUBSTEPS] = self.substeps
        P[P_MAX_STEPS] = self.time_limit
        P[P_XI_LIMIT] = self.xi_limit
        P[P_POSE_LIMIT : P_POSE_LIMIT + 2] = self.pose_limit
        P[P_WEIGHTS : P_WEIGHTS + 4] = [self.reward_weights[k] for k in DEFAULT_REWARD_WEIGHTS]
        P[P_SPEED_ROW : P_SPEED_ROW + 3] = np.linalg.inv(s.basis)[-1]
        P[P_XI_RE : P_XI_RE + 3] = s.xi_re
        P[P_FORCES : P_FORCES + 6] = np.asarray(s.forces, dtype=float).ravel()
        self.params = P

    # ------------------------------------------------------------------ spaces
    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        L = self.xi_limit
        high = np.array([L, L, L, L, 1.0, 1.0, *self.pose_limit], dtype=np.float32)
        return -high, high

    # ------------------------------------------------------------------ reset
    def sample_reset(
        self, rng: np.random.Generator, options: Mapping[str, Any] | None, row: np.ndarray
    ) -> None:
        """Write a fresh initial state into ``row`` (a state row), drawing from ``rng``.

        Draws, in this order: the initial speed, the target speed (each ``low + (high - low) u``
        with ``u = rng.random()``, as ``rng.uniform(low, high)``),
        then, if ``perturbation > 0``, six numbers ``z ~ U(-1, 1)``: ``xi += perturbation * z[:3]``
        and ``g = g_ref exp(perturbation * z[3:])``. ``options`` may override the two speeds
        (number or range) and set the exact initial ``"g"`` (then ``g_ref = g``) and ``"xi"``.
        """
        # one draw of two uniforms (the same stream as two rng.uniform(low, high) calls), taken
        # after the option names and speed ranges are validated
        if not options:
            u0, u1 = rng.random(2).tolist()
            lo, hi = self.initial_speed
            speed0 = lo + (hi - lo) * u0
            lo, hi = self.target_speed
            target = lo + (hi - lo) * u1
            if self.perturbation == 0.0:  # fast path (autoresets of the vector env)
                row[COL_G : COL_G_REF + 9] = _IDENTITY_STATE
                row[COL_XI : COL_XI + 3] = speed0 * self.system.xi_re
                row[COL_TARGET] = target
                return
            options = {}
        else:
            unknown = set(options) - {"initial_speed", "target_speed", "g", "xi"}
            if unknown:
                raise ValueError(
                    f"unknown reset options {sorted(unknown)}; "
                    "known: initial_speed, target_speed, g, xi"
                )
            lo0, hi0 = (
                speed_range("initial_speed", options["initial_speed"], self.xi_limit)
                if "initial_speed" in options
                else self.initial_speed
            )
            lo1, hi1 = (
                speed_range("target_speed", options["target_speed"], self.xi_limit)
                if "target_speed" in options
                else self.target_speed
            )
            u0, u1 = rng.random(2).tolist()
            speed0 = lo0 + (hi0 - lo0) * u0
            target = lo1 + (hi1 - lo1) * u1
        G = self.system.group
        if "g" in options:
            g_ref = np.array(options["g"], dtype=float)
            if g_ref.shape != (3, 3) or not np.all(np.isfinite(g_ref)):
                raise ValueError(f"options['g'] must be a finite 3x3 matrix, got {options['g']!r}")
            if G.distance_from_group(g_ref) > 1e-9:
                raise ValueError(f"options['g'] is not an element of {G.name}")
        else:
            g_ref = np.eye(3)
        g = g_ref.copy()
        if "xi" in options:
            xi = np.array(options["xi"], dtype=float)
            if xi.shape != (3,) or not np.all(np.isfinite(xi)):
                raise ValueError(
                    f"options['xi'] must be a finite vector of length 3, got {options['xi']!r}"
                )
            if np.abs(xi).max() > self.xi_limit:
                raise ValueError(f"options['xi'] must satisfy |xi_i| <= xi_limit = {self.xi_limit}")
        else:
            xi = speed0 * self.system.xi_re
        if self.perturbation > 0.0:
            z = rng.uniform(-1.0, 1.0, size=6)
            if "xi" not in options:
                xi = np.clip(xi + self.perturbation * z[:3], -self.xi_limit, self.xi_limit)
            if "g" not in options:
                g = G.mul_exp(g_ref, self.perturbation * z[3:])
        row[COL_G : COL_G + 9] = g.ravel()
        row[COL_XI : COL_XI + 3] = xi
        row[COL_G_REF : COL_G_REF + 9] = g_ref.ravel()
        row[COL_TARGET] = target


_IDENTITY_STATE = np.concatenate([np.eye(3).ravel(), np.zeros(3), np.eye(3).ravel()])
_IDENTITY_STATE.setflags(write=False)

INFO_KEYS = (
    "g", "xi", "g_ref", "t", "speed", "target_speed", "force", "transverse_velocity", "pose_error",
    "cost_speed", "cost_transverse", "cost_pose", "cost_force", "diverged", "termination_penalty",
)  # fmt: skip


def info_from_row(row: np.ndarray, dt: float) -> tuple[dict[str, Any], list[float]]:
    """The single environment's ``info`` from a state row, and the row as a list of floats.

    The arrays in ``info`` are views of one private copy of the row: later steps never change them.
    """
    r = row.copy()
    v = r.tolist()
    info = {
        "g": r[COL_G : COL_G + 9].reshape(3, 3),
        "xi": r[COL_XI : COL_XI + 3],
        "g_ref": r[COL_G_REF : COL_G_REF + 9].reshape(3, 3),
        "t": v[COL_STEP] * dt,
        "speed": v[COL_SPEED],
        "target_speed": v[COL_TARGET],
        "force": r[COL_FORCE : COL_FORCE + 2],
        "transverse_velocity": v[COL_TRANSVERSE],
        "pose_error": r[COL_POSE : COL_POSE + 2],
        "cost_speed": v[COL_COST_SPEED],
        "cost_transverse": v[COL_COST_TRANSVERSE],
        "cost_pose": v[COL_COST_POSE],
        "cost_force": v[COL_COST_FORCE],
        "diverged": v[COL_DIVERGED] != 0.0,
        "termination_penalty": v[COL_PENALTY],
    }
    return info, v


def info_from_state(state: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The vector environment's batched ``info``: arrays with a leading batch axis.

    All arrays are views of one private copy of the state, so later steps never change them.
    """
    n = state.shape[0]
    s = state.copy()
    return {
        "g": s[:, COL_G : COL_G + 9].reshape(n, 3, 3),
        "xi": s[:, COL_XI : COL_XI + 3],
        "g_ref": s[:, COL_G_REF : COL_G_REF + 9].reshape(n, 3, 3),
        "t": s[:, COL_STEP] * dt,
        "speed": s[:, COL_SPEED],
        "target_speed": s[:, COL_TARGET],
        "force": s[:, COL_FORCE : COL_FORCE + 2],
        "transverse_velocity": s[:, COL_TRANSVERSE],
        "pose_error": s[:, COL_POSE : COL_POSE + 2],
        "cost_speed": s[:, COL_COST_SPEED],
        "cost_transverse": s[:, COL_COST_TRANSVERSE],
        "cost_pose": s[:, COL_COST_POSE],
        "cost_force": s[:, COL_COST_FORCE],
        "diverged": s[:, COL_DIVERGED] != 0.0,
        "termination_penalty": s[:, COL_PENALTY],
    }
