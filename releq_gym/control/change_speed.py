"""Proposition 10 (``change_speed`` motion primitive), driving a plant.

The paper prints the correction of the second half but not the input of the first; the
reconstruction used here follows from Proposition 2 (the derivation is in ``docs/design.md``):

0. Measure ``g(0)``, ``xi(0)``; ``xi_error = (xi(0) - sigma xi_re) / eps^2`` and
   ``nu_error = log(g0^{-1} g(0)) / eps^2``.
1. ``t in [0, 2 pi]``: apply ``u = eps u^1 + eps^2 u^2`` of ``speed_inversion(sigma, eta)`` with
   ``eta = rho xi_re - e^{2 pi sigma A_re} xi_error`` (Proposition 7). By Proposition 2,
   ``xi(2 pi) = (sigma + eps^2 rho) xi_re + O(eps^3)`` and by (8) the first-order drift vanishes.
2. Measure ``g(2 pi)``; ``-B mu = Ad_{exp(-2 pi sigma xi_re)} P_B(nu_error + eps^{-2}
   log(g(0)^{-1} g(2 pi) exp(-2 pi sigma xi_re)))``; on ``t in [2 pi, 4 pi]`` apply
   ``u = eps^2 u^2`` of ``configuration_inversion(sigma + eps^2 rho, mu)`` (Proposition 8) in the
   shifted time ``t - 2 pi``.
3. ``sigma* = sigma + eps^2 rho``, ``g0* = g0 exp((4 pi sigma + 2 pi eps^2 rho) xi_re +
   eps^2 P_xi(nu_error))``; measure ``g(4 pi)``, ``xi(4 pi)`` for ``nu_error*``, ``xi_error*``.

Plant abstraction. The primitive is written once, as a generator (:func:`change_speed_steps`)
that *yields* :class:`Segment` requests ("apply this control for this long") and receives the
measured ``(g, xi)`` at the end of each segment through ``send``. :func:`change_speed` drives it
with a plant callable ``plant(control, duration) -> (g, xi)`` (the continuous-time reference uses an
ODE plant, :class:`releq_gym.control.speed_control.OdePlant`); the scripted agent drives the same
generator one environment step at a time (``agents.speed_control``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np

from ..mechanics import MechanicalSystem
from ..validation import finite, finite_array
from .configuration_inversion import ConfigurationInversion, configuration_inversion
from .frequencies import DEFAULT_SPAN_TOL
from .regime import check_eps, check_start
from .signals import AnalyticSignal
from .speed_inversion import SpeedInversion, speed_inversion
from .system_data import system_data

Array = np.ndarray
State = tuple[Array, Array]
Plant = Callable[[AnalyticSignal, float], State]

ASSUMPTIONS = ("standing", "assumption_1", "assumption_2", "assumption_4", "assumption_5")
TWO_PI = 2.0 * math.pi
#: Largest distance from the group (``distance_from_group``) accepted for ``g`` and ``g0``.
GROUP_TOL = 1e-6


@dataclass(frozen=True)
class Segment:
    """A request of the primitive: apply ``control(tau)``, ``tau in [0, duration]`` (local time from
    the start of the segment), then send back the measured ``(g, xi)``.

    Attributes:
        control: the force coefficients ``u(tau)`` in ``R^m`` (an :class:`AnalyticSignal`).
        duration: ``2 pi``.
        label: ``"speed_inversion"`` (first half) or ``"configuration_inversion"`` (second half).
    """

    control: AnalyticSignal
    duration: float
    label: str


@dataclass(frozen=True)
class ChangeSpeedResult:
    """The outcome of one primitive, ``(sigma*, g0*, nu_error*, xi_error*) = change_speed(...)``.

    Attributes:
        eps, rho: the parameters.
        sigma: the reference speed at the start; sigma_next: ``sigma + eps^2 rho``.
        g0, g0_next: the reference configurations of Proposition 10 (``g0*``).
        g_start, xi_start, g_mid, xi_mid, g_end, xi_end: measured states at ``0, 2 pi, 4 pi``.
        xi_error, nu_error: at the start; xi_error_next, nu_error_next: at the end.
        eta: the target of the first half; mu: that of the second half.
        first: the :class:`SpeedInversion`; second: the :class:`ConfigurationInversion`.
    """

    eps: float
    rho: float
    sigma: float
    sigma_next: float
    g0: Array
    g0_next: Array
    g_start: Array
    xi_start: Array
    g_mid: Array
    xi_mid: Array
    g_end: Array
    xi_end: Array
    xi_error: Array
    nu_error: Array
    xi_error_next: Array
    nu_error_next: Array
    eta: Array
    mu: Array
    first: SpeedInversion
    second: ConfigurationInversion


def errors(
    system: MechanicalSystem, eps: float, sigma: float, g0: Array, g: Array, xi: Array
) -> tuple[Array, Array]:
    """``(xi_error, nu_error)`` of Proposition 10: ``xi = sigma xi_re + eps^2 xi_error``,
    ``g = g0 exp(eps^2 nu_error)``."""
    G = system.group
    xi_error = (np.asarray(xi, dtype=float) - sigma * system.xi_re) / eps**2
    nu_error = G.log(G.inverse(g0) @ np.asarray(g, dtype=float)) / eps**2
    return xi_error, nu_error


class _Memo:
    """The last ``log(g0^-1 g)`` and the last speed's exponentials of one system.

    A primitive ends at the state the next one starts from (a plant measures ``g(4 pi)`` once),
    and a held speed repeats ``sigma``: both are recomputed by the same operations otherwise, so
    a hit returns bitwise what the computation would. One entry each (replaced as a whole).
    """

    def __init__(self) -> None:
        self.offset: tuple[bytes, Array] | None = None
        self.speed: tuple[str, Array, Array, Array] | None = None


def _memo(system: MechanicalSystem) -> _Memo:
    return system.cached("control.change_speed_memo", _Memo)


def _offset_log(system: MechanicalSystem, g0: Array, g: Array) -> Array:
    """``log(g0^-1 g)`` (float arrays of the group's shape; read-only), remembered per system."""
    memo = _memo(system)
    key = g0.tobytes() + g.tobytes()
    last = memo.offset
    if last is not None and last[0] == key:
        return last[1]
    G = system.group
    value = G.log(G.inverse(g0) @ g)
    value.setflags(write=False)
    memo.offset = (key, value)
    return value


def _speed_exponentials(system: MechanicalSystem, sigma: float) -> tuple[Array, Array, Array]:
    """``(e^{2 pi sigma A_re}, exp(-2 pi sigma xi_re), e^{-2 pi sigma M})`` (read-only),
    remembered per system for the last ``sigma``."""
    memo = _memo(system)
    key = sigma.hex()  # exact (tells -0.0 from 0.0)
    last = memo.speed
    if last is not None and last[0] == key:
        return last[1], last[2], last[3]
    data = system_data(system)
    values = (
        data.exp_A.single(TWO_PI * sigma),
        system.group.exp(-TWO_PI * sigma * system.xi_re),
        data.exp_M_form.single(-TWO_PI * sigma),
    )
    for value in values:
        value.setflags(write=False)
    memo.speed = (key, *values)
    return values


def _check(
    system: MechanicalSystem, eps: float, sigma: float, rho: float, g0: Array, g: Array, xi: Array
) -> tuple[Array, Array, Array, Array]:
    """Validate the arguments (errors name them) and warn outside the regime (:mod:`.regime`);
    returns ``(g0, g, xi, log(g0^-1 g))`` as arrays."""
    system_data(system).require(system, ASSUMPTIONS)  # eps, sigma, rho: finite (the caller)
    check_eps(eps)
    G = system.group
    g0 = G.check_element("g0", g0, GROUP_TOL)
    g = G.check_element("g", g, GROUP_TOL)
    xi = finite_array("xi", xi, (system.n,))
    offset_log = _offset_log(system, g0, g)
    check_start(system, eps, sigma, g0, g, xi, offset_log)
    return g0, g, xi, offset_log


def change_speed_steps(
    system: MechanicalSystem,
    eps: float,
    sigma: float,
    rho: float,
    g0: Array,
    g: Array,
    xi: Array,
    span_tol: float = DEFAULT_SPAN_TOL,
) -> Generator[Segment, State, ChangeSpeedResult]:
    """Proposition 10 as a generator: yields two :class:`Segment` requests, returns the result.

    Usage: ``seg = next(gen)``; apply ``seg.control`` for ``seg.duration``; ``seg = gen.send((g, xi))``
    with the measured state; the second ``send`` raises ``StopIteration`` whose ``value`` is the
    :class:`ChangeSpeedResult`.

    Args:
        system: satisfies the standing assumption and Assumptions 1, 2, 4, 5.
        eps: ``0 < eps << 1``.
        sigma: the reference speed ``sigma``.
        rho: the speed change per primitive is ``eps^2 rho``.
        g0: the reference configuration of Proposition 10.
        g, xi: the measured state at the start of the primitive.
        span_tol: span tolerance of Definition 4 (Remark 6).

    Raises:
        ValueError: naming a failing assumption or a bad argument (non-finite numbers, ``eps``
            outside ``(0, 1)``, ``g`` or ``g0`` off the group by more than ``GROUP_TOL``).

    Warns:
        RegimeWarning: ``eps > 0.3`` or a start far from the relative equilibrium
            (:mod:`releq_gym.control.regime`).
    """
    eps, sigma, rho = (finite(k, v) for k, v in (("eps", eps), ("sigma", sigma), ("rho", rho)))
    g0, g_start, xi_start, offset_log = _check(system, eps, sigma, rho, g0, g, xi)
    G = system.group
    data = system_data(system)
    xi_re = system.xi_re
    # errors(system, eps, sigma, g0, g_start, xi_start), with the log _check computed
    xi_error = (xi_start - sigma * xi_re) / eps**2
    nu_error = offset_log / eps**2

    exp_A, exp_back, exp_M = _speed_exponentials(system, sigma)

    # first half: speed_inversion(sigma, eta), eta = rho xi_re - e^{2 pi sigma A_re} xi_error
    eta = rho * xi_re - exp_A @ xi_error
    first = speed_inversion(system, sigma, eta, span_tol)
    g_mid, xi_mid = yield Segment(first.control(eps), TWO_PI, "speed_inversion")
    g_mid = np.array(g_mid, dtype=float)
    xi_mid = np.array(xi_mid, dtype=float)

    # second half: -B mu = Ad_{exp(-2 pi sigma xi_re)} P_B(nu_error + eps^-2 log(g(0)^-1 g(2pi) exp(-2 pi sigma xi_re)))
    drift = G.log(G.inverse(g_start) @ g_mid @ exp_back)
    # P_B in the basis {b_i, xi_re} (Remark 9): v = B c + d xi_re -> P_B v = B c; Ad_{exp(-2 pi sigma
    # xi_re)} maps span{b_i} to itself (Assumption 4) with matrix e^{-2 pi sigma M}
    c = (data.basis_inverse @ (nu_error + drift / eps**2))[:-1]
    mu = -(exp_M @ c)
    sigma_next = sigma + eps**2 * rho
    second = configuration_inversion(system, sigma_next, mu)
    g_end, xi_end = yield Segment(second.control(eps), TWO_PI, "configuration_inversion")
    g_end = np.array(g_end, dtype=float)
    xi_end = np.array(xi_end, dtype=float)

    d = float(data.basis_inverse[-1] @ nu_error)  # P_xi(nu_error) = d xi_re
    g0_next = G.mul_exp(g0, (2.0 * TWO_PI * sigma + TWO_PI * eps**2 * rho + eps**2 * d) * xi_re)
    # errors(system, eps, sigma_next, g0_next, g_end, xi_end), the log remembered for the next start
    xi_error_next = (xi_end - sigma_next * xi_re) / eps**2
    nu_error_next = _offset_log(system, g0_next, g_end) / eps**2
    return ChangeSpeedResult(
        eps=eps,
        rho=rho,
        sigma=sigma,
        sigma_next=sigma_next,
        g0=g0,
        g0_next=g0_next,
        g_start=g_start,
        xi_start=xi_start,
        g_mid=g_mid,
        xi_mid=xi_mid,
        g_end=g_end,
        xi_end=xi_end,
        xi_error=xi_error,
        nu_error=nu_error,
        xi_error_next=xi_error_next,
        nu_error_next=nu_error_next,
        eta=eta,
        mu=mu,
        first=first,
        second=second,
    )


def run(generator: Generator[Segment, State, ChangeSpeedResult], plant: Plant) -> ChangeSpeedResult:
    """Drive a primitive generator with ``plant(control, duration) -> (g, xi)`` until it returns."""
    segment = next(generator)
    while True:
        state = plant(segment.control, segment.duration)
        try:
            segment = generator.send(state)
        except StopIteration as stop:
            return stop.value


def change_speed(
    system: MechanicalSystem,
    eps: float,
    sigma: float,
    rho: float,
    g0: Array,
    g: Array,
    xi: Array,
    plant: Plant,
    span_tol: float = DEFAULT_SPAN_TOL,
) -> ChangeSpeedResult:
    """Proposition 10: ``(sigma + eps^2 rho, g0*, nu_error*, xi_error*) = change_speed(eps, sigma, rho, g0, nu_error, xi_error)``.

    ``nu_error`` and ``xi_error`` are read from the measured start state ``(g, xi)``; the plant is
    asked to apply the first half's control for ``2 pi`` (returning ``g(2 pi)``, ``xi(2 pi)``) and then
    the second half's (returning ``g(4 pi)``, ``xi(4 pi)``).

    Args:
        system, eps, sigma, rho, g0, g, xi, span_tol: as in :func:`change_speed_steps`.
        plant: ``plant(control, duration) -> (g, xi)``; applies ``control(tau)`` for ``tau`` in
            ``[0, duration]`` from the plant's current state and returns the state at the end.

    Returns:
        The :class:`ChangeSpeedResult`.
    """
    return run(change_speed_steps(system, eps, sigma, rho, g0, g, xi, span_tol), plant)
