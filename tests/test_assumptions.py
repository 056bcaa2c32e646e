"""The assumption checker: frame- and scale-independent verdicts, Remark 9, named failures.

Systems come from two sources: the example factories (``releq_gym.systems``) and random systems
on every group of ``releq_gym.lie.GROUPS`` built to satisfy the standing assumption and
Assumptions 1 and 5 (``span{b_i}`` a random ``A_re``-invariant hyperplane), with ``m = n - 1`` and a
relative equilibrium ``xi_re`` that is not a coordinate axis (a random change of body frame).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from releq_gym.lie import GROUPS, SE2, SE3, SO3, MatrixLieGroup
from releq_gym.mechanics import MechanicalSystem
from releq_gym.systems import SYSTEMS, planar_body, satellite, underwater_vehicle

NAMES = ["standing"] + [f"assumption_{i}" for i in range(1, 6)]
seeds = st.integers(0, 2**32 - 1)


def random_element(G: type[MatrixLieGroup], rng: np.random.Generator, size: float = 1.0):
    return G.exp(rng.normal(size=G.dim) * size)


def random_diagonal_system(G: type[MatrixLieGroup], rng: np.random.Generator):
    """``(I, xi_re)`` with ``I`` diagonal and ``xi_re`` a relative equilibrium along an axis."""
    d = rng.uniform(0.3, 3.0, size=G.dim)
    if G is SO3:
        k = int(rng.integers(3))
    elif G is SE2:
        k = int(rng.integers(1, 3))  # a translation along a principal axis of (m1, m2)
    else:
        k = int(rng.integers(3, 6))
    xi_re = np.zeros(G.dim)
    xi_re[k] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
    return np.diag(d), xi_re


def random_valid_system(G: type[MatrixLieGroup], seed: int) -> MechanicalSystem | None:
    """Standing assumption, Assumptions 1 and 5 by construction, in a random body frame."""
    rng = np.random.default_rng(seed)
    I, xi_re = random_diagonal_system(G, rng)
    base = MechanicalSystem(G, I, np.eye(G.dim)[:, :1], xi_re)
    eigenvalues, vectors = np.linalg.eig(base.A_re.T)
    candidates = [
        np.real(vectors[:, i])
        for i in range(G.dim)
        if abs(eigenvalues[i].imag) < 1e-9
        and abs(np.real(vectors[:, i]) @ xi_re) > 0.2 * np.linalg.norm(xi_re)
    ]
    if not candidates:
        return None
    normal = candidates[int(rng.integers(len(candidates)))]
    # span{b_i} = the hyperplane normal^T b = 0, in a random basis
    _, _, Vt = np.linalg.svd(normal[None, :])
    B = Vt[1:].T @ (np.eye(G.dim - 1) + 0.5 * rng.normal(size=(G.dim - 1, G.dim - 1)))
    system = MechanicalSystem(G, I, I @ B, xi_re, name=f"random {G.name}")
    return system.in_body_frame(random_element(G, rng, 0.7), name=f"random {G.name}")


def example_systems(seed: int) -> list[MechanicalSystem]:
    rng = np.random.default_rng(seed)
    J = rng.uniform(0.5, 3.0, size=3)
    if abs(J[0] - J[1]) < 0.1:
        J[1] += 0.5
    return [
        planar_body(*rng.uniform(0.3, 3.0, size=3)),
        satellite(tuple(J)),
        underwater_vehicle(
            tuple(rng.uniform(0.3, 3.0, size=3)), tuple(rng.uniform(0.3, 3.0, size=3))
        ),
    ]


def assert_same_report(a: MechanicalSystem, b: MechanicalSystem, rtol: float = 1e-6) -> None:
    ra, rb = a.assumptions(), b.assumptions()
    for name in NAMES:
        x, y = ra[name], rb[name]
        assert x.holds == y.holds, (name, str(ra), str(rb))
        assert abs(x.residual - y.residual) <= 1e-9 + rtol * abs(x.residual), (name, x, y)


# ----------------------------------------------------------------------------- invariance
@settings(max_examples=60)
@given(seed=seeds)
def test_examples_in_a_moved_body_frame_give_the_same_verdicts(seed):
    """xi -> A xi, I -> A^-T I A^-1, f -> A^-T f, xi_re -> A xi_re with A = Ad_h, random h."""
    rng = np.random.default_rng(seed)
    for system in example_systems(seed):
        assert system.assumptions().holds(*NAMES), str(system.assumptions())
        moved = system.in_body_frame(random_element(system.group, rng, 1.0))
        assert_same_report(system, moved)
        assert moved.is_relative_equilibrium(moved.xi_re)


@settings(max_examples=60)
@given(seed=seeds, group=st.sampled_from(list(GROUPS.values())))
def test_random_systems_in_a_moved_body_frame_give_the_same_verdicts(seed, group):
    system = random_valid_system(group, seed)
    if system is None:
        return
    rng = np.random.default_rng(seed + 1)
    assert_same_report(system, system.in_body_frame(random_element(group, rng, 1.0)))


@settings(max_examples=60)
@given(
    seed=seeds,
    group=st.sampled_from(list(GROUPS.values())),
    c=st.floats(1e-3, 1e3),
    d=st.floats(1e-3, 1e3),
    s=st.floats(-1e2, 1e2).filter(lambda v: abs(v) > 1e-2),
)
def test_verdicts_are_invariant_under_scaling_of_the_parameters(seed, group, c, d, s):
    """I -> c I, f -> d f, xi_re -> s xi_re leave every residual unchanged."""
    system = random_valid_system(group, seed)
    if system is None:
        return
    scaled = MechanicalSystem(group, c * system.inertia, d * system.forces, s * system.xi_re)
    assert_same_report(system, scaled)
    for example in example_systems(seed):
        G = example.group
        scaled = MechanicalSystem(G, c * example.inertia, d * example.forces, s * example.xi_re)
        assert_same_report(example, scaled)


@settings(max_examples=100)
@given(seed=seeds, group=st.sampled_from(list(GROUPS.values())))
def test_remark_9_assumptions_1_and_5_imply_3(seed, group):
    system = random_valid_system(group, seed)
    if system is None:
        return
    report = system.assumptions()
    assert report.holds("standing", "assumption_1", "assumption_5"), str(report)
    assert report["assumption_3"].holds, str(report)
    assert report["assumption_3"].residual < 1e-12


def test_random_systems_cover_every_group():
    built = {
        G.name: sum(random_valid_system(G, s) is not None for s in range(20))
        for G in GROUPS.values()
    }
    assert all(count >= 10 for count in built.values()), built


# ----------------------------------------------------------------------------- the cases
def test_planar_body_with_huge_inertia_is_accepted():
    """mass = 1, inertia = 1e9: the standing assumption holds for every h > 0 (and all the others)."""
    system = planar_body(mass=1.0, inertia=1e9)
    report = system.assumptions()
    assert report.holds(*NAMES), str(report)
    assert report["standing"].residual > 1e-5  # sqrt(m / J) h: 3.2e-5


@pytest.mark.parametrize("angle", [0.3, 1.0, -2.0])
def test_satellite_with_principal_axes_rotated_about_e3_passes(angle):
    """The paper's satellite, in a body frame rotated about e3 (full inertia matrix)."""
    system = satellite((1.0, 2.0, 3.0)).in_body_frame(SO3.exp([0.0, 0.0, angle]))
    assert not np.allclose(system.inertia, np.diag(np.diag(system.inertia)))
    assert system.assumptions().holds(*NAMES), str(system.assumptions())


