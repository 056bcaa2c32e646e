"""Receding-horizon nonlinear MPC (CasADi + IPOPT): the generic optimal-control baseline.

The agent answers the question a control engineer asks first: how does the paper's small-amplitude
``speed_control`` compare with a generic nonlinear optimal controller on the same task?

Model (built from the environment's own :class:`~releq_gym.mechanics.MechanicalSystem`)
    * Velocity: eq. (3), ``xi_dot = -1/2 <xi : xi> + B u = I^{-1} ad*_xi I xi + B u``, written
      symbolically from ``system.inertia``, ``system.B`` and the group's ``ad`` (``ad`` is linear in
      ``xi``, so ``ad(xi) = sum_i xi_i ad(e_i)`` with the numeric ``group.ad(e_i)``).
    * Configuration (documented local reduction): the pose error ``h = g_ref^{-1} g`` as a full
      ``k x k`` matrix (3 x 3 rotation matrix on SO(3), homogeneous 3 x 3 on SE(2), 4 x 4 on
      SE(3)) with eq. (1),
      ``h_dot = h hat(xi)``. The environment's pose error is the class of ``h`` modulo
      ``exp(s xi_re)`` on the left, so it does not matter whether ``g_ref`` stays fixed (as in
      the environments) or moves along the relative equilibrium, ``g_ref(0) exp(s(t) xi_re)``:
      propagating ``h(0) = g_ref^{-1} g(0)`` with eq. (1) gives the right class at every time.
      Entries of ``h`` are integrated with RK4, which leaves the group by ``O(dt^5)`` per step:
      negligible over one horizon, and ``h`` is re-measured at every re-plan. The NLP carries
      only the rows of ``h`` the pose cost reads (found from the cost's CasADi graph): each row
      of ``h`` evolves on its own under ``h_dot = h hat(xi)``, so dropping the others is exact.
      SE(2) keeps row 0 (``n + 3 = 6`` states instead of 12), SO(3) row 2 (6 instead of 12),
      SE(3) rows 0-2 (18 instead of 22; the constant last row is dropped).
    * Transverse pose error: :func:`releq_gym.mechanics.pose.pose_cost`, the smooth surrogate with
      the same second-order term as the environment's ``|pose error|^2`` (the one pose error of
      :mod:`releq_gym.mechanics.pose`; the same function builds the NumPy and the CasADi cost):
      SO(3): ``|h^T e3 - e3|^2 = 2 (1 - cos tilt)``; SE(2): ``2 (1 - cos heading) + offset^2``;
      SE(3) (``xi_re = e4``): ``3 - tr R_h + h_13^2 + h_23^2``. For an ``xi_re`` off the axis the
      environment already simulates the system in the frame where it lies on the axis
      (``env.unwrapped.system``), which is the system the model is built from.
    * Discretisation: direct multiple shooting on a grid of ``steps_per_interval`` environment
      control steps (piecewise-constant action per interval, a coarser grid than the environment
      when ``steps_per_interval > 1``), each environment step integrated with ``rk4_substeps``
      classical RK4 steps. Per solve the cost is the exact Hessian of the Lagrangian (an SX graph
      of ~2.7M instructions on SE(3), ~60% of a warm re-plan's time): with a warm start a re-plan
      takes 2-3 IPOPT iterations on every group.

Cost (mapping to the environment's reward)
    The environment pays ``-dt (w_speed (speed - target)^2 + w_transverse |xi - speed xi_re|^2
    + w_pose |pose error|^2 + w_force |action|^2)`` per step. The MPC stage cost is exactly this
    per-step cost (the negative predicted reward) at every environment step of the horizon, with
    the environment's weights multiplied by the ``cost.scale`` factors of the YAML (all 1 by
    default), plus a terminal cost: ``terminal_time`` times the state part of the stage cost at
    the end of the horizon (the error held for that many more time units, a cost-to-go
    approximation) plus ``terminal_speed_weight (speed - target)^2`` (a soft terminal constraint).
    The latter is needed because the speed moves only through Lie brackets, quadratically in the
    force: removing a speed error ``e`` costs ``O(e)`` (transverse velocity) but saves ``O(e^2)``,
    so the reward's weights alone make any finite-horizon MPC stop at an offset of order
    ``w_transverse / (w_speed T)``. Measured on the satellite, 0.2 -> 0.5: under the first reward
    weights (speed 10, transverse 10, pose 1, force 0.01) it stopped 0.015 short, above the
    evaluation's 1e-2 tolerance (1.4e-3 with the default ``terminal_speed_weight``); under the
    current weights (100, 1, 1, 0.1) the offset is 1e-4 without it and 5e-5 with it, so the term
    is a guard for weight sets like the former. The action bound ``|action_i| <= 1`` is a hard box
    constraint. The environment's termination charge (leaving the velocity box) is not modelled:
    the MPC's own cost keeps it far from the box (every benchmark episode runs to its end).

Receding horizon
    Re-plans every ``replan_every`` environment steps from the measured ``info["xi"]``,
    ``info["g"]``, ``info["g_ref"]``, ``info["target_speed"]`` (full-state feedback), warm-started
    from the previous plan shifted in time (primal and, with ``warm_start_init_point``, the
    multipliers, started with a small barrier parameter ``mu_init = 1e-4``). The NLP is built once
    per agent and parametrised by the measured state and the target speed. A solve with nothing
    to warm-start from (the first of an episode, or a seeded guess) uses a second ``nlpsol`` with
    IPOPT's default barrier start (``mu_init = 0.1``) over the same derivative functions (shared,
    not derived again): from a cold start the small ``mu_init`` costs iterations (on SE(3) the
    first solve took 44 iterations with it, 16 without).

    ``u = 0`` is a stationary point of the NLP on the relative equilibrium (the speed is not
    linearly controllable, Assumption 1), so an all-zero initial guess would stall IPOPT there. When
    the warm start is (nearly) zero and the speed is off target, the initial guess is seeded with
    small out-of-phase sinusoids (a Lie-bracket excitation, amplitude ``seed.amplitude = 0.01``
    of the action bound), rolled out through the model. The seed only has to leave the
    stationary point: IPOPT finds saturating plans from it when the error needs them. A large
    seed is a guess far from the optimum: on SE(3) amplitude 0.3 led IPOPT to local minima 30 to
    300 times costlier after 120-230 iterations (over the solve budget), amplitude 0.01 to the
    best plan found in 15-35 (measured on speed changes of +-0.02 to +-0.2 on all three ids). If
    IPOPT still returns a zero plan from that seed (a local minimum of the finite-horizon cost),
    the agent re-seeds only once the speed error has doubled, so it does not pay for a seeded
    solve at every re-plan.

Failures
    A failed solve (IPOPT status other than solved / solved to acceptable level, e.g. the CPU-time
    or iteration limit, a non-finite result, or any exception from the solver) never crashes an
    episode: the agent keeps executing the previous plan's next action (or zero force when there is
    no plan left) and counts the event in :attr:`MPCAgent.stats`.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from releq_gym.mechanics import MechanicalSystem
from releq_gym.mechanics.pose import pose_cost

from .errors import ConfigError
from .speed_control import releq_attributes

ca: Any
try:  # CasADi is the optional ``mpc`` extra.
    import casadi as ca
except ImportError:  # pragma: no cover - exercised only without the extra
    ca = None

__all__ = ["DEFAULT_CONFIG", "MPCAgent", "load_config", "transverse_pose_cost_numeric"]

#: The MPC settings: the one set of defaults (a YAML file or a mapping overrides keys of it).
#:
#: * ``steps_per_interval``: one piecewise-constant action per this many environment control steps
#:   (``dt = 2 pi / 64`` by default); ``rk4_substeps`` RK4 steps integrate each environment step.
#: * ``horizon``: grid intervals in the horizon (25 x 4 steps x dt = 9.8 time units by default).
#: * ``replan_every``: re-plan every this many environment steps (warm-started from the shifted
#:   previous plan); at most ``steps_per_interval * horizon``.
#: * ``fallback``: after a failed solve, ``"previous"`` keeps executing the previous plan (zero
#:   once it runs out), ``"zero"`` applies zero force until the next successful solve.
#: * ``cost.weights``: ``None`` (the environment's reward weights) or a mapping with ``w_speed``,
#:   ``w_transverse``, ``w_pose``, ``w_force``; ``cost.scale``: multipliers on them (1: the MPC
#:   minimises exactly the negative predicted reward); ``cost.terminal_time``: the state part of
#:   the stage cost at the horizon's end held for this many time units (200 ~ the default episode,
#:   ``64 pi``); ``cost.terminal_speed_weight``: extra terminal weight on ``(speed - target)^2``,
#:   a soft terminal constraint (module docstring, Cost).
#: * ``seed``: the initial guess when the warm start is (nearly) zero and
#:   ``|speed - target| > speed_error_threshold``: ``amplitude * sin(frequency t + i pi / 2)``
#:   (``u = 0`` is a stationary point of the NLP on the relative equilibrium); small, so that it
#:   leaves the stationary point without steering IPOPT to a distant local minimum (module
#:   docstring, Receding horizon).
#: * ``solver``: IPOPT options; ``max_cpu_time`` / ``max_wall_time`` are limits per re-plan in
#:   seconds (hitting one is a failed solve); ``warm_start_init_point: True`` also warm-starts the
#:   multipliers with ``mu_init = 1e-4`` (halves the iterations at steady state, 4 -> 2); solves
#:   with nothing to warm-start from use IPOPT's default start either way.
DEFAULT_CONFIG: dict[str, Any] = {
    "steps_per_interval": 4,
    "horizon": 25,
    "rk4_substeps": 1,
    "replan_every": 4,
    "fallback": "previous",
    "cost": {
        "weights": None,
        "scale": {"w_speed": 1.0, "w_transverse": 1.0, "w_pose": 1.0, "w_force": 1.0},
        "terminal_time": 200.0,
        "terminal_speed_weight": 2.0e4,
    },
    "seed": {"amplitude": 0.01, "frequency": 1.0, "speed_error_threshold": 1e-3},
    "solver": {
        "tol": 1e-6,
        "acceptable_tol": 1e-4,
        "acceptable_iter": 5,
        "max_iter": 100,
        "max_cpu_time": 2.0,
        "max_wall_time": 4.0,
        "linear_solver": "mumps",
        "warm_start_init_point": True,
        "print_level": 0,
    },
}

#: Reward weights assumed when the YAML sets none and the environment has none.
FALLBACK_WEIGHTS = {"w_speed": 1.0, "w_transverse": 0.1, "w_pose": 0.1, "w_force": 0.01}
_WEIGHT_KEYS = tuple(FALLBACK_WEIGHTS)

_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}


def _merge(base: dict, override: Mapping) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_config(config: str | Path | Mapping | None = None) -> dict[str, Any]:
    """The MPC settings: :data:`DEFAULT_CONFIG`, overridden by ``config``.

    Args:
        config: ``None`` (the defaults), a path to a YAML file of overrides, or a mapping of
            overrides (nested keys merge, e.g. ``{"horizon": 40, "solver": {"max_cpu_time": 0.5}}``).

    Returns:
        The merged and validated configuration dictionary.

    Raises:
        FileNotFoundError: for a path that does not exist.
        ConfigError: (a ``ValueError``) for a file that is not YAML or not a mapping, unknown keys
            or invalid values; the message names the file (or "MPC config") and the key.
    """
    where = "MPC config"
    if isinstance(config, (str, Path)):
        import yaml

        path = Path(config)
        where = f"MPC config {path}"
        if not path.is_file():
            raise FileNotFoundError(f"{where} not found")
        try:
            loaded = yaml.safe_load(path.read_text())
        except (yaml.YAMLError, UnicodeDecodeError) as error:
            raise ConfigError(f"{where}: not valid YAML ({error})") from None
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, Mapping):
            raise ConfigError(
                f"{where}: must hold a mapping of settings, got {type(loaded).__name__}"
            )
        overrides: Mapping = loaded
    elif config is None:
        overrides = {}
    elif isinstance(config, Mapping):
        overrides = config
    else:
        raise TypeError(f"config must be None, a YAML path or a mapping, got {config!r}")
    _check_keys(where, overrides, DEFAULT_CONFIG, "")
    merged = _merge(DEFAULT_CONFIG, overrides)
    _check_values(where, merged)
    return merged


def _check_keys(where: str, overrides: Mapping, defaults: Mapping, prefix: str) -> None:
    unknown = [key for key in overrides if key not in defaults]
    if unknown:
        level = "top-level " if not prefix else f"{prefix.rstrip('.')} "
        raise ConfigError(
            f"{where}: unknown MPC config keys {sorted(map(str, unknown))} ({level}keys); "
            f"known: {sorted(defaults)}"
        )
    for key, value in overrides.items():
        default = defaults[key]
        if isinstance(default, dict):
            if not isinstance(value, Mapping):
                raise ConfigError(f"{where}: {prefix}{key} must be a mapping, got {value!r}")
            _check_keys(where, value, default, f"{prefix}{key}.")


def _check_values(where: str, c: dict[str, Any]) -> None:
    def fail(key: str, what: str) -> None:
        value: Any = c
        for part in key.split("."):
            value = value[part]
        raise ConfigError(f"{where}: {key} must be {what}, got {value!r}")

    def integer(key: str, minimum: int) -> None:
        value: Any = c
        for part in key.split("."):
            value = value[part]
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            fail(key, "a positive integer" if minimum == 1 else f"an integer >= {minimum}")

    def number(key: str, positive: bool) -> None:
        value: Any = c
        for part in key.split("."):
            value = value[part]
        ok = not isinstance(value, bool) and isinstance(
            value, (int, float, np.integer, np.floating)
        )
        if ok:
            x = float(value)
            ok = math.isfinite(x) and (x > 0.0 if positive else x >= 0.0)
        if not ok:
            fail(key, "a finite number > 0" if positive else "a finite number >= 0")

    for key in ("steps_per_interval", "horizon", "rk4_substeps", "replan_every"):
        integer(key, 1)
    if c["replan_every"] > c["steps_per_interval"] * c["horizon"]:
        raise ConfigError(
            f"{where}: replan_every must not exceed the horizon (steps_per_interval * horizon)"
        )
    if c["fallback"] not in ("previous", "zero"):
        fail("fallback", "'previous' or 'zero'")
    weights = c["cost"]["weights"]
    if weights is not None:
        if not isinstance(weights, Mapping):
            fail("cost.weights", f"null or a mapping of {list(_WEIGHT_KEYS)}")
        unknown = set(weights) - set(_WEIGHT_KEYS)
        if unknown:
            raise ConfigError(
                f"{where}: cost.weights: unknown keys {sorted(map(str, unknown))}; "
                f"known: {list(_WEIGHT_KEYS)}"
            )
        for key in weights:
            number(f"cost.weights.{key}", positive=False)
    for key in _WEIGHT_KEYS:
        number(f"cost.scale.{key}", positive=False)
    number("cost.terminal_time", positive=False)
    number("cost.terminal_speed_weight", positive=False)
    number("seed.amplitude", positive=False)
    number("seed.frequency", positive=True)
    number("seed.speed_error_threshold", positive=False)
    for key in ("tol", "acceptable_tol", "max_cpu_time", "max_wall_time"):
        number(f"solver.{key}", positive=True)
    integer("solver.acceptable_iter", 0)
    integer("solver.max_iter", 1)
    integer("solver.print_level", 0)
    if not isinstance(c["solver"]["linear_solver"], str):
        fail("solver.linear_solver", "a string (an IPOPT linear solver, e.g. mumps)")
    if not isinstance(c["solver"]["warm_start_init_point"], bool):
        fail("solver.warm_start_init_point", "true or false")


# ---------------------------------------------------------------------------------- the model
def _basis_matrices(group) -> tuple[list[np.ndarray], list[np.ndarray]]:
    eye = np.eye(group.dim)
    return [group.ad(e) for e in eye], [group.hat(e) for e in eye]


def transverse_pose_cost_numeric(system: MechanicalSystem, h: np.ndarray) -> float:
    """The MPC's smooth surrogate of ``|pose error|^2`` for ``h = g_ref^{-1} g``
    (:func:`releq_gym.mechanics.pose.pose_cost`)."""
    return float(pose_cost(system.group, system.xi_re, np.asarray(h, dtype=float)))


class _Model:
    """Symbolic eq. (1) + (3) and the discrete multiple-shooting NLP for one system and config.

    ``f`` and ``env_step`` act on the full state ``(xi, vec(h))``; the NLP, ``interval`` and
    ``rollout`` act on the reduced state ``(xi, vec(h[rows, :]))`` (column-major), where ``rows``
    are the rows of ``h`` the pose cost depends on (found structurally from the CasADi graph of
    :func:`~releq_gym.mechanics.pose.pose_cost`). The reduction is exact: ``h_dot = h hat(xi)``
    evolves each row of ``h`` on its own, so the rows the cost never reads can be dropped (SE(2):
    row 0, SO(3): row 2, SE(3): rows 0-2; the constant last row of SE(n) is one of them).
    """

    def __init__(self, system, dt: float, max_force: float, weights: dict, config: dict) -> None:
        self.system = system
        self.n = system.n
        self.m = system.m
        self.k = k = system.group.matrix_dim
        self.nx_full = self.n + k * k
        self.dt = float(dt)
        self.spi = int(config["steps_per_interval"])
        self.N = int(config["horizon"])
        self.substeps = int(config["rk4_substeps"])
        self.weights = dict(weights)
        self.terminal_time = float(config["cost"]["terminal_time"])
        self.terminal_speed_weight = float(config["cost"]["terminal_speed_weight"])

        n, m = self.n, self.m
        ad_basis, hat_basis = _basis_matrices(system.group)
        I = ca.DM(np.asarray(system.inertia, dtype=float))
        Iinv = ca.DM(np.asarray(system.inertia_inv, dtype=float))
        Bf = ca.DM(np.asarray(system.B, dtype=float) * float(max_force))  # action -> xi_dot
        # speed(xi): last coefficient of xi in the basis {b_1..b_m, xi_re}
        speed_row = np.linalg.inv(np.asarray(system.basis, dtype=float))[-1]
        xi_re = np.asarray(system.xi_re, dtype=float)

        # the rows of h the pose cost reads: the reduced state carries only these
        h_sym = ca.SX.sym("h", k, k)
        pose_sym = pose_cost(system.group, system.xi_re, h_sym)
        self.rows = [
            r for r in range(k) if any(ca.depends_on(pose_sym, h_sym[r, c]) for c in range(k))
        ]
        nr = len(self.rows)
        self.nx = n + nr * k

        def field(xi: Any, h: Any, a: Any) -> tuple[Any, Any]:
            ad_xi: Any = sum(xi[i] * ca.DM(ad_basis[i]) for i in range(n))
            hat_xi: Any = sum(xi[i] * ca.DM(hat_basis[i]) for i in range(n))
            xi_dot = ca.mtimes(Iinv, ca.mtimes(ad_xi.T, ca.mtimes(I, xi))) + ca.mtimes(Bf, a)
            return xi_dot, ca.mtimes(h, hat_xi)

        a = ca.SX.sym("a", m)
        target = ca.SX.sym("target")
        # full state (xi, vec(h)): the continuous-time right-hand side of (3) and (1)
        x = ca.SX.sym("x", self.nx_full)
        xi_dot, h_dot = field(x[:n], ca.reshape(x[n:], k, k), a)
        f = ca.Function("f", [x, a], [ca.vertcat(xi_dot, ca.reshape(h_dot, k * k, 1))])
        self.f = f
        # reduced state (xi, vec(h[rows, :]))
        xr = ca.SX.sym("xr", self.nx)
        xi_dot_r, rows_dot = field(xr[:n], ca.reshape(xr[n:], nr, k), a)
        f_red = ca.Function("f_red", [xr, a], [ca.vertcat(xi_dot_r, ca.reshape(rows_dot, -1, 1))])

        w = self.weights

        def state_cost_of(xs: Any, h: Any, tgt: Any) -> tuple[Any, Any]:
            xi = xs[:n]
            speed = ca.dot(ca.DM(speed_row), xi)
            transverse = xi - speed * ca.DM(xi_re)
            pose = pose_cost(system.group, system.xi_re, h)
            cost = (
                w["w_speed"] * (speed - tgt) ** 2
                + w["w_transverse"] * ca.sumsqr(transverse)
                + w["w_pose"] * pose
            )
            return cost, speed

        def full_h(xs: Any) -> Any:
            # rows not carried are never read by the cost: identity rows stand in for them
            block = ca.reshape(xs[n:], nr, k)
            eye = ca.DM.eye(k)
            parts = [
                block[self.rows.index(r), :] if r in self.rows else eye[r, :] for r in range(k)
            ]
            return ca.vertcat(*parts)

        def rk4(fun: Any, x0: Any) -> Any:
            hsub = self.dt / self.substeps
            xk = x0
            for _ in range(self.substeps):
                k1 = fun(xk, a)
                k2 = fun(xk + 0.5 * hsub * k1, a)
                k3 = fun(xk + 0.5 * hsub * k2, a)
                k4 = fun(xk + hsub * k3, a)
                xk = xk + (hsub / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
            return xk

        cost_full, speed_full = state_cost_of(x, ca.reshape(x[n:], k, k), target)
        self.state_cost = ca.Function("l", [x, target], [cost_full])
        self.speed_fn = ca.Function("speed", [x], [speed_full])
        cost_red, speed_red = state_cost_of(xr, full_h(xr), target)
        state_cost_red = ca.Function("l_red", [xr, target], [cost_red])
        terminal = (
            self.terminal_time * cost_red + self.terminal_speed_weight * (speed_red - target) ** 2
        )
        self.terminal_cost = ca.Function("l_N", [xr, target], [terminal])

        # one environment step: RK4 substeps, stage cost = per-step env cost at the step's end
        xk = rk4(f, x)
        step_cost = self.dt * (self.state_cost(xk, target) + w["w_force"] * ca.sumsqr(a))
        self.env_step = ca.Function("env_step", [x, a, target], [xk, step_cost])
        xk_r = rk4(f_red, xr)
        step_cost_r = self.dt * (state_cost_red(xk_r, target) + w["w_force"] * ca.sumsqr(a))
        env_step_red = ca.Function("env_step_red", [xr, a, target], [xk_r, step_cost_r])
        # one grid interval = spi environment steps under the same action (reduced state)
        xi_, cost_ = xr, ca.SX(0)
        for _ in range(self.spi):
            xi_, c = env_step_red(xi_, a, target)
            cost_ = cost_ + c
        self.interval = ca.Function("interval", [xr, a, target], [xi_, cost_])
        self._rollout = self.interval.mapaccum("rollout", self.N)  # states 1..N in one call

        # direct multiple shooting NLP, parameters p = (x0, target); one flat SX graph
        N = self.N
        X = ca.SX.sym("X", self.nx, N + 1)
        U = ca.SX.sym("U", m, N)
        p = ca.SX.sym("p", self.nx + 1)
        x0, tgt = p[: self.nx], p[self.nx]
        J: Any = 0
        g = [X[:, 0] - x0]
        for k_ in range(N):
            x_next, c = self.interval(X[:, k_], U[:, k_], tgt)
            J = J + c
            g.append(X[:, k_ + 1] - x_next)
        J = J + self.terminal_cost(X[:, N], tgt)
        wvar = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
        self.n_w = int(wvar.shape[0])
        self.n_g = self.nx * (N + 1)
        self.lbx = np.concatenate([np.full(self.nx * (N + 1), -np.inf), -np.ones(m * N)])
        self.ubx = np.concatenate([np.full(self.nx * (N + 1), np.inf), np.ones(m * N)])
        self._nlp = {"x": wvar, "p": p, "f": J, "g": ca.vertcat(*g)}
        sol = config["solver"]
        self._ipopt = {
            "tol": float(sol["tol"]),
            "acceptable_tol": float(sol["acceptable_tol"]),
            "acceptable_iter": int(sol["acceptable_iter"]),
            "max_iter": int(sol["max_iter"]),
            "max_cpu_time": float(sol["max_cpu_time"]),
            "max_wall_time": float(sol["max_wall_time"]),
            "linear_solver": str(sol["linear_solver"]),
            "print_level": int(sol["print_level"]),
            "sb": "yes",
        }
        self.warm_start_init_point = bool(sol["warm_start_init_point"])
        ipopt = dict(self._ipopt)
        if self.warm_start_init_point:
            ipopt.update({"warm_start_init_point": "yes", "mu_init": 1e-4})
        opts: dict[str, Any] = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol("releq_mpc", "ipopt", self._nlp, opts)
        # the solver for a solve without multipliers to warm-start from: IPOPT's default barrier
        # start (mu_init = 0.1), the same NLP and the same derivative functions (shared, not
        # derived again); the same object as ``solver`` when warm_start_init_point is off
        self.cold_solver = self.solver
        if self.warm_start_init_point:
            cold_opts: dict[str, Any] = {
                "ipopt": dict(self._ipopt),
                "print_time": False,
                "error_on_fail": False,
                "grad_f": self.solver.get_function("nlp_grad_f"),
                "jac_g": self.solver.get_function("nlp_jac_g"),
                "hess_lag": self.solver.get_function("nlp_hess_l"),
            }
            self.cold_solver = ca.nlpsol("releq_mpc_cold", "ipopt", self._nlp, cold_opts)

    def reduce(self, x_full: np.ndarray) -> np.ndarray:
        """Full state ``(xi, vec(h))`` -> reduced state ``(xi, vec(h[rows, :]))``."""
        x_full = np.asarray(x_full, dtype=float)
        h = x_full[self.n :].reshape(self.k, self.k, order="F")
        return np.concatenate([x_full[: self.n], h[self.rows, :].reshape(-1, order="F")])

    def pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """``(N+1, nx)``, ``(N, m)`` -> decision vector (column-major ``X`` then ``U``)."""
        return np.concatenate([X.reshape(-1), U.reshape(-1)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Decision vector -> ``X (N+1, nx)``, ``U (N, m)``."""
        k = self.nx * (self.N + 1)
        return w[:k].reshape(self.N + 1, self.nx), w[k:].reshape(self.N, self.m)

    def rollout(self, x0: np.ndarray, U: np.ndarray, target: float) -> np.ndarray:
        """States at the grid nodes, ``(N+1, nx)``, under the plan ``U`` (for initial guesses)."""
        X_next = self._rollout(x0, np.asarray(U, dtype=float).T, np.full((1, self.N), target))[0]
        return np.vstack([np.asarray(x0, dtype=float)[None, :], np.asarray(X_next).T])


