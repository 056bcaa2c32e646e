"""A structure-preserving integrator for (1)-(3): momentum-preserving Runge-Kutta-Munthe-Kaas 4.

Over one step write ``g(s) = g0 exp(Theta(s))`` and let ``lam(s) = Ad*_{exp(-Theta(s))} I xi(s)``
be the momentum seen from the frame of ``g0``. Left invariance of (2) gives the system

    Theta' = dexp^{-1}_{-Theta}(xi),    lam' = Ad*_{exp(-Theta)} F u,
    xi = I^{-1} Ad*_{exp(Theta)} lam,

with ``Theta(0) = 0`` and ``lam(0) = I xi0``; it is integrated with the classical RK4 tableau
(Munthe-Kaas 1998; Iserles et al., Acta Numerica 2000, sec. 5), and ``g1 = g0 exp(Theta(h))``.

Why this form: the configuration is advanced by the closed-form exponential, so it stays on the
group to rounding; without force ``lam`` is constant, so the spatial momentum
``Ad*_{g^-1} I xi`` is conserved to rounding as well (an RK4 step on ``xi`` alone lets the planar
body's momentum drift by 1e-2 over 1e4 steps at ``|xi| = 1``); kinetic energy and the velocity are
fourth-order accurate. The force is held constant over a call (zero-order hold); ``substeps``
splits the interval into equal internal steps.

:func:`rkmk4_step` is the readable reference; :mod:`releq_gym.mechanics.kernels` holds the
compiled batched twin used by the environments, tested against it.
"""

from __future__ import annotations

import numpy as np

from ..validation import positive_int
from .system import MechanicalSystem

Array = np.ndarray

#: Classical RK4 tableau (c, a, b).
RK4_A = ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0))
RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def rkmk4_step(
    system: MechanicalSystem,
    g: Array,
    xi: Array,
    u: Array | None,
    dt: float,
    substeps: int = 1,
) -> tuple[Array, Array]:
    """Advance ``(g, xi)`` by ``dt`` under the constant force ``u`` (zero-order hold).

    Args:
        system: the mechanical system.
        g: configuration, ``(k, k)`` group matrix.
        xi: body velocity, ``(n,)``.
        u: the force coefficients ``(m,)`` (``None`` for zero force).
        dt: the interval.
        substeps: number of equal internal steps.

    Returns:
        ``(g, xi)`` at ``t + dt``.
    """
    substeps = positive_int("substeps", substeps)
    G, I, Iinv = system.group, system.inertia, system.inertia_inv
    Fu = np.zeros(system.n) if u is None else system.forces @ np.asarray(u, dtype=float)
    h = dt / substeps
    g = np.array(g, dtype=float)
    xi = np.array(xi, dtype=float)
    for _ in range(substeps):
        lam0 = I @ xi
        k_theta: list[Array] = []
        k_lam: list[Array] = []
        for a in RK4_A:
            theta = h * sum((aj * kj for aj, kj in zip(a, k_theta)), np.zeros(system.n))
            lam = lam0 + h * sum((aj * kj for aj, kj in zip(a, k_lam)), np.zeros(system.n))
            H = G.exp(theta)
            xi_stage = Iinv @ (G.Ad(H).T @ lam)
            k_theta.append(G.dexpinv(-theta, xi_stage))
            k_lam.append(G.Ad(G.inverse(H)).T @ Fu)
        theta = h * sum((b * k for b, k in zip(RK4_B, k_theta)), np.zeros(system.n))
        lam = lam0 + h * sum((b * k for b, k in zip(RK4_B, k_lam)), np.zeros(system.n))
        H = G.exp(theta)
        g = G.mul_exp(g, theta)
        xi = Iinv @ (G.Ad(H).T @ lam)
    return g, xi
