"""The underwater vehicle (``releq_gym.systems.underwater_vehicle``): Kirchhoff's equations on
SE(3), its assumptions, the instability of the steady glide, and the integrator's invariants."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from releq_gym.lie import SE3
from releq_gym.mechanics import rkmk4_step
from releq_gym.systems import UNDERWATER_INERTIA, UNDERWATER_MASSES, underwater_vehicle

NAMES = ["standing"] + [f"assumption_{i}" for i in range(1, 6)]
positive3 = st.tuples(*(st.floats(0.2, 5.0),) * 3)


def test_defaults_are_a_prolate_vehicle_meeting_every_assumption():
    J, m = UNDERWATER_INERTIA, UNDERWATER_MASSES
    assert m[0] < m[1] and m[0] < m[2]  # smallest added mass along the long axis
    assert J[0] < J[1] and J[0] < J[2]
    system = underwater_vehicle()
    assert system.group is SE3 and system.n == 6 and system.m == 5
    np.testing.assert_array_equal(system.inertia, np.diag(J + m))
    np.testing.assert_array_equal(system.xi_re, [0, 0, 0, 1, 0, 0])
    report = system.assumptions()
    assert report.holds(*NAMES), str(report)
    # margins: standing far from failing, the "vanishes" conditions at rounding level
    assert report["standing"].residual == pytest.approx(1.0)
    for name in ("assumption_1", "assumption_2", "assumption_3", "assumption_4"):
        assert report[name].residual < 1e-15, str(report)


def test_inputs_are_three_torques_and_two_transverse_forces():
    F = underwater_vehicle().forces
    expected = np.zeros((6, 5))
    expected[[0, 1, 2, 4, 5], [0, 1, 2, 3, 4]] = 1.0
    np.testing.assert_array_equal(F, expected)
    assert not np.any(F[3])  # no surge thruster


@settings(max_examples=40)
@given(J=positive3, m=positive3, xi=st.lists(st.floats(-2, 2), min_size=6, max_size=6))
def test_kirchhoff_equations(J, m, xi):
    """I xi_dot = ad*_xi I xi:  Pi_dot = Pi x omega + P x v,  P_dot = P x omega."""
    system = underwater_vehicle(J, m)
    xi = np.array(xi)
    w, v = xi[:3], xi[3:]
    Pi, P = np.array(J) * w, np.array(m) * v
    expected = np.concatenate([np.cross(Pi, w) + np.cross(P, v), np.cross(P, w)])
    np.testing.assert_allclose(system.momentum_rhs(xi), expected, atol=1e-12)
    np.testing.assert_allclose(system.inertia @ system.velocity_rhs(xi), expected, atol=1e-12)


@settings(max_examples=40)
@given(J=positive3, m=positive3)
def test_every_positive_parameter_set_meets_the_assumptions(J, m):
    system = underwater_vehicle(J, m)
    assert system.assumptions().holds(*NAMES), str(system.assumptions())
    b = system.B
    # the surge component of <b_3 : b_4> that makes Assumption 2's rank condition hold
    assert system.symmetric_product(b[:, 2], b[:, 3])[3] == pytest.approx(-1.0 / (J[2] * m[0]))


def _jacobian(system, xi, h=1e-6):
    n = system.n
    return np.column_stack(
        [
            (system.velocity_rhs(xi + h * e) - system.velocity_rhs(xi - h * e)) / (2 * h)
            for e in np.eye(n)
        ]
    )


@pytest.mark.parametrize("sigma", [0.3, 1.0, 2.0])
def test_the_steady_glide_along_the_long_axis_is_unstable(sigma):
    """Linearisation at sigma xi_re: eigenvalues +-sigma sqrt(m1 (m3 - m1)/(J2 m3)),
    +-sigma sqrt(m1 (m2 - m1)/(J3 m2)), 0, 0 -- a positive real one (the Munk moment)."""
    (_, J2, J3), (m1, m2, m3) = UNDERWATER_INERTIA, UNDERWATER_MASSES
    system = underwater_vehicle()
    A = _jacobian(system, sigma * system.xi_re)
    np.testing.assert_allclose(A, system.A_re * sigma, atol=1e-8)  # -<sigma xi_re : .>
    eig = np.sort_complex(np.linalg.eigvals(A))
    a = sigma * np.sqrt(m1 * (m3 - m1) / (J2 * m3))
    b = sigma * np.sqrt(m1 * (m2 - m1) / (J3 * m2))
    expected = np.sort_complex(np.array([-a, -b, 0, 0, b, a], dtype=complex))
    np.testing.assert_allclose(eig, expected, atol=1e-7)
    assert eig.real.max() > 0.1 * sigma


def test_an_oblate_glide_is_stable_in_the_linearisation():
    """With the largest added mass along the first axis the same glide is (neutrally) stable."""
    system = underwater_vehicle((0.5, 1.5, 1.8), (3.0, 2.0, 2.4))
    eig = np.linalg.eigvals(_jacobian(system, system.xi_re))
    assert np.abs(eig.real).max() < 1e-6


@pytest.mark.slow
def test_zero_input_invariants_over_a_long_run():
    """RKMK4, zero input, 10^4 steps of dt = 0.05 from a generic state: energy and spatial momentum
    conserved (momentum to rounding by construction), the configuration on the group."""
    system = underwater_vehicle()
    g = SE3.exp(np.array([0.3, -0.2, 0.5, 1.0, -0.4, 0.2]))
    xi = np.array([0.4, -0.3, 0.25, 1.0, 0.2, -0.15])
    E0, p0 = system.kinetic_energy(xi), system.spatial_momentum(g, xi)
    start = time.perf_counter()
    worst_E = worst_p = worst_g = 0.0
    for k in range(10_000):
        g, xi = rkmk4_step(system, g, xi, None, 0.05)
        if k % 500 == 499:
            worst_E = max(worst_E, abs(system.kinetic_energy(xi) - E0) / E0)
            worst_p = max(
                worst_p,
                float(np.linalg.norm(system.spatial_momentum(g, xi) - p0) / np.linalg.norm(p0)),
            )
            worst_g = max(worst_g, SE3.distance_from_group(g))
    elapsed = time.perf_counter() - start
    assert worst_E < 1e-6, worst_E
    assert worst_p < 1e-11, worst_p
    assert worst_g < 1e-12, worst_g
    assert elapsed < 60.0


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"inertia": (1.0, 2.0)}, "inertia must be a sequence of three numbers"),
        ({"inertia": (1.0, -2.0, 1.0)}, r"inertia\[1\] must be positive"),
        ({"masses": (1.0, 2.0, float("nan"))}, r"masses\[2\] must be finite"),
        ({"masses": "abc"}, "masses must be a sequence"),
    ],
)
def test_bad_parameters_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        underwater_vehicle(**kw)
