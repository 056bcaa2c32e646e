"""Input recombination (``releq_gym.mechanics.recombine_inputs``): ``u = T u'`` repairs Assumption 2
when only the input basis breaks it, and refuses, naming why, when no basis can."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from releq_gym.lie import GROUPS, SO3
from releq_gym.mechanics import MechanicalSystem, recombine_inputs
from releq_gym.systems import planar_body, satellite

_spec = importlib.util.spec_from_file_location(
    "_assumption_helpers", pathlib.Path(__file__).with_name("test_assumptions.py")
)
assert _spec is not None and _spec.loader is not None
_helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_helpers)
random_valid_system = _helpers.random_valid_system
NAMES = _helpers.NAMES


def rotated_thruster_satellite(J, angle):
    c, s = np.cos(angle), np.sin(angle)
    F = np.array([[c, -s], [s, c], [0.0, 0.0]])
    return MechanicalSystem(SO3, np.diag(J), F, np.eye(3)[2], name="rotated thrusters")


@settings(max_examples=50)
@given(
    J=st.tuples(st.floats(0.5, 3.0), st.floats(0.5, 3.0), st.floats(0.5, 3.0)).filter(
        lambda J: abs(J[0] - J[1]) > 0.1
    ),
    angle=st.floats(0.05, np.pi / 2 - 0.05),
)
def test_satellite_with_thrusters_rotated_in_the_principal_plane(J, angle):
    system = rotated_thruster_satellite(J, angle)
    report = system.assumptions()
    assert not report["assumption_2"].holds
    assert report.holds("standing", "assumption_1", "assumption_4", "assumption_5")
    fixed, T = recombine_inputs(system)
    assert fixed.assumptions().holds(*NAMES), str(fixed.assumptions())
    # the new thrusters act about the principal axes e1, e2 (up to order and sign)
    axes = np.abs(fixed.forces[:2])
    np.testing.assert_allclose(np.sort(axes, axis=0), [[0.0, 0.0], [1.0, 1.0]], atol=1e-9)
    np.testing.assert_allclose(axes.sum(axis=1), [1.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(fixed.forces[2], 0.0, atol=1e-12)
    # u = T u': the same force
    u_new = np.array([0.3, -1.2])
    np.testing.assert_allclose(system.forces @ (T @ u_new), fixed.forces @ u_new, atol=1e-12)
    # T is a signed permutation of the rotation by -angle
    assert np.allclose(np.abs(np.linalg.det(T)), 1.0)


@pytest.mark.parametrize("make", [lambda: satellite(), lambda: planar_body(2.0, 0.7, 1.3)])
def test_valid_systems_stay_valid(make):
    system = make()
    fixed, T = recombine_inputs(system)
    assert fixed.assumptions().holds(*NAMES)
    np.testing.assert_allclose(system.forces @ T, fixed.forces, atol=1e-12)


@settings(max_examples=80)
@given(seed=st.integers(0, 2**32 - 1), group=st.sampled_from(list(GROUPS.values())))
@example(seed=3553, group=SO3)  # inputs nearly parallel (cond 1.3e4): needs the refinement pass
def test_random_systems_are_repaired_or_refused_for_a_definite_form(seed, group):
    """A random basis of an A_re-invariant hyperplane breaks Assumption 2's diagonal condition;
    recombination repairs it unless the form c -> <Bc : Bc> mod span B is definite."""
    system = random_valid_system(group, seed)
    if system is None:
        return
    report = system.assumptions()
    if not report["assumption_2"].holds and report["assumption_2"].product.startswith("rank"):
        with pytest.raises(ValueError, match="rank part"):
            recombine_inputs(system)
        return
    try:
        fixed, T = recombine_inputs(system)
    except ValueError as error:
        assert "definite form" in str(error)
        # check definiteness independently: random inputs all give <b:b> on one side of span B
        _, _, Vt = np.linalg.svd(system.B.T)
        normal = Vt[-1]
        rng = np.random.default_rng(seed)
        values = [
            normal @ system.symmetric_product(system.B @ c, system.B @ c)
            for c in rng.normal(size=(200, system.m))
        ]
        assert min(values) * max(values) >= 0.0
        return
    assert fixed.assumptions().holds("assumption_2", "assumption_3"), str(fixed.assumptions())
    assert abs(np.linalg.det(T)) > 1e-9
    np.testing.assert_allclose(system.forces @ T, fixed.forces, atol=1e-10)


def test_refusals_name_the_reason():
    e = np.eye(3)
    one = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), e[:, :1], e[2])
    with pytest.raises(ValueError, match="m = n - 1"):
        recombine_inputs(one)
    tilted = MechanicalSystem(
        SO3, np.diag([1.0, 2.0, 3.0]), np.column_stack([e[0] + e[2], e[1]]), e[2]
    )
    with pytest.raises(
        ValueError, match="assumption 1 fails and does not depend on the input basis"
    ):
        recombine_inputs(tilted)
    symmetric = MechanicalSystem(SO3, np.diag([1.0, 1.0, 3.0]), e[:, :2], e[2])
    with pytest.raises(ValueError, match="rank part"):
        recombine_inputs(symmetric)


class _DefiniteSatellite(MechanicalSystem):
    """The satellite with ``(x_1 y_1 + x_2 y_2) e_3`` added to its symmetric product: the form
    ``c -> <Bc : Bc>`` modulo span B becomes positive definite (no physical system found with a
    definite form: 400 random SE(2)/SE(3) systems with full inertia, all indefinite)."""

    def symmetric_product(self, xi, eta):
        xi, eta = np.asarray(xi, dtype=float), np.asarray(eta, dtype=float)
        return super().symmetric_product(xi, eta) + (xi[:2] @ eta[:2]) * np.eye(3)[2]


def test_a_definite_form_is_refused():
    e = np.eye(3)
    system = _DefiniteSatellite(SO3, np.diag([1.0, 2.0, 3.0]), e[:, :2], e[2])
    assert not system.assumptions()["assumption_2"].holds
    with pytest.raises(ValueError, match="no input basis meets assumption 2: .*definite form"):
        recombine_inputs(system)


def test_refinement_pass_repairs_an_ill_conditioned_basis():
    """Two nearly parallel inputs: one pass misses Assumption 2's tolerance (rounding in ``S``
    grows with the basis's conditioning); the refinement pass meets it, with ``u = T u'``."""
    from releq_gym.mechanics.recombination import _recombine_once

    system = random_valid_system(SO3, 3553)
    assert np.linalg.cond(system.forces) > 1e4
    once, _ = _recombine_once(system)
    assert not once.assumptions().holds("assumption_2")
    fixed, T = recombine_inputs(system)
    report = fixed.assumptions()
    assert report.holds(*NAMES), str(report)
    assert report["assumption_2"].residual < 1e-12
    np.testing.assert_allclose(system.forces @ T, fixed.forces, atol=1e-10)
    assert fixed.name == f"{system.name} (inputs recombined)"
