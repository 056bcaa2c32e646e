"""Choosing a primitive's ``(eps, rho)`` so that its peak force stays under the actuators' bound.

The scripted agent (:class:`agents.speed_control.SpeedControlAgent`) builds each primitive's
first-half control before applying it, so it knows that control's peak ``max_i |u_i|`` at the
instants it will apply (the step midpoints, or the step averages). :func:`choose_primitive`
searches the primitive's parameters for a peak at most ``limit`` (the agent passes
``force_margin * max_force``) through a callable ``build(eps, rho) -> (peak, payload)``, so the
search does not depend on how the control is built.

The parameters are searched along a one-parameter family ``s in [0, 1] -> (eps(s), rho(s))`` from
"no speed change" (``s = 0``, ``rho = 0``) to the nominal choice (``s = 1``):

* ``mode="fixed"``: ``eps(s) = epsilon``, ``rho(s) = s rho_nominal`` (the speed step
  ``eps^2 rho`` shrinks with ``rho``);
* ``mode="fastest"``: the speed step ``delta(s) = s delta_nominal`` with ``delta_nominal`` the
  remaining gap to the target, clipped to the accuracy budget ``eps_max^2 rho_max``;
  ``eps(s) = clip(sqrt(|delta| / rho_max), epsilon, eps_max)`` (the smallest ``eps`` in
  ``[epsilon, eps_max]`` for which ``|rho| <= rho_max``) and ``rho(s) = delta / eps(s)^2``.

Search: the nominal choice is built first and kept when it is admissible (so where the bound is
not active the agent applies exactly the primitive it would apply without this search; one
build). Otherwise ``s = 0`` is built; if it is admissible, :data:`BISECTION_STEPS` bisection
steps on ``s`` keep the largest admissible ``s`` found (the peak grows with the speed step:
measured on the planar body, about ``3.7 sqrt(eps^2 rho)`` at ``sigma = 0.2`` from the relative
equilibrium, whatever ``eps``). If even ``s = 0`` exceeds ``limit`` (the correction of the
measured error alone needs more force), ``rho = 0`` is tried with ``eps`` shrunk by the factors
:data:`EPS_SHRINK`; if none of these is admissible the choice is reported infeasible and the one
with the smallest peak is returned (the caller warns and counts; the environment clips).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from releq_gym.validation import ArgumentTypeError, finite, in_range

__all__ = [
    "BISECTION_STEPS",
    "DEFAULT_FORCE_MARGIN",
    "EPS_SHRINK",
    "MODES",
    "Choice",
    "ForceBoundWarning",
    "check_force_margin",
    "check_mode",
    "choose_primitive",
]

#: Fraction of ``max_force`` a primitive's peak may use (default of ``force_margin``).
DEFAULT_FORCE_MARGIN: float = 0.9
#: Bisection steps on the scale ``s`` when the nominal choice exceeds the bound.
BISECTION_STEPS: int = 12
#: Factors applied to ``eps`` (with ``rho = 0``) when ``s = 0`` exceeds the bound.
EPS_SHRINK: tuple[float, ...] = (0.5, 0.25)
#: The search modes.
MODES: tuple[str, ...] = ("fixed", "fastest")

T = TypeVar("T")


class ForceBoundWarning(UserWarning):
    """No admissible ``(eps, rho)``: a primitive's peak force exceeds ``force_margin * max_force``
    for every choice searched (the environment clips the actions)."""


@dataclass(frozen=True)
class Choice(Generic[T]):
    """The outcome of :func:`choose_primitive`.

    Attributes:
        eps, rho: the chosen parameters.
        peak: the peak force of the chosen primitive's first half.
        feasible: ``peak <= limit``.
        payload: what ``build`` returned with ``peak`` for the chosen parameters.
        builds: how many candidates were built.
    """

    eps: float
    rho: float
    peak: float
    feasible: bool
    payload: T
    builds: int


def check_force_margin(value: object) -> float:
    """``force_margin`` in ``(0, 1]``; ``ValueError`` naming it otherwise."""
    return in_range(
        "force_margin",
        value,
        0.0,
        1.0,
        low_open=True,
        why="the fraction of max_force a primitive's peak may use",
    )


def check_mode(value: object) -> str:
    """``mode`` in :data:`MODES`; ``ValueError`` naming it otherwise."""
    message = f"mode must be one of {', '.join(map(repr, MODES))}, got {value!r}"
    if not isinstance(value, str):
        raise ArgumentTypeError(message)
    if value not in MODES:
        raise ValueError(message)
    return value


def _family(
    mode: str, epsilon: float, rho_nominal: float, gap: float, eps_max: float, rho_max: float
) -> Callable[[float], tuple[float, float]]:
    if mode == "fixed":
        return lambda s: (epsilon, s * rho_nominal)
    budget = eps_max**2 * rho_max
    delta_nominal = max(-budget, min(budget, gap))

    def params(s: float) -> tuple[float, float]:
        delta = s * delta_nominal
        eps = min(eps_max, max(epsilon, math.sqrt(abs(delta) / rho_max)))
        return eps, delta / eps**2

    return params


def choose_primitive(
    build: Callable[[float, float], tuple[float, T]],
    limit: float,
    *,
    mode: str = "fixed",
    epsilon: float,
    rho_nominal: float = 0.0,
    gap: float = 0.0,
    eps_max: float = 0.3,
    rho_max: float = 2.0,
) -> Choice[T]:
    """The primitive's ``(eps, rho)`` under the force bound (see the module docstring).

    Args:
        build: ``build(eps, rho) -> (peak, payload)``, the first half's peak force and whatever
            the caller needs to apply the primitive.
        limit: the admissible peak (``> 0``).
        mode: ``"fixed"`` or ``"fastest"``.
        epsilon: the nominal ``eps`` (``mode="fixed"``) or the smallest (``"fastest"``).
        rho_nominal: the nominal ``rho`` (``mode="fixed"``).
        gap: ``target - sigma`` (``mode="fastest"``).
        eps_max, rho_max: the accuracy budget of ``mode="fastest"``.

    Returns:
        The :class:`Choice`.
    """
    limit = finite("limit", limit)
    params = _family(check_mode(mode), epsilon, rho_nominal, gap, eps_max, rho_max)
    builds = 0

    def make(eps: float, rho: float) -> Choice[T]:
        nonlocal builds
        builds += 1
        peak, payload = build(eps, rho)
        return Choice(eps, rho, float(peak), bool(peak <= limit), payload, builds)

    nominal = make(*params(1.0))
    if nominal.feasible:
        return _with_builds(nominal, builds)
    if params(0.0) == params(1.0):
        zero = nominal
    else:
        zero = make(*params(0.0))
    if zero.feasible:
        best, low, high = zero, 0.0, 1.0
        for _ in range(BISECTION_STEPS):
            middle = 0.5 * (low + high)
            candidate = make(*params(middle))
            if candidate.feasible:
                best, low = candidate, middle
            else:
                high = middle
        return _with_builds(best, builds)
    smallest = min((zero, nominal), key=lambda c: c.peak)
    for factor in EPS_SHRINK:
        candidate = make(zero.eps * factor, 0.0)
        if candidate.feasible:
            return _with_builds(candidate, builds)
        if candidate.peak < smallest.peak:
            smallest = candidate
    return _with_builds(smallest, builds)


def _with_builds(choice: Choice[T], builds: int) -> Choice[T]:
    return Choice(choice.eps, choice.rho, choice.peak, choice.feasible, choice.payload, builds)
