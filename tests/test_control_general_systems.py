"""The control library beyond the paper's two examples: the underwater vehicle on SE(3) and a
satellite written in a body frame moved by a random ``Ad_h``; and Proposition 2's expansion, whose
``O(eps^3)`` remainder every primitive rests on, checked directly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from releq_gym.control import speed_control
from releq_gym.lie import SO3
from releq_gym.systems import planar_body, satellite, underwater_vehicle

EPS = np.array([0.2, 0.1, 0.05])


def _rotated_satellite():
    rng = np.random.default_rng(7)
    h = SO3.exp(rng.normal(size=3))
    return satellite((1.0, 2.0, 2.5)).in_body_frame(h, name="rotated satellite")


SYSTEMS = {
    "underwater": underwater_vehicle,
    "rotated_satellite": _rotated_satellite,
    "rotated_underwater": lambda: underwater_vehicle().in_body_frame(
        underwater_vehicle().group.exp(np.array([0.3, -0.5, 0.2, 0.4, 0.1, -0.3]))
    ),
}


def slope(eps, errors):
    return float(np.polyfit(np.log(eps), np.log(errors), 1)[0])


def one_primitive(system, eps, rho, sigma, seed):
    """Velocity and transverse pose error after one primitive from a perturbed start."""
    rng = np.random.default_rng(seed)
    G = system.group
    g0 = G.exp(0.5 * rng.normal(size=G.dim))
    xi_error, nu_error = rng.normal(size=(2, G.dim)) * 0.5
    g = G.mul_exp(g0, eps**2 * nu_error)
    xi = sigma * system.xi_re + eps**2 * xi_error
    result = speed_control(system, eps, rho, 1, sigma, g, xi, g0=g0, samples_per_period=0)
    return result.velocity_error()[1], result.pose_error()[1]


@pytest.mark.parametrize("rho", [1.0, -1.0])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_eps_cubed_convergence_on_general_systems(name, rho):
    system = SYSTEMS[name]()
    assert system.assumptions().holds("standing", "assumption_1", "assumption_2", "assumption_4")
    errors = np.array([one_primitive(system, eps, rho, 0.3, 11) for eps in EPS])
    velocity, pose = errors[:, 0], errors[:, 1]
    assert slope(EPS, velocity) >= 2.5, (velocity, slope(EPS, velocity))
    assert slope(EPS, pose) >= 2.5, (pose, slope(EPS, pose))
    # O(1) constants (Euclidean norms: in a moved frame Ad_h stretches them)
    assert velocity[1] < 2e-2 and pose[1] < 5e-2


def test_underwater_vehicle_speeds_up_over_ten_primitives():
    """Proposition 11 on SE(3): from the glide at 0.2 to 0.2 + 10 eps^2 rho, errors O(eps^3)."""
    system = underwater_vehicle()
    eps, rho, N = 0.1, 2.0, 10
    result = speed_control(
        system, eps, rho, N, 0.2, np.eye(4), 0.2 * system.xi_re, samples_per_period=0
    )
    np.testing.assert_allclose(result.sigma[-1], 0.2 + N * eps**2 * rho)
    np.testing.assert_allclose(result.speed()[-1], result.sigma[-1], atol=1e-3)
    assert result.velocity_error().max() < 1e-3
    assert result.pose_error().max() < 5e-3
    assert result.peak_force() < 2.0


def test_rotated_frame_satellite_reproduces_the_original():
    """Speed control on the rotated satellite equals the original's, mapped by Ad_h."""
    original = satellite((1.0, 2.0, 2.5))
    rng = np.random.default_rng(7)
    h = SO3.exp(rng.normal(size=3))
    moved = original.in_body_frame(h)
    eps, rho, sigma = 0.1, 1.0, 0.3
    a = speed_control(original, eps, rho, 2, sigma, np.eye(3), sigma * original.xi_re)
    b = speed_control(moved, eps, rho, 2, sigma, h.T, sigma * moved.xi_re)
    np.testing.assert_allclose(b.xi[-1], h @ a.xi[-1], atol=1e-9)
    np.testing.assert_allclose(b.velocity_error(), a.velocity_error(), rtol=1e-6, atol=1e-12)


