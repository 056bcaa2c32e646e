"""Property tests of the closed-form Lie group maps, over every group of
``releq_gym.lie.GROUPS`` (jaxlie style: a new group is tested without editing this file)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st

from releq_gym.lie import GROUPS as GROUP_REGISTRY
from releq_gym.lie import SE2, SE3, SO3, MatrixLieGroup

GROUPS = list(GROUP_REGISTRY.values())
finite = st.floats(-3.0, 3.0, allow_nan=False)
# coordinate vectors of the largest algebra; each test keeps the first G.dim entries
vectors = st.lists(finite, min_size=6, max_size=6).map(np.array)
# tiny algebra elements, to exercise the small-angle Taylor branches
tiny = st.lists(st.floats(-1e-5, 1e-5), min_size=6, max_size=6).map(np.array)


def _rot(G: type[MatrixLieGroup]) -> int:
    """Number of rotation coordinates; they come first in every group's algebra."""
    r = G.rotation_dim
    return r * (r - 1) // 2


def _principal(G: type[MatrixLieGroup], xi: np.ndarray) -> np.ndarray:
    """Scale xi so that log(exp(xi)) == xi holds (rotation angle below pi)."""
    angle = np.linalg.norm(xi[: _rot(G)])
    return xi if angle < np.pi - 1e-6 else xi * (np.pi - 1e-3) / angle


def test_registry_is_consistent():
    codes = [G.kernel_code for G in GROUPS]
    assert len(set(codes)) == len(codes)
    assert (SO3.kernel_code, SE2.kernel_code, SE3.kernel_code) == (0, 1, 2)
    for name, G in GROUP_REGISTRY.items():
        assert G.name.replace("(", "").replace(")", "") == name
        assert G.hat(np.zeros(G.dim)).shape == (G.matrix_dim, G.matrix_dim)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors)
def test_hat_vee_inverse(G, xi):
    xi = xi[: G.dim]
    assert np.allclose(G.vee(G.hat(xi)), xi, atol=0)
    X = G.hat(xi)
    assert np.allclose(G.hat(G.vee(X)), X, atol=0)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors)
def test_exp_matches_matrix_exponential(G, xi):
    xi = xi[: G.dim]
    assert np.allclose(G.exp(xi), scipy.linalg.expm(G.hat(xi)), atol=1e-12)
    assert G.distance_from_group(G.exp(xi)) < 1e-13


@pytest.mark.parametrize("G", GROUPS)
@given(xi=st.one_of(vectors, tiny))
def test_log_exp_round_trip(G, xi):
    xi = _principal(G, xi[: G.dim])
    assert np.allclose(G.log(G.exp(xi)), xi, atol=1e-10, rtol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=st.one_of(vectors, tiny))
def test_exp_log_round_trip(G, xi):
    xi = xi[: G.dim]
    g = G.exp(xi)
    assert np.allclose(G.exp(G.log(g)), g, atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
@given(direction=vectors, offset=st.floats(0.0, 1e-5))
def test_log_near_pi(G, direction, offset):
    r = _rot(G)
    xi = direction[: G.dim].copy()
    norm = np.linalg.norm(xi[:r])
    if norm < 1e-3:
        return
    xi[:r] *= (np.pi - offset) / norm
    g = G.exp(xi)
    # exp(log g) == g always; log g == xi up to the sign ambiguity at exactly pi
    assert np.allclose(G.exp(G.log(g)), g, atol=1e-8)
    if offset > 1e-7:
        assert np.allclose(G.log(g), xi, atol=1e-6)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, b=vectors, xi=vectors)
def test_Ad_is_a_homomorphism(G, a, b, xi):
    a, b, xi = a[: G.dim], b[: G.dim], xi[: G.dim]
    g, h = G.exp(a), G.exp(b)
    assert np.allclose(G.Ad(g @ h), G.Ad(g) @ G.Ad(h), atol=1e-10)
    assert np.allclose(G.Ad(G.inverse(g)), np.linalg.inv(G.Ad(g)), atol=1e-10)
    assert np.allclose(G.Ad(g) @ xi, G.vee(g @ G.hat(xi) @ G.inverse(g)), atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, xi=vectors)
def test_conjugation_of_exp(G, a, xi):
    """g exp(xi) g^-1 = exp(Ad_g xi)."""
    a, xi = a[: G.dim], xi[: G.dim]
    g = G.exp(a)
    assert np.allclose(g @ G.exp(xi) @ G.inverse(g), G.exp(G.Ad(g) @ xi), atol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors, eta=vectors)
def test_ad_is_the_bracket(G, xi, eta):
    xi, eta = xi[: G.dim], eta[: G.dim]
    X, Y = G.hat(xi), G.hat(eta)
    assert np.allclose(G.ad(xi) @ eta, G.vee(X @ Y - Y @ X), atol=1e-12)
    assert np.allclose(G.ad_star(xi), G.ad(xi).T)
    assert np.allclose(G.bracket(xi, eta), -G.bracket(eta, xi))


@pytest.mark.parametrize("G", GROUPS)
@given(t=st.floats(-2.0, 2.0), xi=vectors)
def test_Ad_of_exp_is_expm_of_ad(G, t, xi):
    """Ad_{exp(t xi)} = expm(t ad_xi)."""
    xi = xi[: G.dim]
    assert np.allclose(G.Ad(G.exp(t * xi)), scipy.linalg.expm(t * G.ad(xi)), atol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, xi=vectors)