def test_satellite_in_a_generic_frame_with_xi_re_off_the_axes_passes():
    system = satellite((1.0, 2.0, 3.0)).in_body_frame(SO3.exp([0.4, -0.9, 0.3]))
    assert np.count_nonzero(np.abs(system.xi_re) > 1e-3) == 3
    assert system.assumptions().holds(*NAMES), str(system.assumptions())


def test_off_centre_planar_frame_passes():
    system = planar_body(2.0, 0.7, 1.3).in_body_frame(SE2.exp([0.2, 0.5, -0.4]))
    assert system.assumptions().holds(*NAMES), str(system.assumptions())


def test_rounding_level_products_pass():
    """<b_1 : b_1> of a rotated satellite is ~1e-17, not zero: relative to its scale it passes."""
    system = satellite((1.0, 2.0, 3.0)).in_body_frame(SO3.exp([0.1, 0.2, 0.3]))
    b1 = system.B[:, 0]
    assert 0.0 < np.abs(system.symmetric_product(b1, b1)).max() < 1e-14
    assert system.assumptions()["assumption_2"].residual < 1e-13


def test_moved_frame_trajectories_are_the_mapped_originals():
    """(g, xi) of the system -> (g h^-1, Ad_h xi) of the moved one, under the same input."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(3)
    for system in example_systems(3):
        G = system.group
        h = random_element(G, rng, 0.8)
        moved = system.in_body_frame(h)
        k = G.matrix_dim

        def rhs(t, y, s):
            g, xi = y[: k * k].reshape(k, k), y[k * k :]
            u = np.sin(t * (1.0 + np.arange(s.m)))
            gd, xid = s.dynamics(g, xi, u)
            return np.concatenate([gd.ravel(), xid])

        xi0 = rng.normal(size=G.dim) * 0.5
        g0 = random_element(G, rng, 0.5)
        y0 = np.concatenate([g0.ravel(), xi0])
        y0m = np.concatenate([(g0 @ G.inverse(h)).ravel(), G.Ad(h) @ xi0])
        a = solve_ivp(rhs, (0, 3), y0, args=(system,), rtol=1e-12, atol=1e-12).y[:, -1]
        b = solve_ivp(rhs, (0, 3), y0m, args=(moved,), rtol=1e-12, atol=1e-12).y[:, -1]
        np.testing.assert_allclose(b[k * k :], G.Ad(h) @ a[k * k :], atol=1e-8)
        np.testing.assert_allclose(
            b[: k * k].reshape(k, k), a[: k * k].reshape(k, k) @ G.inverse(h), atol=1e-8
        )


# ----------------------------------------------------------------------------- messages
def test_failure_message_names_assumption_product_and_relative_size():
    a = 0.4
    F = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)], [0.0, 0.0]])
    system = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), F, np.eye(3)[2], name="tilted")
    with pytest.raises(
        ValueError, match=r"tilted: assumption 2 fails .*<b_\d : b_\d>.* of its scale"
    ):
        system.require("assumption_2")
    result = system.assumptions()["assumption_2"]
    assert result.product in ("<b_1 : b_1>", "<b_2 : b_2>")
    assert result.residual == pytest.approx(result.distance / result.scale)
    assert 0.1 < result.residual < 1.0


def test_assumption_1_failure_names_A_re():
    F = np.column_stack([np.eye(3)[0] + np.eye(3)[2], np.eye(3)[1]])
    system = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), F, np.eye(3)[2])
    with pytest.raises(ValueError, match=r"assumption 1 fails .*A_re b_\d = -<xi_re : b_\d>"):
        system.require("assumption_1")


def test_rank_failure_is_named():
    system = MechanicalSystem(SO3, np.diag([1.0, 1.0, 3.0]), np.eye(3)[:, :2], np.eye(3)[2])
    with pytest.raises(ValueError, match="assumption 2 fails .*rank of span"):
        system.require("assumption_2")


def test_standing_failure_is_named():
    system = MechanicalSystem(SE3, np.eye(6), np.eye(6)[:, 1:], np.eye(6)[1])
    with pytest.raises(ValueError, match="standing fails .*xi_re is at relative distance"):
        system.require("standing")


@pytest.mark.parametrize("group", list(GROUPS.values()))
def test_mechanical_system_takes_any_xi_re_and_m_equal_n_minus_1(group):
    built = [random_valid_system(group, s) for s in range(40)]
    systems = [s for s in built if s is not None]
    assert systems
    for system in systems[:5]:
        assert system.m == system.n - 1
        assert np.allclose(system.split(system.xi_re)[0], 0.0, atol=1e-9)
        assert system.speed(2.5 * system.xi_re) == pytest.approx(2.5)
        assert np.allclose(system.A_re @ system.B, system.B @ system.Q, atol=1e-9)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_every_registered_system_meets_every_assumption_in_any_frame(name):
    system = SYSTEMS[name]()
    assert system.assumptions().holds(*NAMES), str(system.assumptions())
    rng = np.random.default_rng(0)
    for _ in range(5):
        moved = system.in_body_frame(random_element(system.group, rng, 1.0))
        assert_same_report(system, moved)