# ----------------------------------------------------------------------------- Proposition 2
def _expansion_and_plant(system, sigma, U1, U2, xi02, eps_values):
    """Integrate the expansion (xi^1, xi^2, x^1, x^2) once and the plant for each eps."""
    n, G = system.n, system.group
    A, B, xi_re = system.A_re, system.B, system.xi_re
    freq1 = np.arange(1, U1.shape[0] + 1)
    freq2 = np.arange(1, U2.shape[0] + 1)

    def u1(t):
        return np.sin(freq1 * t) @ U1

    def u2(t):
        return np.cos(freq2 * t) @ U2

    def expansion(t, y):
        xi1, xi2, x1, _ = y.reshape(4, n)
        Ad = G.Ad(G.exp(t * sigma * xi_re))
        z1 = Ad @ xi1
        return np.concatenate(
            [
                sigma * A @ xi1 + B @ u1(t),
                sigma * A @ xi2 - 0.5 * system.symmetric_product(xi1, xi1) + B @ u2(t),
                z1,
                Ad @ xi2 - 0.5 * G.bracket(z1, x1),
            ]
        )

    T = 2.0 * math.pi
    y0 = np.concatenate([np.zeros(n), xi02, np.zeros(2 * n)])
    sol = solve_ivp(expansion, (0, T), y0, method="DOP853", rtol=1e-12, atol=1e-14)
    xi1, xi2, x1, x2 = sol.y[:, -1].reshape(4, n)
    k = G.matrix_dim
    remainders = []
    for eps in eps_values:

        def plant(t, y, eps=eps):
            g, xi = y[: k * k].reshape(k, k), y[k * k :]
            u = eps * u1(t) + eps**2 * u2(t)
            return np.concatenate([(g @ G.hat(xi)).ravel(), system.velocity_rhs(xi, u)])

        y0 = np.concatenate([np.eye(k).ravel(), sigma * xi_re + eps**2 * xi02])
        end = solve_ivp(plant, (0, T), y0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        g, xi = end[: k * k].reshape(k, k), end[k * k :]
        x = G.log(g @ G.exp(-T * sigma * xi_re))
        remainders.append(
            (
                np.linalg.norm(xi - sigma * xi_re - eps * xi1 - eps**2 * xi2),
                np.linalg.norm(x - eps * x1 - eps**2 * x2),
                np.linalg.norm(xi - sigma * xi_re - eps * xi1),  # the expansion to first order only
            )
        )
    return np.array(remainders)


@pytest.mark.parametrize(
    "make",
    [planar_body, lambda: satellite((1.0, 2.0, 2.5)), underwater_vehicle, _rotated_satellite],
    ids=["planar", "satellite", "underwater", "rotated_satellite"],
)
def test_proposition_2_remainder_is_order_eps_cubed(make):
    """xi(2 pi) - (sigma xi_re + eps xi^1 + eps^2 xi^2) and x(2 pi) - (eps x^1 + eps^2 x^2) are
    O(eps^3) for an arbitrary input eps u^1 + eps^2 u^2 (not one designed by the primitives)."""
    system = make()
    rng = np.random.default_rng(5)
    U1 = rng.normal(size=(2, system.m))
    U2 = rng.normal(size=(2, system.m))
    xi02 = rng.normal(size=system.n)
    eps = np.array([0.1, 0.05, 0.025])
    r = _expansion_and_plant(system, 0.4, U1, U2, xi02, eps)
    assert slope(eps, r[:, 0]) >= 2.5, r
    assert slope(eps, r[:, 1]) >= 2.5, r
    # and the second-order terms matter: without them the remainder is only O(eps^2)
    assert slope(eps, r[:, 2]) < 2.3, r


def test_transverse_pose_error_matches_proposition_10_to_first_order():
    """The environments' pose error (mechanics.pose) and |P_B log(g0^-1 g)| agree to O(eps^4)."""
    for system in (planar_body(), satellite()):
        result = speed_control(
            system, 0.1, 1.0, 2, 0.3, np.eye(3), 0.3 * system.xi_re, samples_per_period=0
        )
        transverse = np.linalg.norm(result.transverse_pose_error(), axis=1)
        np.testing.assert_allclose(transverse, result.pose_error(), rtol=1e-3, atol=1e-12)
