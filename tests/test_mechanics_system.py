"""The mechanical system: symmetric product, dynamics, Examples 12 and 13, assumptions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from releq_gym.lie import SE2, SO3
from releq_gym.mechanics import MechanicalSystem
from releq_gym.systems import planar_body, satellite

positive = st.floats(0.2, 5.0)
vectors = st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3).map(np.array)
e1, e2, e3 = np.eye(3)


@given(J=st.lists(positive, min_size=3, max_size=3), w=vectors)
def test_symmetric_product_gives_euler_equations(J, w):
    """SO(3): -1/2 <w : w> = I^-1 ((I w) x w) and the paper's cross-product form."""
    if abs(J[0] - J[1]) < 1e-3:
        J[1] += 0.5
    s = satellite(J)
    I = np.diag(J)
    assert np.allclose(-0.5 * s.symmetric_product(w, w), np.linalg.solve(I, np.cross(I @ w, w)))
    eta = w[::-1].copy()
    paper = np.linalg.solve(I, np.cross(w, I @ eta) + np.cross(eta, I @ w))
    assert np.allclose(s.symmetric_product(w, eta), paper)


@given(m=positive, J=positive, h=positive, xi=vectors)
def test_symmetric_product_gives_planar_rigid_body(m, J, h, xi):
    """SE(2) with I = diag(J, m, m): -1/2 <xi : xi> = (0, omega v2, -omega v1)."""
    s = planar_body(mass=m, inertia=J, arm=h)
    w, v1, v2 = xi
    assert np.allclose(-0.5 * s.symmetric_product(xi, xi), [0.0, w * v2, -w * v1])
    # (2) and (3) agree: I xi_dot = ad*_xi I xi + F u
    u = np.array([0.3, -0.7])
    assert np.allclose(s.inertia @ s.velocity_rhs(xi, u), s.momentum_rhs(xi, u))


@given(m=positive, J=positive, h=positive)
def test_example_12_closed_forms(m, J, h):
    s = planar_body(mass=m, inertia=J, arm=h)
    b1, b2 = s.b(1), s.b(2)
    assert np.allclose(b1, e2 / m) and np.allclose(b2, -h / J * e1 + e3 / m)
    sp = s.symmetric_product
    assert np.allclose(sp(b1, b1), 0.0)
    assert np.allclose(sp(b2, b2), 2 * h / (J * m) * e2)
    assert np.allclose(sp(b1, b2), -h / (J * m) * e3)
    assert np.allclose(s.A_re, SE2.ad(e3))
    assert np.allclose(s.A_re, [[0, 0, 0], [1, 0, 0], [0, 0, 0]])
    assert np.allclose(s.Q, -h * m / J * np.array([[0, 1], [0, 0]]))
    assert np.allclose(s.A_re @ s.B, s.B @ s.Q) and np.allclose(s.ad_xi_re @ s.B, s.B @ s.M)
    assert s.assumptions().holds(*[f"assumption_{i}" for i in range(1, 6)], "standing")


@given(J=st.lists(positive, min_size=3, max_size=3))
def test_example_13_closed_forms(J):
    """Also at J3 != J1 + J2, where A_re != ad_{xi_re} and Q != M."""
    J1, J2, J3 = J
    if abs(J1 - J2) < 1e-3:
        J2 += 0.5
    s = satellite((J1, J2, J3))
    sp = s.symmetric_product
    b1, b2 = s.b(1), s.b(2)
    assert np.allclose(sp(b1, b1), 0) and np.allclose(sp(b2, b2), 0)
    assert np.allclose(sp(b1, b2), (J2 - J1) / (J1 * J2 * J3) * e3)
    A = np.array([[0, (J2 - J3) / J1, 0], [(J3 - J1) / J2, 0, 0], [0, 0, 0]])
    assert np.allclose(s.A_re, A)
    assert np.allclose(s.Q, [[0, (J2 - J3) / J2], [(J3 - J1) / J1, 0]])
    assert np.allclose(s.M, [[0, -J1 / J2], [J2 / J1, 0]])  # ad_e3 b1 = (J2/J1) b2
    assert np.allclose(sp(e3, sp(b1, b2)), 0)
    assert s.assumptions().holds(*[f"assumption_{i}" for i in range(1, 6)], "standing")


def test_nondegenerate_satellite_separates_A_re_from_ad():
    s = satellite((1.0, 2.0, 2.5))
    assert not np.allclose(s.A_re, s.ad_xi_re)
    assert not np.allclose(s.Q, s.M)
    d = satellite()
    assert np.allclose(d.A_re, d.ad_xi_re) and np.allclose(d.Q, d.M)  # the blind spot of the notes


def test_reference_values_of_the_notes():
    p = planar_body()
    assert np.allclose(p.Q, [[0, -1], [0, 0]]) and np.allclose(p.M, [[0, -1], [0, 0]])
    s = satellite()
    assert np.allclose(s.A_re, [[0, -1, 0], [1, 0, 0], [0, 0, 0]])
    assert np.allclose(s.Q, [[0, -0.5], [2, 0]])
    assert np.allclose(s.symmetric_product(s.b(1), s.b(2)), e3 / 6)


