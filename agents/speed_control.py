"""The paper's ``speed_control`` (Proposition 11) as a scripted full-state-feedback agent.

:class:`SpeedControlAgent` drives exactly the code of the continuous-time reference
(:func:`releq_gym.control.change_speed_steps`, Proposition 10) through a *plan/measure state
machine*: the primitive generator yields a segment ("apply this analytic control for ``2 pi``");
the agent samples it once, at the midpoints of the segment's environment steps (``steps_per_period``
of them), returns one sample per :meth:`SpeedControlAgent.act`, and when the segment is over sends
the measured ``(info["g"], info["xi"])`` back to the generator, which answers with the next segment
(or finishes the primitive, after which the next one starts from the same measurement).

What the agent reads: ``info["g"]``, ``info["xi"]``, ``info["g_ref"]`` (the reference
configuration ``g0`` of Proposition 10 at reset), ``info["target_speed"]``, ``info["t"]`` (to
check that it is called once per step) and the documented attributes ``env.unwrapped.system``,
``dt``, ``max_force``. Nothing private.

Sampling: each action is the control's value at the midpoint of its step divided by
``max_force`` (``sampling="midpoint"``, default), or its average over the step (``"average"``,
4-point Gauss-Legendre per step). A zero-order hold of ``u(t_k)`` shifts the applied control by
half a step, an ``O(dt)`` error, while the midpoint and the average err by ``O(dt^2)``. Measured
on the planar body (``eps = 0.1``, 64 steps per ``2 pi``), velocity error per primitive: value at
the step's start 4.7e-3 (about 100x the continuous-time error), midpoint 6.0e-5, average 8.7e-5;
on the satellite (``sigma = 0.3``, ``rho = 1``) the midpoint gives about 3.4e-4 at 64 steps and
2.3e-4 (the continuous-time value) at 128 (``tests/test_agents_speed_control.py``).

rho: a number runs Proposition 11 with that ``rho`` in every primitive. ``rho=None`` chooses, at the
start of each primitive ``k``, ``rho_k = clip((target - sigma_k) / eps^2, -rho_max, rho_max)`` with
``rho_max = 2`` by default, so the reference speed reaches the target exactly after
``ceil(|target - sigma_1| / (eps^2 rho_max))`` primitives and then holds it (``rho = 0``, which
stabilises the motion along the relative equilibrium). ``sigma_1`` is the measured speed at reset.
At ``eps = 0.1`` and ``rho_max = 2`` the speed changes by at most ``0.02`` per primitive (``4 pi``).

Range: with the defaults (``eps = 0.1``, ``rho_max = 2``) the agent reaches and holds the target
(final ``|speed - target|`` and transverse velocity below 1e-3, observed pose error below 5e-3) for
initial and target speeds in the environments' default range ``[0.2, 0.4]`` within the default
``duration = 64 pi``: a change of at most 0.2 takes at most 10 primitives (126 time units).
Measured over the grid ``{0.2, 0.225, ..., 0.4}^2`` by ``python -m experiments.agent_cost --range``
(final speed error <= 5e-15, no saturation) and tested in ``tests/test_agents_speed_control.py``.
Other ranges work as long as ``duration`` leaves room for ``|target - initial| / (eps^2 rho_max)``
primitives of ``4 pi``.

Force bound: by default (``respect_bound=True``) the agent builds each primitive's first half
before applying it and keeps its peak ``|u_i|`` at the instants it applies at most
``force_margin * max_force`` (``force_margin = 0.9``): where the nominal ``(eps, rho)`` would exceed
it, :func:`agents.force_bound.choose_primitive` shrinks ``rho`` (the speed step ``eps^2 rho``) by
bisection, then tries ``rho = 0`` with smaller ``eps``. A primitive with no admissible choice (the
correction of the measured error alone needs more force; or a second half, whose configuration
correction is fixed by the measurement at its start, above the limit) is applied as it is, clipped
by the environment, counted in ``episode_stats["infeasible_primitives"]``, and the agent's first
one raises a :class:`~agents.force_bound.ForceBoundWarning`. At the standard settings of both ids
the bound is not active (peak ``|u|`` at most 0.59 and 0.56 of ``max_force`` for the changes
``0.2 -> 0.4``), so the agent applies exactly the nominal primitives (tested bitwise). Measured on
the planar body with ``mass=2, inertia=0.5, arm=0.3``, ``0.2 -> 0.45``: at ``max_force`` 0.5 the
nominal choice asks for 1.08 ``max_force`` (131 clipped actions), the bound-aware agent for 0.90
(none clipped; target reached at ``t = 219`` instead of 156); at 0.2 the nominal choice diverges
from the target (15480 clipped actions), the bound-aware agent reaches it at ``t = 1373`` (steps of
about ``0.0023`` per primitive; ``experiments/results/bound_aware.md``, written by
``python -m experiments.bound_aware``). The peak grows with the speed step (about
``3.7 sqrt(eps^2 rho)`` on that body at ``sigma = 0.2``) and hardly with ``eps`` at a given step, so
under an active bound the step, not ``eps``, sets the time to target. ``mode="fastest"`` takes per
primitive the largest step towards the target that the bound and the accuracy budget
``epsilon <= eps <= eps_max`` (0.3, the end of Proposition 10's regime), ``|rho| <= rho_max`` allow:
``0.2 -> 0.4`` in 55 (planar) and 44 (satellite) time units instead of 119.

:class:`SpeedControlPolicy` is the adapter for SB3's ``evaluate_policy``: ``predict(obs, state,
episode_start, deterministic)`` reads the same information through the environments' public
accessor ``controller_state()`` (the ``info`` of the latest reset/step; ``docs/design.md``), one
agent per sub-environment, on a single environment, on SB3's ``DummyVecEnv`` and on
:func:`releq_gym.sb3.make_vec_env` (whose ``env_method("controller_state")`` returns one dict per
sub-environment).
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from typing import Any

import numpy as np

from releq_gym import env_ids
from releq_gym.control import (
    EPS_REGIME,
    ChangeSpeedResult,
    RegimeWarning,
    SampleGrid,
    Segment,
    change_speed_steps,
)
from releq_gym.mechanics import MechanicalSystem
from releq_gym.validation import ArgumentTypeError, finite, in_range, positive

from .force_bound import (
    DEFAULT_FORCE_MARGIN,
    ForceBoundWarning,
    check_force_margin,
    check_mode,
    choose_primitive,
)

__all__ = [
    "DEFAULT_FORCE_MARGIN",
    "DEFAULT_RHO_MAX",
    "ForceBoundWarning",
    "SpeedControlAgent",
    "SpeedControlPolicy",
    "releq_attributes",
]

#: Bound on |rho| when rho is chosen per primitive (rho=None).
DEFAULT_RHO_MAX: float = 2.0

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


def releq_attributes(env: Any, agent: str) -> tuple[Any, Any]:
    """``(env.unwrapped, system)`` of a releq_gym environment; ``TypeError`` naming ``env``
    for any other environment (the agents need the system model and the full state)."""
    base = getattr(env, "unwrapped", env)
    system = getattr(base, "system", None)
    if not isinstance(system, MechanicalSystem) or not all(
        hasattr(base, name) for name in ("dt", "max_force")
    ):
        spec = getattr(base, "spec", None)
        name = getattr(spec, "id", None) or type(base).__name__
        raise TypeError(
            f"env: {agent} needs a releq_gym environment (one of {', '.join(env_ids())}: it "
            f"reads the system model and the full state from it), got {name}"
        )
    return base, system


class SpeedControlAgent:
    """Proposition 11's ``speed_control`` acting in ``ReleqPlanarBody-v0`` / ``ReleqSatellite-v0``.

    Args:
        env: the environment (wrapped or not); reads ``env.unwrapped.system``, ``dt``, ``max_force``.
        epsilon: ``eps`` of Propositions 10-11 (``0 < eps < 1``).
        rho: a fixed ``rho`` for every primitive, or ``None`` to steer towards
            ``info["target_speed"]`` with ``|rho| <= rho_max`` and then hold (``rho = 0``).
        rho_max: the bound on ``|rho|`` when ``rho is None`` (default :data:`DEFAULT_RHO_MAX`).
        sampling: ``"midpoint"`` (default) or ``"average"``.
        respect_bound: choose each primitive's ``(eps, rho)`` so that its first half's peak force
            (at the instants the agent applies) is at most ``force_margin * max_force``
            (:mod:`agents.force_bound`; default ``True``). ``False``: the nominal choice always,
            clipped by the environment where it exceeds the bound.
        force_margin: the fraction of ``max_force`` a primitive may use, in ``(0, 1]``
            (default :data:`DEFAULT_FORCE_MARGIN`, 0.9).
        mode: ``"fixed"`` (default): ``eps = epsilon`` and the nominal ``rho`` shrunk where the
            bound needs it; ``"fastest"`` (needs ``rho=None``): per primitive the largest speed
            step ``eps^2 rho`` towards the target that the bound and the accuracy budget
            ``epsilon <= eps <= eps_max``, ``|rho| <= rho_max`` allow.
        eps_max: the largest ``eps`` of ``mode="fastest"`` (default
            :data:`~releq_gym.control.EPS_REGIME`, 0.3, the end of the regime of Proposition 10).

    Attributes:
        primitives: the :class:`~releq_gym.control.ChangeSpeedResult` of each finished primitive.
        sigma: the current reference speed ``sigma_k``; ``g0``: the reference configuration.
        peak_force: the largest ``|u_i|`` the agent has commanded this episode.
        episode_stats: compute cost of this episode, read by the evaluation loop as ``agent_*``
            metrics: ``n_primitives`` (started), ``build_seconds_mean`` / ``build_seconds_max``
            (wall seconds to build one primitive's controls, both halves, incl. sampling them).
        saturated_steps: how many commanded actions had a component beyond ``[-1, 1]`` (clipped).
        infeasible_primitives: how many primitives this episode had a half whose peak force
            exceeded ``force_margin * max_force`` although the bound was respected (no admissible
            ``(eps, rho)`` for the first half; the second half's correction, fixed by the
            measurement at its start). The first one of an episode also raises a
            :class:`~agents.force_bound.ForceBoundWarning`.

    Raises:
        ValueError: for bad parameters, or when ``2 pi / dt`` is not an integer (the primitive's
            halves must consist of whole steps).
    """

    def __init__(
        self,
        env: Any,
        epsilon: float = 0.1,
        rho: float | None = None,
        rho_max: float = DEFAULT_RHO_MAX,
        sampling: str = "midpoint",
        respect_bound: bool = True,
        force_margin: float = DEFAULT_FORCE_MARGIN,
        mode: str = "fixed",
        eps_max: float = EPS_REGIME,
    ) -> None:
        base, self.system = releq_attributes(env, "SpeedControlAgent")
        self.dt = float(base.dt)
        self.max_force = float(base.max_force)
        self.epsilon = in_range("epsilon", epsilon, 0.0, 1.0, low_open=True, high_open=True)
        self.rho = None if rho is None else finite("rho", rho)
        self.rho_max = positive("rho_max", rho_max)
        if sampling not in ("midpoint", "average"):
            raise ValueError(f"sampling must be 'midpoint' or 'average', got {sampling!r}")
        self.sampling = sampling
        if not isinstance(respect_bound, (bool, np.bool_)):
            raise ArgumentTypeError(f"respect_bound must be True or False, got {respect_bound!r}")
        self.respect_bound = bool(respect_bound)
        self.force_margin = check_force_margin(force_margin)
        self.mode = check_mode(mode)
        self.eps_max = in_range(
            "eps_max", eps_max, self.epsilon, 1.0, high_open=True, why="epsilon <= eps_max < 1"
        )
        if self.mode == "fastest" and self.rho is not None:
            raise ValueError(f"rho must be None with mode='fastest' (it chooses rho), got {rho!r}")
        if self.mode == "fastest" and not self.respect_bound:
            raise ValueError(
                "mode='fastest' needs respect_bound=True (it searches under the bound)"
            )
        #: the admissible peak force of a primitive
        self.force_limit = self.force_margin * self.max_force
        ratio = 2.0 * math.pi / self.dt
        steps = int(round(ratio))
        if steps < 1 or abs(ratio - steps) > 1e-9 * ratio:
            raise ValueError(f"2 pi / dt must be an integer number of steps, got {ratio}")
        self.steps_per_half = steps
        k = np.arange(steps)
        if sampling == "midpoint":
            self._tau = (k + 0.5) * self.dt
        else:
            self._tau = ((k[:, None] + 0.5 * (1.0 + _GAUSS_NODES[None, :])) * self.dt).reshape(-1)
        # the instants the agent applies, with their trigonometric tables and exponentials cached
        self._grid = SampleGrid(self._tau)
        self._generator: Any = None
        self._actions: list[np.ndarray] = []
        self._t_tol = 0.25 * self.dt
        self._index = steps
        self._step = 0
        self._t0 = 0.0
        self.primitives: list[ChangeSpeedResult] = []
        self.sigma = 0.0
        self.g0 = np.eye(self.system.group.matrix_dim)
        self.target_speed = 0.0
        self.peak_force = 0.0
        self.saturated_steps = 0
        self.infeasible_primitives = 0
        self._infeasible_now = False
        self._warned = False
        self._build_seconds: list[float] = []

    @property
    def episode_stats(self) -> dict[str, float]:
        """Primitives started this episode, the wall time to build each one's controls, and the
        force-bound counters (``saturated_steps``, ``infeasible_primitives``)."""
        times = self._build_seconds
        return {
            "n_primitives": float(len(times)),
            "build_seconds_mean": float(np.mean(times)) if times else math.nan,
            "build_seconds_max": float(np.max(times)) if times else math.nan,
            "saturated_steps": float(self.saturated_steps),
            "infeasible_primitives": float(self.infeasible_primitives),
        }

    # ------------------------------------------------------------------ agent interface
    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode from the measured state in ``info``."""
        g, xi = np.asarray(info["g"], dtype=float), np.asarray(info["xi"], dtype=float)
        self.g0 = np.array(info["g_ref"], dtype=float)
        self.sigma = self.system.speed(xi)
        self.target_speed = float(info["target_speed"])
        self.primitives = []
        self.peak_force = 0.0
        self.saturated_steps = 0
        self.infeasible_primitives = 0
        self._build_seconds = []
        self._step = 0
        self._t0 = float(info["t"])
        self._start_primitive(g, xi)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action for the step that starts at the state in ``info`` (float32, in ``[-1, 1]``)."""
        index = self._index
        if index == self.steps_per_half:
            # a segment boundary: check the clock, measure, plan the next segment
            if self._generator is None:
                raise RuntimeError("call reset(obs, info) before act()")
            expected = self._t0 + self._step * self.dt
            if abs(float(info["t"]) - expected) > self._t_tol:
                raise RuntimeError(
                    f"act() must be called once per environment step after reset(): info['t'] = "
                    f"{info['t']}, expected {expected}"
                )
            self._measure(np.asarray(info["g"], dtype=float), np.asarray(info["xi"], dtype=float))
            index = 0
        self._index = index + 1
        self._step += 1
        return self._actions[index]

    # ------------------------------------------------------------------ the state machine
    def choose_rho(self) -> float:
        """``rho`` for the primitive about to start (fixed, or steering to the target)."""
        if self.rho is not None:
            return self.rho
        gap = self.target_speed - self.sigma
        if abs(gap) <= 1e-12:
            return 0.0
        return float(np.clip(gap / self.epsilon**2, -self.rho_max, self.rho_max))

    def _start_primitive(self, g: np.ndarray, xi: np.ndarray) -> None:
        start = time.perf_counter()
        self._infeasible_now = False
        if not self.respect_bound:
            self._generator = change_speed_steps(
                self.system, self.epsilon, self.sigma, self.choose_rho(), self.g0, g, xi
            )
            self._apply(self._sample(next(self._generator)))
        else:
            self._start_bounded(g, xi)
        self._build_seconds.append(time.perf_counter() - start)

    def _start_bounded(self, g: np.ndarray, xi: np.ndarray) -> None:
        """Build the primitive whose (eps, rho) :func:`~agents.force_bound.choose_primitive` picks
        (RegimeWarnings come from the first, nominal, build only)."""
        builds = 0

        def build(eps: float, rho: float) -> tuple[float, tuple[Any, np.ndarray, float]]:
            nonlocal builds
            builds += 1
            if builds == 1:
                generator = change_speed_steps(self.system, eps, self.sigma, rho, self.g0, g, xi)
                u = self._sample(next(generator))
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RegimeWarning)
                    generator = change_speed_steps(
                        self.system, eps, self.sigma, rho, self.g0, g, xi
                    )
                    u = self._sample(next(generator))
            peak = float(np.abs(u).max())
            return peak, (generator, u, peak)

        choice = choose_primitive(
            build,
            self.force_limit,
            mode=self.mode,
            epsilon=self.epsilon,
            rho_nominal=self.choose_rho() if self.mode == "fixed" else 0.0,
            gap=self.target_speed - self.sigma,
            eps_max=self.eps_max,
            rho_max=self.rho_max,
        )
        self._generator, u, peak = choice.payload
        if not choice.feasible:
            self._report_infeasible(
                f"the first half of primitive {len(self.primitives) + 1} needs a peak force "
                f"{choice.peak:.3g} for every (eps, rho) searched (down to rho = 0, eps = "
                f"{choice.eps:.3g}): the correction of the measured error alone exceeds"
            )
        self._apply(u, peak)

    def _report_infeasible(self, what: str) -> None:
        """Count the current primitive as infeasible (once); warn for the agent's first one."""
        if self._infeasible_now:
            return
        self._infeasible_now = True
        self.infeasible_primitives += 1
        if self._warned:
            return
        self._warned = True
        level, frame = 1, sys._getframe()
        while frame.f_back is not None and frame.f_code.co_filename == __file__:
            frame, level = frame.f_back, level + 1  # point at the caller of reset/act/predict
        warnings.warn(
            ForceBoundWarning(
                f"SpeedControlAgent: {what} force_margin * max_force = {self.force_limit:.3g}; "
                "its actions are clipped. This agent warns once: the infeasible primitives of "
                "each episode are counted in episode_stats['infeasible_primitives']."
            ),
            stacklevel=level,
        )

    def _measure(self, g: np.ndarray, xi: np.ndarray) -> None:
        try:
            start = time.perf_counter()
            u = self._sample(self._generator.send((g, xi)))
            peak = float(np.abs(u).max())
            if self.respect_bound and peak > self.force_limit:
                self._report_infeasible(
                    f"the second half of primitive {len(self.primitives) + 1} (the configuration "
                    f"correction measured at its start) needs a peak force {peak:.3g} >"
                )
            self._apply(u, peak)
            self._build_seconds[-1] += time.perf_counter() - start  # the second half's controls
        except StopIteration as stop:
            result: ChangeSpeedResult = stop.value
            self.primitives.append(result)
            self.sigma = result.sigma_next
            if self.rho is None and abs(self.sigma - self.target_speed) <= 1e-12:
                self.sigma = self.target_speed
            self.g0 = result.g0_next
            self._start_primitive(g, xi)

    def _sample(self, segment: Segment) -> np.ndarray:
        """The segment's control at the instants the agent applies, ``(steps_per_half, m)``."""
        u = segment.control.sample(self._grid)  # == segment.control(self._tau), bitwise
        if self.sampling == "average":
            u = 0.5 * np.einsum("snm,n->sm", u.reshape(self.steps_per_half, 4, -1), _GAUSS_WEIGHTS)
        return np.asarray(u)

    def _apply(self, u: np.ndarray, peak: float | None = None) -> None:
        """Make ``u`` (``(steps_per_half, m)``, peak ``max |u_i|`` if known) the actions of the
        next steps: ``u / max_force`` clipped to ``[-1, 1]``, as float32 rows."""
        if peak is None:
            peak = float(np.abs(u).max())
        self.peak_force = max(self.peak_force, peak)
        actions = u / self.max_force
        if peak > self.max_force:
            # some |u_i / max_force| may exceed 1 (where |u_i| <= max_force the quotient does not:
            # the division is correctly rounded), so only here is anything counted or clipped
            self.saturated_steps += int((np.abs(actions) > 1.0).any(axis=1).sum())
            actions = np.clip(actions, -1.0, 1.0)
        # one row view per step (returned by act; never reused)
        self._actions = list(actions.astype(np.float32))
        self._index = 0


class _AttributeView:
    """``system``, ``dt``, ``max_force`` read from a VecEnv's first sub-environment."""

    def __init__(self, venv: Any) -> None:
        for name in ("system", "dt", "max_force", "spec"):
            try:
                value = venv.get_attr(name, [0])[0]
            except AttributeError:
                value = None
            setattr(self, name, value)

    @property
    def unwrapped(self) -> _AttributeView:
        return self


class SpeedControlPolicy:
    """SB3-style adapter: ``predict(obs, state=None, episode_start=None, deterministic=True)``.

    Bound to one environment: a Gymnasium env (single observations) or an SB3 ``VecEnv`` (batched
    observations, as ``evaluate_policy`` passes). The full state comes from the environments'
    public accessor ``controller_state()`` (the ``info`` dict of the latest reset/step, see
    ``docs/design.md``), via ``env.unwrapped`` or ``VecEnv.env_method``. One
    :class:`SpeedControlAgent` per sub-environment; an episode (re)starts where ``episode_start``
    is true or ``info["t"] == 0``.

    Args:
        env: the environment or VecEnv the policy acts in.
        **kwargs: passed to :class:`SpeedControlAgent` (``epsilon``, ``rho``, ...).
    """

    def __init__(self, env: Any, **kwargs: Any) -> None:
        self.env = env
        self.is_vec = hasattr(env, "env_method") and hasattr(env, "num_envs")
        if self.is_vec:
            view = _AttributeView(env)
            self.agents = [SpeedControlAgent(view, **kwargs) for _ in range(env.num_envs)]
        else:
            self.agents = [SpeedControlAgent(env, **kwargs)]
        self._started = [False] * len(self.agents)

    def _states(self) -> list[dict[str, Any]]:
        if not self.is_vec:
            return [self.env.unwrapped.controller_state()]
        states = list(self.env.env_method("controller_state"))
        n = len(self.agents)
        if len(states) != n:
            raise RuntimeError(
                f"env_method('controller_state') returned {len(states)} states for {n} envs"
            )
        first = states[0]
        if isinstance(first.get("t"), np.ndarray) and np.ndim(first["t"]) == 1:
            # a batched dict repeated per index (a vector env without per_env_methods): split it
            return [{key: value[i] for key, value in first.items()} for i in range(n)]
        return states

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for the current observations (the policy is deterministic either way; the
        signature is SB3's ``PolicyPredictor``; ``state`` is returned unchanged)."""
        if isinstance(observation, dict):
            raise TypeError("observation: the releq environments observe arrays, got a dict")
        obs = np.asarray(observation)
        batched = self.is_vec or obs.ndim == 2
        obs = obs.reshape(len(self.agents), -1)
        actions = []
        for i, (agent, info) in enumerate(zip(self.agents, self._states())):
            start = (
                not self._started[i]
                or (episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[i]))
                or float(info["t"]) == 0.0
            )
            if start:
                agent.reset(obs[i], info)
                self._started[i] = True
            actions.append(agent.act(obs[i], info))
        out = np.stack(actions)
        return (out if batched else out[0]), state
