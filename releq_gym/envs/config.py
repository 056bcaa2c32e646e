"""The task settings: defaults, their validation and documented limits, reset options, reset draws.

:class:`TaskConfig` validates the environment keywords once (names in every error, the reason for
every bound) and packs them for the compiled kernels; the single and the vector environment share
it. Argument checks come from :mod:`releq_gym.validation`.

Limits (rejected with a ``ValueError`` that names the argument and says why):

* ``steps_per_period`` in ``[1, 10**6]``, ``substeps`` in ``[1, 1000]``.
* Integrator resolution: one RKMK4 substep ``h = dt / substeps`` times the largest velocity the
  state can reach within a control step, ``sqrt(3) xi_limit`` (the box; on SE(3) the largest
  ``|omega|``) plus one step of full force ``dt max_force |B|_2``, must not exceed
  :data:`MAX_SUBSTEP_ANGLE` = 1 (radian-like units): the step is then resolved by a fourth-order
  method. At the defaults it is 0.43 (planar body), 0.43 (satellite) and 0.44 (underwater vehicle). An absurd ``max_force`` (``1e308``) or a coarse ``steps_per_period`` fails here.
* The system: a :class:`~releq_gym.mechanics.MechanicalSystem` on SO(3), SE(2) or SE(3) meeting
  the standing assumption and Assumptions 1-5 (``m = n - 1``); a failure raises the
  ``ValueError`` of ``system.require`` naming the assumption. An ``xi_re`` off the coordinate axis
  of the pose-error formulas (:mod:`releq_gym.mechanics.pose`) is brought onto it by a change of
  body frame: the task simulates ``system.in_body_frame(frame)`` (``TaskConfig.system``; the
  rotation ``frame`` from :func:`~releq_gym.mechanics.pose.axis_frame`, ``None`` if not needed),
  so observations, ``info`` and ``env.system`` are in that frame.
* Conditioning: ``cond(I)`` and ``cond([b_1 ... b_m xi_re])`` at most :data:`MAX_CONDITION` = 1e12:
  the integrator works with momenta ``I xi`` and the speed is read through the inverse basis; past
  that, double precision keeps no correct digit (``mass=1e30`` gives NaN on the first step).
* Episode length: ``round(duration / dt)`` (or ``max_episode_steps``) at most
  :data:`MAX_EPISODE_STEPS` = 10**7 steps, and steps times ``substeps`` at most
  :data:`MAX_EPISODE_SUBSTEPS` = 10**8 integrator substeps (about a minute of one core), so that no
  episode can run for days.
* ``perturbation`` in ``[0, xi_limit]``: a perturbed initial velocity must start inside the box.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..mechanics import MechanicalSystem
from ..mechanics.assumptions import DESCRIPTIONS
from ..mechanics.kernels import SE3_CODE, inertia_is_diagonal, kernel_arrays
from ..mechanics.pose import axis_frame
from ..validation import (
    ArgumentTypeError,
    finite,
    finite_array,
    in_range,
    nonnegative,
    positive,
    positive_int,
)
from .info import make_row_info
from .layout import LAYOUT_3, TaskLayout, task_layout
from .task_kernels import (
    phase_table,
    task_autoreset,
    task_outputs,
    task_reset,
    task_step_serial,
)
from .task_kernels_se3 import (
    task_autoreset_se3,
    task_outputs_se3,
    task_reset_se3,
    task_step_se3_serial,
)
from .uniforms import NEXT_DOUBLE, draw_rows
from .vector_kernels import vector_step_parallel, vector_step_serial

__all__ = [
    "ACCURATE_SUBSTEPS",
    "DEFAULT_DURATION",
    "DEFAULT_REWARD_WEIGHTS",
    "DEFAULT_SPEED_RANGE",
    "DEFAULT_STEPS_PER_PERIOD",
    "DEFAULT_SUBSTEPS",
    "DEFAULT_XI_LIMIT",
    "MAX_CONDITION",
    "MAX_EPISODE_STEPS",
    "MAX_EPISODE_SUBSTEPS",
    "MAX_SUBSTEP_ANGLE",
    "RESET_OPTIONS",
    "ResetOptions",
    "TaskConfig",
    "episode_steps",
    "speed_range",
]

DEFAULT_REWARD_WEIGHTS = {"speed": 100.0, "transverse": 1.0, "pose": 1.0, "force": 0.1}
DEFAULT_STEPS_PER_PERIOD = 64
DEFAULT_SUBSTEPS = 2
ACCURATE_SUBSTEPS = 4
DEFAULT_DURATION = 64.0 * math.pi
DEFAULT_SPEED_RANGE = (0.2, 0.4)
DEFAULT_XI_LIMIT = 5.0

MAX_STEPS_PER_PERIOD = 10**6
MAX_SUBSTEPS = 1000
MAX_EPISODE_STEPS = 10**7
MAX_EPISODE_SUBSTEPS = 10**8
MAX_SUBSTEP_ANGLE = 1.0
MAX_CONDITION = 1e12
#: Episodes of fewer steps carry a table of the phase clock (cos, sin of t/2 per step count) in
#: the kernels' parameters, looked up instead of computed per row.
PHASE_TABLE_STEPS = 1 << 16
RESET_OPTIONS = ("initial_speed", "target_speed", "g", "xi")


def speed_range(name: str, value: Any, limit: float) -> tuple[float, float]:
    """A number or a ``(low, high)`` pair inside ``(-limit, limit)``, as ``(low, high)``."""
    if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes)):
        if len(value) != 2:
            raise ValueError(f"{name} must be a number or a (low, high) pair, got {value!r}")
        low, high = finite(f"{name}[0]", value[0]), finite(f"{name}[1]", value[1])
    else:
        low = high = finite(name, value)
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
    elif isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes)):
        seq = list(value)
        if len(seq) != 4:
            raise ValueError(
                f"reward_weights must be a mapping or 4 numbers {list(out)}, got {value!r}"
            )
        items = dict(zip(out, seq, strict=True))
    else:
        raise ArgumentTypeError(
            f"reward_weights must be None, a mapping {{term: weight}} or a sequence of 4 numbers "
            f"{list(out)}, got {value!r}"
        )
    for k, v in items.items():
        out[k] = nonnegative(f"reward_weights[{k!r}]", v)
    return out


def episode_steps(
    duration: float = DEFAULT_DURATION, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
) -> int:
    """The episode length in steps for a duration: ``round(duration / dt)``, at least 1, with
    ``dt = 2 pi / steps_per_period``. The environments truncate at this step unless
    ``max_episode_steps`` is given."""
    return max(1, int(round(duration / (2.0 * math.pi / steps_per_period))))


@dataclass(frozen=True)
class ResetOptions:
    """Validated ``reset(options=...)``: speed ranges, and the exact ``g`` / ``xi`` or ``None``."""

    initial_speed: tuple[float, float]
    target_speed: tuple[float, float]
    g: np.ndarray | None = None
    xi: np.ndarray | None = None


@dataclass(eq=False)
class TaskConfig:
    """Validated task settings shared by the single and the vector environment.

    ``parameters`` names the physical keywords the system was built from (for error messages);
    ``max_episode_steps`` (``None`` or ``-1``: ``round(duration / dt)``) sets the time limit.
    """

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
    pose_limit: Any = None
    max_episode_steps: int | None = None
    parameters: str = "the system's parameters"
    # derived
    dt: float = field(init=False)
    time_limit: int = field(init=False)
    code: int = field(init=False)
    I: np.ndarray = field(init=False, repr=False)
    Iinv: np.ndarray = field(init=False, repr=False)
    params: np.ndarray = field(init=False, repr=False)
    default_options: ResetOptions = field(init=False, repr=False)
    layout: TaskLayout = field(init=False, repr=False)
    frame: np.ndarray | None = field(init=False, repr=False)
    task_step_serial: Any = field(init=False, repr=False)
    task_reset: Any = field(init=False, repr=False)
    task_autoreset: Any = field(init=False, repr=False)
    task_outputs: Any = field(init=False, repr=False)
    vector_step_serial: Any = field(init=False, repr=False)
    vector_step_parallel: Any = field(init=False, repr=False)
    row_info: Any = field(init=False, repr=False)
    identity_state: np.ndarray = field(init=False, repr=False)
    no_model: np.ndarray = field(init=False, repr=False)
    reset_ranges: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        s = self.system
        if not isinstance(s, MechanicalSystem):
            raise ArgumentTypeError(
                f"system must be a releq_gym.mechanics.MechanicalSystem, got {s!r}"
            )
        kernel_arrays(s)  # the group is one the kernels support (ValueError naming it)
        self._require("standing", "assumption_5")
        self.frame = axis_frame(s.group, s.xi_re)
        if self.frame is not None:
            s = self.system = s.in_body_frame(self.frame, name=s.name)
        self.steps_per_period = positive_int(
            "steps_per_period", self.steps_per_period, MAX_STEPS_PER_PERIOD
        )
        self.substeps = positive_int("substeps", self.substeps, MAX_SUBSTEPS)
        self.duration = positive("duration", self.duration)
        self.max_force = positive("max_force", self.max_force)
        self.xi_limit = positive("xi_limit", self.xi_limit)
        self.pose_limit = self._pose_limit(self.pose_limit)
        self.initial_speed = speed_range("initial_speed", self.initial_speed, self.xi_limit)
        self.target_speed = speed_range("target_speed", self.target_speed, self.xi_limit)
        self.perturbation = in_range(
            "perturbation",
            self.perturbation,
            0.0,
            self.xi_limit,
            why="a perturbed initial velocity must start inside the box |xi_i| <= xi_limit",
        )
        self.reward_weights = _weights(self.reward_weights)
        self.dt = 2.0 * math.pi / self.steps_per_period
        self._check_physics()
        self._require(*DESCRIPTIONS)  # assumptions 1-4 too (after the conditioning limits)
        self.time_limit = self._time_limit()
        self.code, self.I, self.Iinv = kernel_arrays(s)
        lay = self.layout = LAYOUT_3 if s.n == 3 else task_layout(s.n, s.m, s.group.matrix_dim)
        if self.code == SE3_CODE:
            self.task_reset = task_reset_se3
            self.task_autoreset = task_autoreset_se3
            self.task_outputs = task_outputs_se3
            self.task_step_serial = task_step_se3_serial
        else:
            self.task_reset = task_reset
            self.task_autoreset = task_autoreset
            self.task_outputs = task_outputs
            self.task_step_serial = task_step_serial
        # the vector environment's whole step (task step, autoresets, flags; any group)
        self.vector_step_serial = vector_step_serial
        self.vector_step_parallel = vector_step_parallel
        self.row_info = make_row_info(lay)
        self.no_model = np.zeros((0, lay.model_width))
        n, m = s.n, s.m
        # the fixed part, then the phase clock (cos, sin of t/2) for every step count of an
        # episode of fewer than PHASE_TABLE_STEPS steps (the kernels compute it otherwise)
        table = self.time_limit + 1 if self.time_limit < PHASE_TABLE_STEPS else 0
        P = np.zeros(lay.param_width + 2 * table)
        P[lay.p_phase_n] = table
        P[lay.p_dt] = self.dt
        P[lay.p_max_force] = self.max_force
        P[lay.p_substeps] = self.substeps
        P[lay.p_max_steps] = self.time_limit
        P[lay.p_xi_limit] = self.xi_limit
        P[lay.p_pose_limit : lay.p_pose_limit + n - 1] = self.pose_limit
        P[lay.p_weights : lay.p_weights + 4] = [
            self.reward_weights[k] for k in DEFAULT_REWARD_WEIGHTS
        ]
        P[lay.p_speed_row : lay.p_speed_row + n] = np.linalg.inv(s.basis)[-1]
        P[lay.p_xi_re : lay.p_xi_re + n] = s.xi_re
        P[lay.p_forces : lay.p_forces + n * m] = np.asarray(s.forces, dtype=float).ravel()
        P[lay.p_diagonal] = 1.0 if inertia_is_diagonal(self.I, self.Iinv) else 0.0
        phase_table(P, lay.param_width, table, self.dt)
        self.params = P
        self.default_options = ResetOptions(self.initial_speed, self.target_speed)
        #: ``(lo0, hi0, lo1, hi1)``: the default initial and target speed ranges, for the kernels.
        self.reset_ranges = np.array([*self.initial_speed, *self.target_speed], dtype=float)
        k = s.group.matrix_dim
        self.identity_state = np.concatenate(
            [np.eye(k).ravel(), np.zeros(n), np.eye(k).ravel()]
        )  # g = I, xi = 0, g_ref = I
        self.identity_state.setflags(write=False)

    def _require(self, *names: str) -> None:
        """``system.require(*names)``, the message prefixed with the physical parameters."""
        try:
            self.system.require(*names)
        except ValueError as error:
            raise ValueError(f"{self.parameters}: {error}") from None

    def _pose_limit(self, value: Any) -> tuple[float, ...]:
        """``n - 1`` positive bounds of the observed pose error (``None``: the group's default,
        pi for angles, and for offsets a bound they cannot reach before the velocity bound ends
        the episode, ``sqrt(3) (xi_limit duration + perturbation) + 1``)."""
        s = self.system
        n = s.n
        if value is None:
            offset = math.sqrt(3.0) * (self.xi_limit * self.duration + self.perturbation) + 1.0
            if s.group.kernel_code == SE3_CODE:
                return (math.pi,) * 3 + (offset,) * (n - 4)
            if s.group.rotation_dim == 3:  # SO(3)
                return (math.pi,) * (n - 1)
            return (math.pi,) + (offset,) * (n - 2)
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
            raise ArgumentTypeError(
                f"pose_limit must be None or a sequence of n - 1 = {n - 1} numbers, got {value!r}"
            )
        if len(value) != n - 1:
            raise ValueError(f"pose_limit must have n - 1 = {n - 1} entries, got {len(value)}")
        return tuple(positive(f"pose_limit[{i}]", v) for i, v in enumerate(value))

    # ------------------------------------------------------------------ limits
    def _check_physics(self) -> None:
        s = self.system
        for label, matrix in (
            ("inertia matrix I", s.inertia),
            ("basis [b_1 ... b_m xi_re]", s.basis),
        ):
            condition = float(np.linalg.cond(matrix))
            if not condition <= MAX_CONDITION:
                raise ValueError(
                    f"{self.parameters}: the {label} has condition number {condition:.3g} > "
                    f"{MAX_CONDITION:g}; double precision keeps no correct digit of the momenta "
                    "and speeds at that scale (choose parameters of comparable magnitude)"
                )
        kick = self.dt * self.max_force * float(np.linalg.norm(s.B, 2))
        # sqrt(3) xi_limit: the largest |xi| in the box for n = 3, the largest angular velocity
        # |omega| on SE(3) (the exponential's angle; the translation enters it linearly)
        angle = self.dt / self.substeps * (math.sqrt(3.0) * self.xi_limit + kick)
        if not angle <= MAX_SUBSTEP_ANGLE:
            raise ValueError(
                f"max_force = {self.max_force:g}, xi_limit = {self.xi_limit:g}, "
                f"steps_per_period = {self.steps_per_period}, substeps = {self.substeps} "
                f"({self.parameters}): one RKMK4 substep would move {angle:.3g} > "
                f"{MAX_SUBSTEP_ANGLE:g} (dt / substeps times the largest velocity reachable in a "
                "step, sqrt(3) xi_limit + dt max_force |B|), which the integrator does not "
                "resolve; lower max_force or xi_limit, or raise steps_per_period or substeps"
            )

    def _time_limit(self) -> int:
        cap = self.max_episode_steps
        if cap is None or (type(cap) is int and cap == -1):
            steps = episode_steps(self.duration, self.steps_per_period)
            if steps > MAX_EPISODE_STEPS:
                raise ValueError(
                    f"duration = {self.duration:g} is round(duration / dt) = {steps} steps > "
                    f"{MAX_EPISODE_STEPS} (the longest episode the environments run)"
                )
            name = "duration"
        else:
            steps = positive_int("max_episode_steps", cap, MAX_EPISODE_STEPS)
            name = "max_episode_steps"
        if steps * self.substeps > MAX_EPISODE_SUBSTEPS:
            raise ValueError(
                f"{name}: {steps} steps x substeps = {self.substeps} is "
                f"{steps * self.substeps} integrator substeps > {MAX_EPISODE_SUBSTEPS} per episode "
                "(about a minute of one core); shorten the episode or lower substeps"
            )
        return steps

    # ------------------------------------------------------------------ spaces
    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        L = self.xi_limit
        n = self.system.n
        high = np.array([*([L] * (n + 1)), 1.0, 1.0, *self.pose_limit], dtype=np.float32)
        return -high, high

    # ------------------------------------------------------------------ reset
    def reset_options(self, options: Any) -> ResetOptions:
        """Validate ``reset(options=...)`` completely (before any random draw).

        Raises:
            TypeError: ``options`` is not a mapping (or ``None``).
            ValueError: an unknown key, or a bad value, named.
        """
        if options is None:
            return self.default_options
        if not isinstance(options, Mapping):
            raise ArgumentTypeError(
                f"options must be a dict (keys {', '.join(RESET_OPTIONS)}) or None, got {options!r}"
            )
        if not options:
            return self.default_options
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(
                f"options: unknown reset options {sorted(unknown, key=str)}; "
                f"known: {', '.join(RESET_OPTIONS)}"
            )
        initial = (
            speed_range("options['initial_speed']", options["initial_speed"], self.xi_limit)
            if "initial_speed" in options
            else self.initial_speed
        )
        target = (
            speed_range("options['target_speed']", options["target_speed"], self.xi_limit)
            if "target_speed" in options
            else self.target_speed
        )
        g = None
        if "g" in options:
            g = self.system.group.check_element("options['g']", options["g"], tol=1e-9)
        xi = None
        if "xi" in options:
            xi = finite_array("options['xi']", options["xi"], (self.system.n,))
            if np.abs(xi).max() > self.xi_limit:
                raise ValueError(f"options['xi'] must satisfy |xi_i| <= xi_limit = {self.xi_limit}")
        return ResetOptions(initial, target, g, xi)

    def step_args(
        self,
        state: np.ndarray,
        action: np.ndarray,
        obs: np.ndarray,
        active: np.ndarray,
        model: np.ndarray,
        out: np.ndarray,
        outputs: bool = True,
    ) -> tuple[Any, ...]:
        """The arguments of ``task_step_serial`` for these arrays (the task kernels'
        ``task_step_parallel`` takes the thread count after them); ``outputs=False``: the step leaves the output columns to
        :meth:`refresh_outputs`."""
        return (
            self.code, self.I, self.Iinv, self.params, state, action, obs, active, model, out,
            outputs,
        )  # fmt: skip

    def refresh_outputs(self, state: np.ndarray, action: np.ndarray, model: np.ndarray) -> None:
        """Compute the output columns of every row of ``state`` from its state and its last
        action ``action[i]`` (compiled ``task_outputs``): the numbers a step with
        ``outputs=True`` (or the row's reset, at step 0) would have stored."""
        M = self.no_model if model.shape[0] == 0 else model
        self.task_outputs(self.code, self.params, state, action, M)

    def reset_rows(
        self,
        state: np.ndarray,
        obs: np.ndarray,
        mask: np.ndarray,
        model: np.ndarray | None = None,
    ) -> None:
        """Evaluate the freshly written rows ``state[mask]`` (observation, info; step 0) with the
        compiled ``task_reset``, gathered into whole blocks when only some rows are reset
        (``model``: the rows' model array, :mod:`releq_gym.envs.layout`; ``None`` or empty: the
        shared system)."""
        M = self.no_model if model is None or model.shape[0] == 0 else model
        if mask.all():
            self.task_reset(self.code, self.params, state, obs, M)
            return
        rows = np.flatnonzero(mask)
        sub, sub_obs = state[rows], obs[rows]
        self.task_reset(self.code, self.params, sub, sub_obs, M[rows] if M.shape[0] else M)
        state[rows] = sub
        obs[rows] = sub_obs

    def autoreset(
        self,
        rngs: list[np.random.Generator] | None,
        rows: np.ndarray,
        state: np.ndarray,
        obs: np.ndarray,
        model: np.ndarray,
        out: np.ndarray,
        addresses: np.ndarray | None = None,
    ) -> None:
        """Reset ``state[rows[k]]`` from ``rngs[k]`` with the default options and evaluate them:
        :meth:`sample_resets` then :meth:`reset_rows`, the same draws and numbers, in one
        compiled call when no perturbation is drawn (the two uniforms of each row from its
        generator, then ``task_autoreset``); the rows' columns of ``out`` (the step's rewards and
        flags) become 0.

        ``addresses`` (optional, ``uint64``, one per row of ``state``): the generators' PCG64
        state addresses (:func:`releq_gym.envs.uniforms.state_address`); when those of ``rows``
        are all nonzero the uniforms are drawn in compiled code (the same numbers and generator
        states) and ``rngs`` may be ``None`` unless a perturbation is drawn."""
        if self.perturbation != 0.0:
            if rngs is None:
                raise ValueError("autoreset: rngs are needed when a perturbation is drawn")
            mask = np.zeros(state.shape[0], dtype=np.bool_)
            mask[rows] = True
            self.sample_resets(rngs, self.default_options, state, rows.tolist())
            self.reset_rows(state, obs, mask, model)
            out[:, rows] = 0.0
            return
        u = np.empty((rows.shape[0], 2))
        if addresses is not None and addresses[rows].all():
            draw_rows(NEXT_DOUBLE, addresses, rows, u)
        else:
            if rngs is None:
                raise ValueError("autoreset: rngs are needed without every state address")
            for k, rng in enumerate(rngs):
                rng.random(out=u[k])
        M = self.no_model if model.shape[0] == 0 else model
        self.task_autoreset(self.code, self.params, state, obs, M, rows, u, self.reset_ranges, out)

    def sample_resets(
        self,
        rngs: list[np.random.Generator],
        options: ResetOptions,
        state: np.ndarray,
        rows: list[int],
    ) -> None:
        """:meth:`sample_reset` of ``state[rows[k]]`` from ``rngs[k]`` for every ``k``, the same
        draws and values; on the fast path (no ``g``/``xi`` options, no perturbation) the rows are
        written together (one array assignment per column group instead of three per row)."""
        if options.g is not None or options.xi is not None or self.perturbation != 0.0:
            for rng, i in zip(rngs, rows, strict=True):
                self.sample_reset(rng, options, state[i])
            return
        u = np.array([rng.random(2) for rng in rngs])
        lo, hi = options.initial_speed
        speed0 = lo + (hi - lo) * u[:, 0]
        lo, hi = options.target_speed
        target = lo + (hi - lo) * u[:, 1]
        lay = self.layout
        n = self.system.n
        index = np.asarray(rows)
        state[index, lay.col_g : lay.col_step] = self.identity_state
        state[index, lay.col_xi : lay.col_xi + n] = speed0[:, None] * self.system.xi_re
        state[index, lay.col_target] = target

    def sample_reset(
        self, rng: np.random.Generator, options: ResetOptions, row: np.ndarray
    ) -> None:
        """Write a fresh initial state into ``row`` (a state row), drawing from ``rng``.

        Draws, in this order: the initial speed, the target speed (each ``low + (high - low) u``
        with ``u = rng.random()``, as ``rng.uniform(low, high)``), then, if ``perturbation > 0``,
        ``2 n`` numbers ``z ~ U(-1, 1)``: ``xi += perturbation * z[:n]`` (clipped to the box) and
        ``g = g_ref exp(perturbation * z[n:])``. ``options`` (from :meth:`reset_options`) may
        override the two speed ranges and set the exact initial ``g`` (then ``g_ref = g``) and
        ``xi``.
        """
        lay = self.layout
        n = self.system.n
        u0, u1 = rng.random(2).tolist()
        lo, hi = options.initial_speed
        speed0 = lo + (hi - lo) * u0
        lo, hi = options.target_speed
        target = lo + (hi - lo) * u1
        if options.g is None and options.xi is None and self.perturbation == 0.0:
            # fast path (the autoresets of the vector env)
            row[lay.col_g : lay.col_step] = self.identity_state
            row[lay.col_xi : lay.col_xi + n] = speed0 * self.system.xi_re
            row[lay.col_target] = target
            return
        G = self.system.group
        k = G.matrix_dim
        g_ref = np.eye(k) if options.g is None else options.g
        g = g_ref.copy()
        xi = speed0 * self.system.xi_re if options.xi is None else options.xi
        if self.perturbation > 0.0:
            z = rng.uniform(-1.0, 1.0, size=2 * n)
            if options.xi is None:
                xi = np.clip(xi + self.perturbation * z[:n], -self.xi_limit, self.xi_limit)
            if options.g is None:
                g = G.mul_exp(g_ref, self.perturbation * z[n:])
        row[lay.col_g : lay.col_g + k * k] = g.ravel()
        row[lay.col_xi : lay.col_xi + n] = xi
        row[lay.col_g_ref : lay.col_g_ref + k * k] = g_ref.ravel()
        row[lay.col_target] = target
