"""The regime of Propositions 10 and 11, checked on the inputs of the control library.

Propositions 10 and 11 are asymptotic statements for ``0 < eps << 1`` about a state near the
relative equilibrium: ``xi(0) = sigma xi_re + eps^2 xi_error`` and
``g(0) = g0 exp(eps^2 nu_error)`` with ``xi_error, nu_error = O(1)``; the error after a
primitive is then ``O(eps^3)`` against a speed change ``eps^2 rho``.

* ``eps`` outside ``(0, 1)`` is an error (``ValueError``).
* ``eps > EPS_REGIME`` (0.3) gives a :class:`RegimeWarning`. Measured with one primitive from the
  relative equilibrium at ``sigma = 0.3``, ``rho = 1``, the velocity error relative to the speed
  change ``eps^2`` is 1% (planar body) and 2% (satellite) at ``eps = 0.1``, 1% and 9% at 0.3, 2% and
  22% at 0.5, 4% and 76% at 0.9: beyond 0.3 the primitive no longer does what it promises.
* A start far from the relative equilibrium gives a :class:`RegimeWarning`: when
  ``|xi - sigma xi_re|_I / |xi_re|_I > eps`` (so ``|xi_error| > 1/eps``, not ``O(1)``) or
  ``|log(g0^-1 g)|_I / |xi_re|_I > eps`` (norms in the kinetic-energy metric, so the test does not
  depend on the body frame).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..mechanics import MechanicalSystem

Array = np.ndarray

#: Largest ``eps`` without a :class:`RegimeWarning`.
EPS_REGIME = 0.3


class RegimeWarning(UserWarning):
    """An input outside the regime in which Propositions 10 and 11 guarantee an ``O(eps^3)`` error."""


def check_eps(eps: float) -> None:
    """``ValueError`` unless ``0 < eps < 1``; :class:`RegimeWarning` when ``eps > EPS_REGIME``."""
    if not 0.0 < eps < 1.0:
        raise ValueError(
            f"eps must lie in (0, 1): Proposition 10 needs 0 < eps << 1, got eps = {eps}"
        )
    if eps > EPS_REGIME:
        warnings.warn(
            RegimeWarning(
                f"eps = {eps} is outside the regime 0 < eps <= {EPS_REGIME} of Propositions 10 "
                "and 11 (0 < eps << 1): the error after a primitive is O(eps^3) only "
                "asymptotically and is no longer small against the speed change eps^2 rho"
            ),
            stacklevel=3,
        )


def check_start(
    system: MechanicalSystem,
    eps: float,
    sigma: float,
    g0: Array,
    g: Array,
    xi: Array,
    offset_log: Array | None = None,
) -> None:
    """:class:`RegimeWarning` naming ``xi`` or ``g`` when the start is far from the relative
    equilibrium ``g0 exp(t sigma xi_re)`` (see the module docstring). ``offset_log``:
    ``log(g0^-1 g)`` when the caller has computed it (else computed here)."""
    G, scale = system.group, system.scale
    unit = system.cached("control.xi_re_norm", lambda: scale.norm(system.xi_re))
    deviation = scale.norm(np.asarray(xi, dtype=float) - sigma * system.xi_re) / unit
    if deviation > eps:
        warnings.warn(
            RegimeWarning(
                f"xi is far from sigma * xi_re: |xi - sigma xi_re| = {deviation:.3g} (kinetic-energy "
                f"norm, in units of |xi_re|) > eps = {eps}; Propositions 10 and 11 assume "
                "xi = sigma xi_re + eps^2 xi_error with xi_error = O(1)"
            ),
            stacklevel=3,
        )
    if offset_log is None:
        offset_log = G.log(G.inverse(g0) @ np.asarray(g, dtype=float))
    offset = scale.norm(offset_log) / unit
    if offset > eps:
        warnings.warn(
            RegimeWarning(
                f"g is far from g0: |log(g0^-1 g)| = {offset:.3g} (kinetic-energy norm, in units "
                f"of |xi_re|) > eps = {eps}; Proposition 10 assumes g = g0 exp(eps^2 nu_error) "
                "with nu_error = O(1)"
            ),
            stacklevel=3,
        )
