"""The RKMK4 integrator: order, invariants, group structure, compiled kernel == reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from releq_gym.lie import SE3
from releq_gym.mechanics import rkmk4_step
from releq_gym.mechanics.kernels import kernel_arrays, rkmk4_batch
from releq_gym.systems import planar_body, satellite, underwater_vehicle

SYSTEMS = {"satellite": satellite((1.0, 2.0, 2.5)), "planar": planar_body(1.5, 0.8, 1.2)}
#: systems the NumPy reference integrates (every group), beyond those of the compiled kernels
GENERAL_SYSTEMS = {
    **SYSTEMS,
    "underwater": underwater_vehicle(),
    "underwater_moved": underwater_vehicle().in_body_frame(
        SE3.exp(np.array([0.2, -0.4, 0.3, 0.5, -0.1, 0.2]))
    ),
}
INITIAL = {
    3: (np.array([0.4, -0.7, 0.9]), np.array([0.3, -0.2])),
    6: (np.array([0.4, -0.7, 0.9, 0.6, -0.2, 0.3]), np.array([0.3, -0.2, 0.1, 0.4, -0.3])),
}


def _exact(system, g0, xi0, u, T):
    Bu = system.B @ u
    k = system.group.matrix_dim

    def rhs(t, y):
        g, xi = y[: k * k].reshape(k, k), y[k * k :]
        return np.concatenate([(g @ system.group.hat(xi)).ravel(), system.velocity_rhs(xi) + Bu])

    y = solve_ivp(rhs, (0, T), np.concatenate([g0.ravel(), xi0]), rtol=1e-13, atol=1e-13).y[:, -1]
    return y[: k * k].reshape(k, k), y[k * k :]


@pytest.mark.parametrize("name", GENERAL_SYSTEMS)
def test_fourth_order_convergence(name):
    s = GENERAL_SYSTEMS[name]
    xi0, u = INITIAL[s.n]
    identity = s.group.identity()
    g_ex, xi_ex = _exact(s, identity, xi0, u, 2.0)
    errors = []
    for n in (8, 16, 32):
        g, xi = identity, xi0.copy()
        for _ in range(n):
            g, xi = rkmk4_step(s, g, xi, u, 2.0 / n)
        errors.append((np.abs(xi - xi_ex).max(), np.abs(g - g_ex).max()))
    errors = np.array(errors)
    slopes = np.log2(errors[:-1] / errors[1:])
    assert np.all(slopes > 3.6), slopes  # fourth order in velocity and configuration


@pytest.mark.parametrize("name", GENERAL_SYSTEMS)
@pytest.mark.parametrize(
    ("fast", "steps", "dt", "substeps"), [(1.0, 20, 0.1, 3), (25.0, 1, 0.05, 1)]
)
def test_kernel_matches_reference(name, fast, steps, dt, substeps):
    """The compiled block integrator == the NumPy reference, over more than one block (70 systems,
    blocks of 32); with ``fast = 25`` a tenth of the systems turn by more than 1 rad per substep,
    outside the series' range (the closed-form fix-up), for one step (the vehicle's quadratic
    terms would overflow over more)."""
    s = GENERAL_SYSTEMS[name]
    code, I, Iinv = kernel_arrays(s)
    rng = np.random.default_rng(1)
    N, n = 70, s.n
    xi = rng.normal(size=(N, n))
    xi[::10] *= fast
    u = rng.normal(size=(N, s.m))
    g = np.stack([s.group.exp(v) for v in rng.normal(size=(N, n))])
    g_ref, xi_ref = g.copy(), xi.copy()
    for _ in range(steps):
        rkmk4_batch(code, I, Iinv, g, xi, u @ s.forces.T, dt, substeps)
        for i in range(N):
            g_ref[i], xi_ref[i] = rkmk4_step(s, g_ref[i], xi_ref[i], u[i], dt, substeps)
    assert np.isfinite(xi_ref).all()
    scale = np.abs(xi_ref).max() + 1.0
    assert np.abs(xi - xi_ref).max() < 1e-12 * scale
    assert np.abs(g - g_ref).max() < 1e-11 * scale


@pytest.mark.parametrize("name", ["satellite", "planar"])
def test_zero_force_invariants_over_long_runs(name):
    """10^4 steps of dt = 2 pi / 64 from |xi| = 1: drift below 1e-4 with one step, 1e-6 with two."""
    s = {"satellite": satellite(), "planar": planar_body()}[name]
    code, I, Iinv = kernel_arrays(s)
    rng = np.random.default_rng(3)
    xi0 = rng.normal(size=3)
    xi0 /= np.linalg.norm(xi0)
    for substeps, tol in ((1, 1e-4), (2, 1e-6)):
        g, xi = np.eye(3)[None].copy(), xi0[None].copy()
        for _ in range(10_000):
            rkmk4_batch(code, I, Iinv, g, xi, np.zeros((1, 3)), 2 * np.pi / 64, substeps)
        E0, p0 = s.kinetic_energy(xi0), s.spatial_momentum(np.eye(3), xi0)
        assert abs(s.kinetic_energy(xi[0]) - E0) / E0 < tol
        assert np.linalg.norm(s.spatial_momentum(g[0], xi[0]) - p0) / np.linalg.norm(p0) < tol
        R = g[0, :2, :2] if name == "planar" else g[0]
        assert np.abs(R.T @ R - np.eye(len(R))).max() < 1e-12


def test_relative_equilibrium_is_exact():
    """On xi_re with zero force the integrator reproduces g0 exp(t sigma xi_re)."""
    for name, s in GENERAL_SYSTEMS.items():
        g, xi = s.group.identity(), 0.7 * s.xi_re
        for _ in range(100):
            g, xi = rkmk4_step(s, g, xi, None, 0.1)
        # in a moved frame the inertia is full and the (unstable) glide amplifies rounding
        assert np.allclose(xi, 0.7 * s.xi_re, atol=1e-14 if name in SYSTEMS else 1e-12)
        assert np.allclose(g, s.group.exp(7.0 * s.xi_re), atol=1e-12)


def test_bad_substeps():
    with pytest.raises(ValueError, match="substeps"):
        rkmk4_step(satellite(), np.eye(3), np.zeros(3), None, 0.1, substeps=0)
