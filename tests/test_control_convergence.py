"""Convergence of Proposition 10 and non-accumulation under Proposition 11 (continuous time).

Errors are Euclidean norms in the paper's coordinates (the conventions of ``docs/design.md``):
velocity error ``|xi(4 pi) - sigma* xi_re|`` and transverse pose error
``|P_B log(g0*^{-1} g(4 pi))|``. Both must fall as ``eps^3`` (fitted log-log slope >= 2.5 over
``eps in {0.2, 0.1, 0.05}``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from releq_gym.control import speed_control
from releq_gym.systems import planar_body, satellite

EPS = np.array([0.2, 0.1, 0.05])

SYSTEMS = {
    "planar": planar_body(),
    "planar_2_0.5_0.7": planar_body(2.0, 0.5, 0.7),
    "satellite_123": satellite((1.0, 2.0, 3.0)),
    "satellite_1_2_2.5": satellite((1.0, 2.0, 2.5)),
}

# (xi_error, nu_error): unit vectors (two draws of numpy's default_rng(0), rounded)
PERTURBATIONS = {
    "a": (np.array([0.742, 0.539, -0.4]), np.array([-0.897, -0.442, 0.029])),
    "b": (np.array([-0.878, -0.083, -0.471]), np.array([-0.758, -0.564, -0.328])),
}

CASES = {
    # name: (rho, perturbation or None)
    "re_accelerate": (1.0, None),
    "re_decelerate": (-1.0, None),
    "perturbed_a_accelerate": (1.0, "a"),
    "perturbed_a_decelerate": (-1.0, "a"),
    "perturbed_a_hold": (0.0, "a"),
    "perturbed_b_accelerate": (1.0, "b"),
    "perturbed_b_decelerate": (-1.0, "b"),
    "perturbed_b_hold": (0.0, "b"),
}


def one_primitive(system, eps, rho, sigma, perturbed, rtol=1e-12):
    """Velocity and transverse pose error after one primitive; ``perturbed`` is a key of
    PERTURBATIONS, a pair ``(xi_error, nu_error)``, or None (start on the relative equilibrium)."""
    G = system.group
    g0 = G.exp(np.array([0.3, -0.2, 0.5]))
    if perturbed is not None:
        xi_error, nu_error = PERTURBATIONS[perturbed] if isinstance(perturbed, str) else perturbed
        g = G.mul_exp(g0, eps**2 * nu_error)
        xi = sigma * system.xi_re + eps**2 * xi_error
    else:
        g, xi = g0, sigma * system.xi_re
    result = speed_control(
        system, eps, rho, 1, sigma, g, xi, g0=g0, rtol=rtol, samples_per_period=0
    )
    return result.velocity_error()[1], result.pose_error()[1]


def slope(errors):
    return float(np.polyfit(np.log(EPS), np.log(errors), 1)[0])


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_eps_cubed_convergence(name, case):
    system = SYSTEMS[name]
    rho, perturbed = CASES[case]
    errors = np.array([one_primitive(system, eps, rho, 0.3, perturbed) for eps in EPS])
    velocity, pose = errors[:, 0], errors[:, 1]
    assert slope(velocity) >= 2.5, f"velocity errors {velocity}, slope {slope(velocity):.2f}"
    assert slope(pose) >= 2.5, f"pose errors {pose}, slope {slope(pose):.2f}"
    # and the size is that of the notes' table (sec. 4), order eps^3 with an O(1) constant
    assert velocity[1] < 5e-3 and pose[1] < 2e-2


def test_pre_asymptotic_cancellation_is_only_pre_asymptotic():
    """With xi_error = (0.5, -0.7, 0.3), nu_error = (0.4, 0.3, -0.6) and rho = -1 on the planar body,
    the eps^3 and eps^4 terms of the pose error have opposite signs and cancel near eps = 0.15, so
    the slope fitted over {0.2, 0.1, 0.05} is only about 2.35 (errors 1.5e-3, 2.9e-4, 5.8e-5);
    one halving further the order eps^3 is clear (slope >= 2.5 over {0.1, 0.05, 0.025})."""
    perturbation = (np.array([0.5, -0.7, 0.3]), np.array([0.4, 0.3, -0.6]))
    eps = np.array([0.1, 0.05, 0.025])
    errors = np.array([one_primitive(SYSTEMS["planar"], e, -1.0, 0.3, perturbation) for e in eps])
    for column in errors.T:
        assert float(np.polyfit(np.log(eps), np.log(column), 1)[0]) >= 2.5, errors


def test_notes_table_values():
    """Reference table: rho = 1 from sigma = 0.2 on the RE, three primitives (values measured with
    this reconstruction of Proposition 10, recorded in ``docs/design.md``)."""
    expected = {
        "planar": ((3.6e-4, 4.5e-5, 5.6e-6), (2.0e-3, 2.5e-4, 3.1e-5)),
        "satellite_123": ((1.4e-3, 1.5e-4, 1.9e-5), None),
    }
    for name, (velocity_ref, pose_ref) in expected.items():
        system = SYSTEMS[name]
        for k, eps in enumerate(EPS):
            result = speed_control(
                system,
                eps,
                1.0,
                3,
                0.2,
                system.group.identity(),
                0.2 * system.xi_re,
                samples_per_period=0,
                rtol=1e-11,
                atol=1e-12,
            )
            velocity = result.velocity_error()[1:]
            # every primitive, within the two digits of the table (satellite: first primitive)
            check = velocity if name == "planar" else velocity[:1]
            np.testing.assert_allclose(check, velocity_ref[k], rtol=0.06)
            if pose_ref is not None:
                np.testing.assert_allclose(result.pose_error()[1:], pose_ref[k], rtol=0.06)
            np.testing.assert_allclose(result.sigma, 0.2 + eps**2 * np.arange(4))


def _reference_single(system, eps, rho, sigma):
    return one_primitive(system, eps, rho, sigma, None, rtol=1e-11)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name,rho,sigma0,xi0",
    [("planar", 2.0, 0.0, np.zeros(3)), ("satellite_123", 1.0, 0.2, np.array([0.0, 0.0, 0.2]))],
    ids=["fig2_planar", "fig3_satellite"],
)
def test_errors_do_not_accumulate(name, rho, sigma0, xi0):
    """Fig. 2 / Fig. 3 scenarios, 50 primitives: after every primitive the error is within 3x of one
    primitive started exactly on the relative equilibrium at the same speed."""
    system = SYSTEMS[name]
    eps = 0.1
    result = speed_control(
        system,
        eps,
        rho,
        50,
        sigma0,
        system.group.identity(),
        xi0,
        samples_per_period=0,
        rtol=1e-11,
        atol=1e-12,
    )
    np.testing.assert_allclose(result.sigma[-1], sigma0 + 50 * eps**2 * rho)
    velocity, pose = result.velocity_error()[1:], result.pose_error()[1:]
    for k in range(50):
        ref_velocity, ref_pose = _reference_single(system, eps, rho, result.sigma[k])
        assert velocity[k] <= 3.0 * ref_velocity, (k, velocity[k], ref_velocity)
        assert pose[k] <= 3.0 * ref_pose + 1e-9, (k, pose[k], ref_pose)
    if name == "planar":
        # notes sec. 4: about 1.3e-4 at every primitive. The first primitive starts at sigma = 0
        # exactly, where Definition 4 gives alpha = 0 and beta12 = 1 (not 2): its error is 9e-4
        # (the single-primitive reference at sigma = 0 has the same), from then on 1.27e-4.
        assert velocity[1:].max() < 2.5e-4
        assert velocity[0] < 1.5e-3


def test_proposition11_reference_configuration_and_speed():
    """Proposition 11: sigma_{N+1} = sigma + eps^2 N rho and
    g0* = g0 exp((sigma T + rho eps^2 N T / 2) xi_re + eps^2 sum_k P_xi(nu_error_k)), T = 4 pi N."""
    system = SYSTEMS["satellite_1_2_2.5"]
    G = system.group
    eps, rho, sigma, N = 0.1, 1.5, 0.25, 3
    g0 = G.exp(np.array([0.1, 0.4, -0.3]))
    xi_error, nu_error = PERTURBATIONS["a"]
    result = speed_control(
        system,
        eps,
        rho,
        N,
        sigma,
        G.mul_exp(g0, eps**2 * nu_error),
        sigma * system.xi_re + eps**2 * xi_error,
        g0=g0,
        samples_per_period=0,
        rtol=1e-11,
        atol=1e-12,
    )
    T = 4 * math.pi * N
    along = sum(system.P_xi(p.nu_error) for p in result.primitives)
    expected = G.mul_exp(
        g0, (sigma * T + 0.5 * rho * eps**2 * N * T) * system.xi_re + eps**2 * along
    )
    np.testing.assert_allclose(result.g_ref[-1], expected, atol=1e-12)
    np.testing.assert_allclose(result.sigma[-1], sigma + eps**2 * N * rho, rtol=1e-14)
    # and the errors the proposition promises: xi_error* = O(eps), P_B(nu_error*) = O(eps)
    last = result.primitives[-1]
    assert np.linalg.norm(last.xi_error_next) < 1.0 * eps
    assert np.linalg.norm(system.P_B(last.nu_error_next)) < 1.0 * eps
