"""Property tests of the closed-form Lie group maps, over both groups (jaxlie style)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st

from releq_gym.lie import SE2, SO3, MatrixLieGroup

GROUPS = [SO3, SE2]
finite = st.floats(-3.0, 3.0, allow_nan=False)
vectors = st.lists(finite, min_size=3, max_size=3).map(np.array)
# tiny algebra elements, to exercise the small-angle Taylor branches
tiny = st.lists(st.floats(-1e-5, 1e-5), min_size=3, max_size=3).map(np.array)


def _principal(G: type[MatrixLieGroup], xi: np.ndarray) -> np.ndarray:
    """Scale xi so that log(exp(xi)) == xi holds (rotation angle below pi)."""
    angle = np.linalg.norm(xi) if G is SO3 else abs(xi[0])
    return xi if angle < np.pi - 1e-6 else xi * (np.pi - 1e-3) / angle


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors)
def test_hat_vee_inverse(G, xi):
    assert np.allclose(G.vee(G.hat(xi)), xi, atol=0)
    X = G.hat(xi)
    assert np.allclose(G.hat(G.vee(X)), X, atol=0)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors)
def test_exp_matches_matrix_exponential(G, xi):
    assert np.allclose(G.exp(xi), scipy.linalg.expm(G.hat(xi)), atol=1e-12)
    assert G.distance_from_group(G.exp(xi)) < 1e-13


@pytest.mark.parametrize("G", GROUPS)
@given(xi=st.one_of(vectors, tiny))
def test_log_exp_round_trip(G, xi):
    xi = _principal(G, xi)
    assert np.allclose(G.log(G.exp(xi)), xi, atol=1e-10, rtol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=st.one_of(vectors, tiny))
def test_exp_log_round_trip(G, xi):
    g = G.exp(xi)
    assert np.allclose(G.exp(G.log(g)), g, atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
@given(direction=vectors, offset=st.floats(0.0, 1e-5))
def test_log_near_pi(G, direction, offset):
    if G is SO3:
        norm = np.linalg.norm(direction)
        if norm < 1e-3:
            return
        xi = direction / norm * (np.pi - offset)
    else:
        xi = np.array([np.pi - offset, direction[1], direction[2]])
    g = G.exp(xi)
    # exp(log g) == g always; log g == xi up to the sign ambiguity at exactly pi
    assert np.allclose(G.exp(G.log(g)), g, atol=1e-8)
    if offset > 1e-7:
        assert np.allclose(G.log(g), xi, atol=1e-6)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, b=vectors, xi=vectors)
def test_Ad_is_a_homomorphism(G, a, b, xi):
    g, h = G.exp(a), G.exp(b)
    assert np.allclose(G.Ad(g @ h), G.Ad(g) @ G.Ad(h), atol=1e-10)
    assert np.allclose(G.Ad(G.inverse(g)), np.linalg.inv(G.Ad(g)), atol=1e-10)
    assert np.allclose(G.Ad(g) @ xi, G.vee(g @ G.hat(xi) @ G.inverse(g)), atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, xi=vectors)
def test_conjugation_of_exp(G, a, xi):
    """g exp(xi) g^-1 = exp(Ad_g xi)."""
    g = G.exp(a)
    assert np.allclose(g @ G.exp(xi) @ G.inverse(g), G.exp(G.Ad(g) @ xi), atol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors, eta=vectors)
def test_ad_is_the_bracket(G, xi, eta):
    X, Y = G.hat(xi), G.hat(eta)
    assert np.allclose(G.ad(xi) @ eta, G.vee(X @ Y - Y @ X), atol=1e-12)
    assert np.allclose(G.ad_star(xi), G.ad(xi).T)
    assert np.allclose(G.bracket(xi, eta), -G.bracket(eta, xi))


@pytest.mark.parametrize("G", GROUPS)
@given(t=st.floats(-2.0, 2.0), xi=vectors)
def test_Ad_of_exp_is_expm_of_ad(G, t, xi):
    """Ad_{exp(t xi)} = expm(t ad_xi) (notes, section 1)."""
    assert np.allclose(G.Ad(G.exp(t * xi)), scipy.linalg.expm(t * G.ad(xi)), atol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, xi=vectors)
def test_inverse_and_mul_exp(G, a, xi):
    g = G.exp(a)
    assert np.allclose(g @ G.inverse(g), np.eye(3), atol=1e-12)
    assert np.allclose(G.mul_exp(g, xi), g @ G.exp(xi), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
@given(u=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3).map(np.array), v=vectors)
def test_dexpinv_inverts_the_tangent_of_exp(G, u, v):
    """d/ds exp(u + s w)|_0 = exp(u) dexp_{-u}(w): check dexp_{-u}(dexpinv_{-u} v) = v to O(|u|^4)."""
    w = G.dexpinv(-u, v)
    h = 1e-6
    lhs = G.vee(G.inverse(G.exp(u)) @ (G.exp(u + h * w) - G.exp(u - h * w)) / (2 * h))
    assert np.allclose(lhs, v, atol=1e-7 + 1e-2 * np.linalg.norm(u) ** 4 * np.linalg.norm(v))


def test_structure_constants_reproduce_ad():
    rng = np.random.default_rng(0)
    for G in GROUPS:
        C = G.structure_constants()
        x, y = rng.normal(size=(2, 3))
        assert np.allclose(np.einsum("kij,i,j->k", C, x, y), G.bracket(x, y))


def test_se2_ad_matches_example_12():
    """The matrix of ad in Example 12."""
    w, v1, v2 = 0.3, -1.2, 2.5
    assert np.array_equal(SE2.ad([w, v1, v2]), [[0, 0, 0], [v2, 0, -w], [-v1, w, 0]])