def test_relative_equilibrium_test():
    s = satellite((1.0, 2.0, 3.0))
    for axis in np.eye(3):
        assert s.is_relative_equilibrium(2.5 * axis)
    assert not s.is_relative_equilibrium(np.array([1.0, 1.0, 0.0]))
    p = planar_body()
    assert p.is_relative_equilibrium(np.array([0.0, 1.0, 2.0]))  # any pure translation
    assert not p.is_relative_equilibrium(np.array([1.0, 1.0, 0.0]))
    with pytest.raises(ValueError, match="not a relative equilibrium"):
        MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), np.eye(3)[:, :2], np.array([1.0, 1.0, 0.0]))


def test_speed_and_projections_use_the_b_xi_basis():
    p = planar_body(mass=2.0, inertia=3.0, arm=0.5)
    xi = np.array([0.4, -0.1, 0.7])
    c, d = p.split(xi)
    assert np.allclose(p.B @ c + d * p.xi_re, xi)
    J, m, h = 3.0, 2.0, 0.5
    assert np.isclose(p.speed(xi), xi[2] + J * xi[0] / (h * m))  # v2 + J omega / (h m)
    assert np.allclose(p.P_B(xi) + p.P_xi(xi), xi)
    assert np.allclose(p.P_B(p.xi_re), 0) and np.allclose(p.P_xi(p.b(2)), 0)


def test_conserved_quantities_with_rk45_reference():
    """Energy and spatial momentum are first integrals of (1), (3) with u = 0."""
    from scipy.integrate import solve_ivp

    for s in (satellite((1.0, 2.0, 2.5)), planar_body(2.0, 0.7, 1.3)):
        G = s.group

        def rhs(t, y, s=s, G=G):
            g, xi = y[:9].reshape(3, 3), y[9:]
            gd, xid = s.dynamics(g, xi)
            return np.concatenate([gd.ravel(), xid])

        xi0 = np.array([0.3, -0.5, 0.8])
        sol = solve_ivp(
            rhs, (0, 10), np.concatenate([np.eye(3).ravel(), xi0]), rtol=1e-11, atol=1e-12
        )
        g1, xi1 = sol.y[:9, -1].reshape(3, 3), sol.y[9:, -1]
        assert np.isclose(s.kinetic_energy(xi1), s.kinetic_energy(xi0), rtol=1e-8)
        assert np.allclose(
            s.spatial_momentum(g1, xi1), s.spatial_momentum(np.eye(3), xi0), atol=1e-8
        )


class TestBadInput:
    @pytest.mark.parametrize(
        "kw", [{"mass": 0}, {"inertia": -1}, {"arm": float("nan")}, {"mass": "x"}]
    )
    def test_planar_parameters(self, kw):
        name = next(iter(kw))
        with pytest.raises(ValueError, match=name):
            planar_body(**kw)

    def test_zero_arm_names_assumption_2(self):
        with pytest.raises(ValueError, match="Assumption 2"):
            planar_body(arm=0.0)

    @pytest.mark.parametrize("J", [(1, 1, 3), (2.0, 2.0, 1.0)])
    def test_satellite_symmetric_breaks_assumption_2(self, J):
        with pytest.raises(ValueError, match="Assumption 2"):
            satellite(J)

    @pytest.mark.parametrize("J", [(0, 2, 3), (1, -2, 3), (1, 2, float("inf")), (1, 2)])
    def test_satellite_parameters(self, J):
        with pytest.raises(ValueError, match="inertia"):
            satellite(J)

    def test_system_validation(self):
        with pytest.raises(ValueError, match="positive definite"):
            MechanicalSystem(SO3, np.diag([1.0, -2.0, 3.0]), np.eye(3)[:, :2], e3)
        with pytest.raises(ValueError, match="finite"):
            MechanicalSystem(SO3, np.diag([1.0, np.nan, 3.0]), np.eye(3)[:, :2], e3)
        with pytest.raises(ValueError, match="shape"):
            MechanicalSystem(SO3, np.eye(3), np.eye(3)[:, :2], np.ones(2))


class TestAssumptions:
    def test_fully_actuated_fails_assumption_5(self):
        s = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), np.eye(3), e3)
        report = s.assumptions()
        assert not report["assumption_5"].holds and not report["standing"].holds
        with pytest.raises(ValueError, match="assumption 5"):
            s.require("assumption_5")

    def test_one_thruster_fails_assumption_2(self):
        s = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), e1[:, None], e3)
        assert not s.assumptions()["assumption_2"].holds
        assert s.assumptions()["assumption_2"].residual > 0.5

    def test_tilted_thrusters_fail_assumption_4(self):
        # thruster about (e1 + e3): span{b} not invariant under ad_e3 nor A_re
        F = np.column_stack([e1 + e3, e2])
        s = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), F, e3)
        report = s.assumptions()
        assert not report["assumption_4"].holds and not report["assumption_1"].holds
        with pytest.raises(ValueError, match="assumption 1"):
            _ = s.Q
        assert "FAILS" in str(report)

    def test_report_lists_every_assumption(self):
        report = satellite().assumptions()
        names = [r.name for r in report.results]
        assert names == ["standing"] + [f"assumption_{i}" for i in range(1, 6)]
        with pytest.raises(KeyError):
            report["assumption_9"]
