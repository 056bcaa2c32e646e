"""A structure-preserving integrator for (1) and (3): Runge-Kutta-Munthe-Kaas of order 4.

The velocity equation (3) does not involve ``g`` (left invariance), so its stages are those of the
classical RK4 method; the configuration is advanced as ``g1 = g0 exp(Theta)`` with the RKMK
increments ``k_i = dexp^{-1}_{-u_i}(xi_i)`` (the sign because ``g_dot = g xi`` multiplies on the right) (Munthe-Kaas 1998; Iserles et al., Acta Numerica 2000,
sec. 5). The group exponential is the closed form of each group, so ``g`` stays on the group to
machine precision without re-orthonormalisation. The force is held constant over a call
(zero-order hold); ``substeps`` splits the interval into equal internal steps.

:func:`rkmk4_step` is the readable reference; :mod:`releq_gym.mechanics.kernels` holds the
compiled batched twin used by the environments, tested against it.
"""

from __future__ import annotations

import numpy as np

from .system import MechanicalSystem

Array = np.ndarray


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
        substeps: number of equal internal RKMK4 steps.

    Returns:
        ``(g, xi)`` at ``t + dt``.
    """
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    G = system.group
    Bu = np.zeros(system.n) if u is None else system.B @ np.asarray(u, dtype=float)
    f = lambda v: system.velocity_rhs(v) + Bu  # noqa: E731
    h = dt / substeps
    g = np.array(g, dtype=float)
    xi = np.array(xi, dtype=float)
    for _ in range(substeps):
        F1 = f(xi)
        Y2 = xi + 0.5 * h * F1
        F2 = f(Y2)
        Y3 = xi + 0.5 * h * F2
        F3 = f(Y3)
        Y4 = xi + h * F3
        F4 = f(Y4)
        k1 = xi
        # g = g0 exp(u) with g_dot = g xi gives u_dot = dexp^{-1}_{-u}(xi) (right-trivialised)
        k2 = G.dexpinv(-0.5 * h * k1, Y2)
        k3 = G.dexpinv(-0.5 * h * k2, Y3)
        k4 = G.dexpinv(-h * k3, Y4)
        theta = (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        g = G.mul_exp(g, theta)
        xi = xi + (h / 6.0) * (F1 + 2.0 * F2 + 2.0 * F3 + F4)
    return g, xi