def test_inverse_and_mul_exp(G, a, xi):
    a, xi = a[: G.dim], xi[: G.dim]
    g = G.exp(a)
    assert np.allclose(g @ G.inverse(g), np.eye(G.matrix_dim), atol=1e-12)
    assert np.allclose(G.mul_exp(g, xi), g @ G.exp(xi), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
@given(u=st.lists(st.floats(-0.05, 0.05), min_size=6, max_size=6).map(np.array), v=vectors)
def test_dexpinv_inverts_the_tangent_of_exp(G, u, v):
    """d/ds exp(u + s w)|_0 = exp(u) dexp_{-u}(w): check dexp_{-u}(dexpinv_{-u} v) = v to O(|u|^4)."""
    u, v = u[: G.dim], v[: G.dim]
    w = G.dexpinv(-u, v)
    h = 1e-6
    lhs = G.vee(G.inverse(G.exp(u)) @ (G.exp(u + h * w) - G.exp(u - h * w)) / (2 * h))
    assert np.allclose(lhs, v, atol=1e-7 + 1e-2 * np.linalg.norm(u) ** 4 * np.linalg.norm(v))


def test_structure_constants_reproduce_ad():
    rng = np.random.default_rng(0)
    for G in GROUPS:
        C = G.structure_constants()
        x, y = rng.normal(size=(2, G.dim))
        assert np.allclose(np.einsum("kij,i,j->k", C, x, y), G.bracket(x, y))


def test_se2_ad_matches_example_12():
    """The matrix of ad in Example 12."""
    w, v1, v2 = 0.3, -1.2, 2.5
    assert np.array_equal(SE2.ad([w, v1, v2]), [[0, 0, 0], [v2, 0, -w], [-v1, w, 0]])


@pytest.mark.parametrize("G", GROUPS)
@given(xi=vectors, eta=vectors, zeta=vectors)
def test_jacobi_identity(G, xi, eta, zeta):
    x, y, z = xi[: G.dim], eta[: G.dim], zeta[: G.dim]
    br = G.bracket
    total = br(x, br(y, z)) + br(y, br(z, x)) + br(z, br(x, y))
    assert np.allclose(total, 0.0, atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, b=vectors, c=vectors)
def test_group_axioms(G, a, b, c):
    """Closure, associativity, identity and inverse, on products of exponentials."""
    g, h, k = G.exp(a[: G.dim]), G.exp(b[: G.dim]), G.exp(c[: G.dim])
    e = G.identity()
    assert G.distance_from_group(g @ h) < 1e-12
    assert np.allclose((g @ h) @ k, g @ (h @ k), atol=1e-12)
    assert np.allclose(e @ g, g, atol=0) and np.allclose(g @ e, g, atol=0)
    assert np.allclose(G.inverse(g) @ g, e, atol=1e-12)
    assert np.allclose(G.inverse(g @ h), G.inverse(h) @ G.inverse(g), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
@given(a=vectors, noise=st.lists(st.floats(-1e-3, 1e-3), min_size=16, max_size=16))
def test_project_returns_the_nearest_element(G, a, noise):
    k = G.matrix_dim
    g = G.exp(a[: G.dim])
    assert np.allclose(G.project(g), g, atol=1e-12)
    perturbed = g + np.array(noise[: k * k]).reshape(k, k)
    p = G.project(perturbed)
    assert G.distance_from_group(p) < 1e-12
    assert np.abs(p - g).max() < 1e-2


@pytest.mark.parametrize("G", GROUPS)
def test_project_of_a_reflection_is_a_rotation(G):
    g = G.identity()
    g[0, 0] = -1.0
    assert G.distance_from_group(G.project(g)) < 1e-12
    assert G.distance_from_group(g) > 1.0


@pytest.mark.parametrize("G", GROUPS)
def test_check_element_rejects_off_group_matrices(G):
    k = G.matrix_dim
    G.check_element("g", G.identity())
    reflection = G.identity()
    reflection[0, 0] = -1.0
    for bad in (2.0 * np.eye(k), reflection):
        with pytest.raises(ValueError, match="g is not an element of"):
            G.check_element("g", bad)
    with pytest.raises(ValueError, match=r"g must be a \("):
        G.check_element("g", np.eye(k + 1))


@given(
    w=st.lists(finite, min_size=3, max_size=3).map(np.array),
    v=st.lists(finite, min_size=3, max_size=3).map(np.array),
)
def test_se3_exp_is_rotation_and_V_translation(w, v):
    """SE(3)'s defining identity: the rotation block is SO(3)'s exp; omega first in xi."""
    g = SE3.exp(np.concatenate([w, v]))
    assert np.allclose(g[:3, :3], SO3.exp(w), atol=1e-13)
    assert np.allclose(SE3.exp(np.concatenate([np.zeros(3), v]))[:3, 3], v, atol=0)


def test_se3_restricts_to_se2_in_the_plane():
    """SE(2) (omega, v1, v2) embeds in SE(3) as (0, 0, omega, v1, v2, 0)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        w, v1, v2 = rng.normal(size=3) * 2
        g2 = SE2.exp([w, v1, v2])
        g3 = SE3.exp([0, 0, w, v1, v2, 0])
        assert np.allclose(g3[:2, :2], g2[:2, :2], atol=1e-13)
        assert np.allclose(g3[:2, 3], g2[:2, 2], atol=1e-13)
