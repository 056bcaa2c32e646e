"""Proposition 11 (``speed_control``) and the continuous-time reference simulation.

``speed_control`` chains ``N`` primitives of Proposition 10:
``(sigma_{k+1}, g0_{k+1}, nu_error_{k+1}, xi_error_{k+1}) = change_speed(eps, sigma_k, rho, g0_k, ...)``
so that after ``N`` primitives (time ``4 pi N``) the speed is ``sigma + eps^2 N rho`` with errors
``xi_error* = O(eps)`` and ``P_B(nu_error*) = O(eps)``.

The reference plant (:class:`OdePlant`) integrates (1) and (3) with the continuous control, using
``scipy.integrate.solve_ivp`` (DOP853, ``rtol = 1e-12``, ``atol = 1e-13`` by default); the
configuration is integrated as a matrix and re-projected onto the group at segment boundaries
(the projection moves it by the solver's tolerance only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..mechanics import MechanicalSystem
from ..mechanics.pose import pose_error, relative_pose
from ..validation import finite, finite_array, in_range, integer, positive_int
from .change_speed import ASSUMPTIONS, GROUP_TOL, ChangeSpeedResult, change_speed
from .frequencies import DEFAULT_SPAN_TOL
from .signals import AnalyticSignal

Array = np.ndarray


@dataclass
class Trajectory:
    """A dense record of the simulation: ``t (T,)``, ``g (T, k, k)``, ``xi (T, n)``, ``u (T, m)``."""

    t: Array
    g: Array
    xi: Array
    u: Array


class OdePlant:
    """A continuous-time plant for :func:`~releq_gym.control.change_speed.change_speed`.

    ``plant(control, duration)`` integrates ``g_dot = g xi``, ``xi_dot = -1/2 <xi:xi> + B u(tau)``
    from the current state for ``tau in [0, duration]`` and returns ``(g, xi)`` at the end.

    Args:
        system: the mechanical system.
        g, xi: the initial state.
        rtol, atol: tolerances of ``solve_ivp``.
        method: the ``solve_ivp`` method.
        samples_per_period: dense samples recorded per ``2 pi`` (``0``: record only boundaries).
    """

    def __init__(
        self,
        system: MechanicalSystem,
        g: Array,
        xi: Array,
        rtol: float = 1e-12,
        atol: float = 1e-13,
        method: str = "DOP853",
        samples_per_period: int = 64,
    ) -> None:
        self.system = system
        self.g = np.array(g, dtype=float)
        self.xi = np.array(xi, dtype=float)
        self.t = 0.0
        self.rtol, self.atol, self.method = rtol, atol, method
        self.samples_per_period = int(samples_per_period)
        k = system.group.matrix_dim
        self._k = k
        self._records: list[tuple[Array, Array, Array, Array]] = []
        self._record(np.array([0.0]), self.g[None], self.xi[None], np.zeros((1, system.m)))

    def _record(self, t: Array, g: Array, xi: Array, u: Array) -> None:
        self._records.append((t, g, xi, u))

    def state(self) -> tuple[Array, Array]:
        return self.g.copy(), self.xi.copy()

    def __call__(self, control: AnalyticSignal, duration: float) -> tuple[Array, Array]:
        system, k = self.system, self._k
        hat = system.group.hat
        B = system.B
        velocity_rhs = system.velocity_rhs

        def rhs(tau: float, y: Array) -> Array:
            g = y[: k * k].reshape(k, k)
            xi = y[k * k :]
            u = control(tau)
            return np.concatenate([(g @ hat(xi)).reshape(-1), velocity_rhs(xi) + B @ u])

        y0 = np.concatenate([self.g.reshape(-1), self.xi])
        count = int(round(self.samples_per_period * duration / (2.0 * math.pi)))
        t_eval = np.linspace(0.0, duration, count + 1)[1:] if count > 0 else None
        sol = solve_ivp(
            rhs,
            (0.0, duration),
            y0,
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            t_eval=t_eval,
        )
        if not sol.success:
            raise RuntimeError(f"OdePlant: solve_ivp failed: {sol.message}")
        if t_eval is not None:
            gs = sol.y[: k * k].T.reshape(-1, k, k)
            xis = sol.y[k * k :].T
            self._record(self.t + sol.t, gs, xis, control(sol.t))
            y_end = sol.y[:, -1]
        else:
            y_end = sol.y[:, -1]
        self.g = system.group.project(y_end[: k * k].reshape(k, k))
        self.xi = y_end[k * k :].copy()
        self.t += duration
        if t_eval is None:
            self._record(np.array([self.t]), self.g[None], self.xi[None], control(duration)[None])
        return self.g.copy(), self.xi.copy()

    def trajectory(self) -> Trajectory:
        """Everything recorded so far, concatenated."""
        t, g, xi, u = (np.concatenate([r[i] for r in self._records]) for i in range(4))
        return Trajectory(t=t, g=g, xi=xi, u=u)


@dataclass
class SpeedControlResult:
    """The output of :func:`speed_control`.

    Attributes:
        system, eps, rho: the inputs (``rho`` as an ``(N,)`` array, one per primitive).
        sigma: ``(N+1,)`` reference speeds ``sigma_k`` at the primitive boundaries.
        t: ``(N+1,)`` boundary times ``4 pi k``.
        xi: ``(N+1, n)`` simulated velocities there; g: ``(N+1, k, k)`` configurations there.
        g_ref: ``(N+1, k, k)`` the reference configurations ``g0_k``.
        primitives: the :class:`ChangeSpeedResult` of each primitive.
        trajectory: the dense :class:`Trajectory`.
    """

    system: MechanicalSystem
    eps: float
    rho: Array
    sigma: Array
    t: Array
    xi: Array
    g: Array
    g_ref: Array
    primitives: list[ChangeSpeedResult] = field(repr=False)
    trajectory: Trajectory = field(repr=False)

    def velocity_error(self) -> Array:
        """``|xi_k - sigma_k xi_re|`` (Euclidean, paper coordinates), shape ``(N+1,)``."""
        return np.linalg.norm(self.xi - self.sigma[:, None] * self.system.xi_re, axis=1)

    def pose_error(self) -> Array:
        """Proposition 10's configuration error ``|P_B log(g0_k^{-1} g_k)|`` (Euclidean), ``(N+1,)``.

        This is the quantity the proposition bounds (``P_B(nu_error*) = O(eps)``, so the error is
        ``O(eps^3)``), written in the basis ``{b_i, xi_re}``; the environments observe
        :meth:`transverse_pose_error` instead, which is defined without ``log`` and the basis.
        """
        G = self.system.group
        return np.array(
            [
                np.linalg.norm(self.system.P_B(G.log(G.inverse(r) @ g)))
                for r, g in zip(self.g_ref, self.g)
            ]
        )

    def transverse_pose_error(self) -> Array:
        """The environments' pose error (:func:`releq_gym.mechanics.pose.pose_error`, the class of
        ``g0_k^{-1} g_k`` modulo ``exp(s xi_re)``) at the boundaries, shape ``(N+1, n-1)``.

        Raises:
            NotImplementedError: for a group or ``xi_re`` that :mod:`releq_gym.mechanics.pose`
                does not cover.
        """
        G, xi_re = self.system.group, self.system.xi_re
        return np.array(
            [pose_error(G, xi_re, relative_pose(G, r, g)) for r, g in zip(self.g_ref, self.g)]
        )

    def speed(self) -> Array:
        """Measured speed along ``xi_re`` (coefficient in the basis ``{b_i, xi_re}``), ``(N+1,)``."""
        return np.array([self.system.speed(x) for x in self.xi])

    def peak_force(self) -> float:
        """``max |u_i|`` over the dense trajectory."""
        return float(np.abs(self.trajectory.u).max())


def speed_control(
    system: MechanicalSystem,
    epsilon: float,
    rho: float | Array,
    n_primitives: int,
    sigma: float,
    g: Array,
    xi: Array,
    g0: Array | None = None,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-13,
    samples_per_period: int = 64,
    span_tol: float = DEFAULT_SPAN_TOL,
) -> SpeedControlResult:
    """Proposition 11, simulated in continuous time with a tight adaptive ODE solver.

    Args:
        system: satisfies the standing assumption and Assumptions 1, 2, 4, 5.
        epsilon: ``0 < eps << 1``: ``ValueError`` outside ``(0, 1)``, a
            :class:`~releq_gym.control.regime.RegimeWarning` above ``0.3``.
        rho: speed change per primitive ``eps^2 rho``; a number, or one value per primitive.
        n_primitives: ``N >= 1``.
        sigma: the initial reference speed ``sigma_1``.
        g, xi: the initial state ``g(0)``, ``xi(0)``; ``g`` must be a group element (distance from
            the group at most ``1e-6``; ``system.group.project`` gives the nearest one). A
            :class:`~releq_gym.control.regime.RegimeWarning` names ``xi`` (or ``g``) when the start
            is far from the relative equilibrium (``|xi - sigma xi_re| > eps`` in the
            kinetic-energy norm, in units of ``|xi_re|``).
        g0: the reference configuration of Proposition 10 (default ``g``).
        rtol, atol: ODE tolerances; samples_per_period: density of the recorded trajectory.
        span_tol: span tolerance of Definition 4.

    Returns:
        A :class:`SpeedControlResult`.

    Raises:
        ValueError: naming a failing assumption or the bad argument (non-finite numbers, ``g`` off
            the group, ``n_primitives < 1``, ``epsilon`` outside ``(0, 1)``).
        TypeError: (as :class:`~releq_gym.validation.ArgumentTypeError`, also a ``ValueError``)
            for an argument of the wrong kind.
    """
    system.require(*ASSUMPTIONS)
    epsilon = finite("epsilon", epsilon)
    if not 0.0 < epsilon < 1.0:
        raise ValueError(
            f"epsilon must lie in (0, 1): Proposition 11 needs 0 < eps << 1, got {epsilon}"
        )
    N = positive_int("n_primitives", n_primitives)
    sigma = finite("sigma", sigma)
    if np.ndim(rho) == 0:
        rhos = np.full(N, finite("rho", rho))
    else:
        rhos = finite_array("rho", rho, (N,))
    G = system.group
    g = G.check_element("g", g, GROUP_TOL)
    xi = finite_array("xi", xi, (system.n,))
    g0 = g.copy() if g0 is None else G.check_element("g0", g0, GROUP_TOL)
    rtol = in_range("rtol", rtol, 0.0, 1e-3, low_open=True, why="a solve_ivp tolerance")
    atol = in_range("atol", atol, 0.0, 1e-3, low_open=True, why="a solve_ivp tolerance")
    samples_per_period = integer("samples_per_period", samples_per_period, 0, 100_000)
    plant = OdePlant(system, g, xi, rtol=rtol, atol=atol, samples_per_period=samples_per_period)
    sigmas, gs, xis, refs, primitives = [float(sigma)], [g], [xi], [g0], []
    state = (g, xi)
    for k in range(N):
        result = change_speed(
            system, epsilon, sigmas[-1], rhos[k], refs[-1], state[0], state[1], plant, span_tol
        )
        primitives.append(result)
        state = (result.g_end, result.xi_end)
        sigmas.append(result.sigma_next)
        gs.append(result.g_end)
        xis.append(result.xi_end)
        refs.append(result.g0_next)
    return SpeedControlResult(
        system=system,
        eps=float(epsilon),
        rho=rhos,
        sigma=np.array(sigmas),
        t=4.0 * math.pi * np.arange(N + 1),
        xi=np.array(xis),
        g=np.array(gs),
        g_ref=np.array(refs),
        primitives=primitives,
        trajectory=plant.trajectory(),
    )