# ---------------------------------------------------------------------------------- the agent
class MPCAgent:
    """Receding-horizon nonlinear MPC for the releq environments (see the module docstring).

    Args:
        env: a ``ReleqPlanarBody-v0`` / ``ReleqSatellite-v0`` environment (wrapped or not); the
            agent reads ``env.unwrapped.system``, ``dt``, ``max_force`` and, when present,
            ``reward_weights``.
        config: ``None`` (:data:`DEFAULT_CONFIG`), a YAML path, or a mapping of overrides.

    Attributes:
        config: the merged settings.
        weights: the cost weights actually used (environment weights times ``cost.scale``).
        stats: cumulative counters since construction (see :meth:`stats`).
        plan: the current plan of actions, ``(horizon, m)`` on the grid, or ``None``.

    Raises:
        ImportError: when CasADi is not installed (``pip install "releq_gym[mpc]"``).
        TypeError: ``env`` is not a releq_gym environment.
        ConfigError: a bad ``config`` (named file and key).
    """

    name = "mpc"

    def __init__(self, env, config: str | Path | Mapping | None = None) -> None:
        if ca is None:
            raise ImportError('MPCAgent needs CasADi: pip install "releq_gym[mpc]" (casadi>=3.6)')
        base, self.system = releq_attributes(env, "MPCAgent")
        self.env = env
        self.dt = float(base.dt)
        self.max_force = float(base.max_force)
        self.config = load_config(config)
        self.weights = self._resolve_weights(base)
        self._model = _Model(self.system, self.dt, self.max_force, self.weights, self.config)
        self.spi = self._model.spi
        self.horizon = self._model.N
        self.replan_every = int(self.config["replan_every"])
        self._speed_row = np.linalg.inv(np.asarray(self.system.basis, dtype=float))[-1]
        self._total = self._zero_counters()
        self._episode = self._zero_counters()
        self._solver_in_use: Any = self._model.solver
        self._reset_plan()

    # ------------------------------------------------------------------ configuration
    def _resolve_weights(self, base) -> dict[str, float]:
        cost = self.config["cost"]
        weights = dict(FALLBACK_WEIGHTS)
        source = cost.get("weights")
        if source is None:
            source = getattr(base, "reward_weights", None)
        if source is not None:
            if not isinstance(source, Mapping):
                source = {k: getattr(source, k) for k in FALLBACK_WEIGHTS if hasattr(source, k)}
            for key in FALLBACK_WEIGHTS:
                if key in source:
                    weights[key] = float(source[key])
                elif key.removeprefix("w_") in source:
                    weights[key] = float(source[key.removeprefix("w_")])
        scale = cost.get("scale") or {}
        for key in weights:
            weights[key] *= float(scale.get(key, 1.0))
            if not math.isfinite(weights[key]) or weights[key] < 0:
                raise ValueError(f"cost weight {key} must be finite and >= 0, got {weights[key]}")
        return weights

    # ------------------------------------------------------------------ counters
    @staticmethod
    def _zero_counters() -> dict[str, Any]:
        return {
            "n_steps": 0,
            "n_solves": 0,
            "n_failures": 0,
            "n_fallbacks": 0,
            "n_zero_fallbacks": 0,
            "n_fallback_steps": 0,
            "n_seeded": 0,
            "solve_seconds_total": 0.0,
            "solve_seconds_max": 0.0,
            "iterations_total": 0,
            "last_status": None,
        }

    @staticmethod
    def _summary(c: dict[str, Any]) -> dict[str, Any]:
        out = dict(c)
        n = max(c["n_solves"], 1)
        out["solve_seconds_mean"] = c["solve_seconds_total"] / n if c["n_solves"] else 0.0
        out["iterations_mean"] = c["iterations_total"] / n if c["n_solves"] else 0.0
        return out

    @property
    def stats(self) -> dict[str, Any]:
        """Cumulative counters since construction.

        Keys: ``n_steps`` (actions returned), ``n_solves`` (NLP solves attempted = re-plans),
        ``n_failures`` (solves that failed: status, exception or non-finite result),
        ``n_fallbacks`` (re-plans that fell back; equals ``n_failures``), ``n_zero_fallbacks``
        (fallbacks with no previous plan left, so zero force), ``n_fallback_steps`` (actions taken
        from a stale plan or zero after a failure), ``n_seeded`` (solves whose initial guess was
        seeded with the excitation), ``solve_seconds_total/mean/max`` (wall seconds per re-plan),
        ``iterations_total/mean`` (IPOPT iterations), ``last_status`` (IPOPT return status).
        """
        return self._summary(self._total)

    @property
    def episode_stats(self) -> dict[str, Any]:
        """The same counters as :attr:`stats`, since the last :meth:`reset`."""
        return self._summary(self._episode)

    def reset_stats(self) -> None:
        """Zero the cumulative counters."""
        self._total = self._zero_counters()

    # ------------------------------------------------------------------ agent interface
    def _reset_plan(self) -> None:
        self.plan: np.ndarray | None = None
        self._w: np.ndarray | None = None  # last primal solution (for warm starts)
        self._lam_g: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._step = 0  # environment steps since reset
        self._plan_start = 0  # step at which self.plan[0] applies
        self._next_replan = 0
        self._fallback_mode = False
        # speed error at which a seeded solve still returned a zero plan (a local minimum of the
        # finite-horizon cost, see the module docstring): re-seed only if the error doubles
        self._seed_floor = 0.0

    def reset(self, obs=None, info: Mapping | None = None) -> None:  # noqa: ANN001
        """Start an episode: drop the plan and the warm start, zero :attr:`episode_stats`."""
        self._reset_plan()
        self._episode = self._zero_counters()

    def act(self, obs, info: Mapping) -> np.ndarray:  # noqa: ANN001
        """The action for the current step, re-planning every ``replan_every`` steps.

        Args:
            obs: the observation (unused: the MPC uses full-state feedback from ``info``).
            info: the environment's info with ``xi``, ``g``, ``g_ref`` and ``target_speed``.

        Returns:
            ``float32`` action of shape ``(m,)`` in ``[-1, 1]``.
        """
        if info is None:
            raise ValueError("MPCAgent needs the environment's info dict (full-state feedback)")
        if self._step >= self._next_replan:
            self._replan(info)
            self._next_replan = self._step + self.replan_every
        action = self._planned_action(self._step)
        if self._fallback_mode:
            self._count("n_fallback_steps")
        self._step += 1
        self._count("n_steps")
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    __call__ = act

    # ------------------------------------------------------------------ internals
    def _count(self, key: str, value: float = 1) -> None:
        self._total[key] += value
        self._episode[key] += value

    def _planned_action(self, step: int) -> np.ndarray:
        if self.plan is None:
            return np.zeros(self.system.m)
        k = (step - self._plan_start) // self.spi
        if 0 <= k < self.horizon:
            return self.plan[k]
        return np.zeros(self.system.m)

    def measured_state(self, info: Mapping) -> tuple[np.ndarray, float]:
        """``(x0, target)``: ``x0 = (xi, vec(g_ref^{-1} g))`` (column-major) from ``info``."""
        xi = np.asarray(info["xi"], dtype=float).reshape(-1)
        g = np.asarray(info["g"], dtype=float)
        k = self.system.group.matrix_dim
        g_ref = np.asarray(info.get("g_ref", np.eye(k)), dtype=float)
        h = self.system.group.inverse(g_ref) @ g
        return np.concatenate([xi, h.reshape(-1, order="F")]), float(info["target_speed"])

    def _initial_guess(self, x0: np.ndarray, target: float) -> tuple[np.ndarray, bool]:
        model = self._model
        N, m = model.N, model.m
        shift = 0
        U = np.zeros((N, m))
        X = None
        if self._w is not None:
            Xp, Up = model.unpack(self._w)
            shift = max(0, (self._step - self._plan_start) // self.spi)
            if shift < N:
                U[: N - shift] = Up[shift:]
                U[N - shift :] = Up[-1]
                X = np.vstack([Xp[shift:], np.repeat(Xp[-1:], shift, axis=0)])
        seeded = False
        seed = self.config["seed"]
        speed_error = abs(float(self._speed_row @ x0[: model.n]) - target)
        threshold = max(float(seed["speed_error_threshold"]), 2.0 * self._seed_floor)
        if np.abs(U).max() < 1e-3 and speed_error > threshold:
            t = (np.arange(N) + 0.5) * self.spi * self.dt * float(seed["frequency"])
            amp = float(seed["amplitude"])
            phases = np.arange(m) * (np.pi / 2.0)
            U = amp * np.sin(t[:, None] + phases[None, :])
            X = None
            seeded = True
        if X is None:
            X = model.rollout(x0, U, target)
        else:
            X = X.copy()
            X[0] = x0
        return model.pack(X, U), seeded

    def _replan(self, info: Mapping) -> None:
        model = self._model
        x_full, target = self.measured_state(info)
        if not (np.all(np.isfinite(x_full)) and math.isfinite(target)):
            self._fail("non-finite measurement")
            return
        x0 = model.reduce(x_full)
        w0, seeded = self._initial_guess(x0, target)
        if seeded:
            self._count("n_seeded")
        args = {
            "x0": w0,
            "p": np.concatenate([x0, [target]]),
            "lbx": model.lbx,
            "ubx": model.ubx,
            "lbg": 0.0,
            "ubg": 0.0,
        }
        # warm: the shifted multipliers of the last plan; cold (first solve of an episode or a
        # seeded guess): IPOPT's default barrier start, from the same derivative functions
        warm = model.warm_start_init_point and self._lam_g is not None and not seeded
        if warm:
            args["lam_g0"], args["lam_x0"] = self._shifted_multipliers()
        start = time.perf_counter()
        try:
            self._solver_in_use = model.solver if warm else model.cold_solver
            result = self._solve(args)
            solver_stats = self._solver_in_use.stats()
            status = str(solver_stats.get("return_status", "unknown"))
            iterations = int(solver_stats.get("iter_count", 0))
        except Exception as error:  # noqa: BLE001 - a solver error must never end an episode
            result, status, iterations = None, f"exception: {type(error).__name__}: {error}", 0
        elapsed = time.perf_counter() - start
        self._count("n_solves")
        self._count("solve_seconds_total", elapsed)
        self._count("iterations_total", iterations)
        for counters in (self._total, self._episode):
            counters["solve_seconds_max"] = max(counters["solve_seconds_max"], elapsed)
            counters["last_status"] = status
        w = None if result is None else np.asarray(result["x"], dtype=np.float64).ravel()
        if result is None or status not in _SUCCESS or w is None or not np.all(np.isfinite(w)):
            self._fail(status)
            return
        self._w = w
        self._lam_g = np.asarray(result["lam_g"], dtype=np.float64).ravel()
        self._lam_x = np.asarray(result["lam_x"], dtype=np.float64).ravel()
        self.plan = np.clip(model.unpack(w)[1], -1.0, 1.0)
        if seeded and np.abs(self.plan).max() < 1e-3:
            self._seed_floor = abs(float(self._speed_row @ x0[: model.n]) - target)
        self._plan_start = self._step
        self._fallback_mode = False

    def _shifted_multipliers(self) -> tuple[np.ndarray, np.ndarray]:
        """The last solve's multipliers shifted in time like the primal warm start."""
        model = self._model
        N, nx, m = model.N, model.nx, model.m
        shift = min(max(0, (self._step - self._plan_start) // self.spi), N)
        assert self._lam_g is not None and self._lam_x is not None
        lam_g = self._lam_g.reshape(N + 1, nx)  # block 0: X_0 = x0; block k+1: shooting gap k
        lam_g = np.vstack([lam_g[shift:], np.repeat(lam_g[-1:], shift, axis=0)])
        lam_x = self._lam_x.copy()
        k = nx * (N + 1)  # state bounds are infinite: their multipliers stay zero
        lam_u = lam_x[k:].reshape(N, m)
        lam_x[k:] = np.vstack([lam_u[shift:], np.repeat(lam_u[-1:], shift, axis=0)]).ravel()
        return lam_g.ravel(), lam_x

    def _solve(self, args: dict) -> dict:
        """One IPOPT call (a separate method so tests can inject failures)."""
        return self._solver_in_use(**args)

    def _fail(self, status: str) -> None:
        self._count("n_failures")
        self._count("n_fallbacks")
        self._fallback_mode = True
        for counters in (self._total, self._episode):
            counters["last_status"] = status
        if self.config["fallback"] == "zero":
            self.plan = None
        k = (self._step - self._plan_start) // self.spi
        if self.plan is None or k >= self.horizon:
            self._count("n_zero_fallbacks")

    # ------------------------------------------------------------------ diagnostics
    def predicted_trajectory(self) -> dict[str, np.ndarray] | None:
        """The last successful plan (or ``None``): grid times ``t``, states ``X`` (the NLP's
        reduced state ``(xi, vec(h[rows, :]))``, rows in ``agent._model.rows``), actions ``U`` and
        the predicted ``speed``."""
        if self._w is None:
            return None
        X, U = self._model.unpack(self._w)
        t = np.arange(self.horizon + 1) * self.spi * self.dt
        return {"t": t, "X": X, "U": U, "speed": X[:, : self.system.n] @ self._speed_row}

    def __repr__(self) -> str:
        return (
            f"MPCAgent(system={self.system.name}, horizon={self.horizon}x{self.spi} steps "
            f"= {self.horizon * self.spi * self.dt:.2f} time units, "
            f"replan_every={self.replan_every})"
        )
