"""Base class of the matrix Lie groups used by releq_gym.

Every group is a namespace of static maps between the group (as ``(k, k)`` matrices) and its Lie
algebra (as coordinate vectors of length ``dim``). Conventions follow the paper (Nordkvist & Bullo,
Section II) and are written out in ``docs/design.md``:

* ``ad(xi) @ eta == vee(hat(xi) @ hat(eta) - hat(eta) @ hat(xi))`` (the bracket ``[xi, eta]``);
* ``ad_star(xi) == ad(xi).T`` (dual basis);
* ``Ad(g) @ xi == vee(g @ hat(xi) @ inverse(g))`` and ``g @ exp(xi) @ inverse(g) == exp(Ad(g) @ xi)``.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

Array = np.ndarray


class MatrixLieGroup(abc.ABC):
    """A matrix Lie group with closed-form ``exp`` and ``log``.

    Subclasses are used as namespaces (``SO3.exp(w)``); they are never instantiated.
    """

    #: Dimension of the Lie algebra (the length of a coordinate vector ``xi``).
    dim: ClassVar[int]
    #: Size of the square matrices representing group elements.
    matrix_dim: ClassVar[int]
    #: Short name, used in error messages and reprs.
    name: ClassVar[str]
    #: Size of the rotation block (the leading ``rotation_dim x rotation_dim`` block of ``g``).
    rotation_dim: ClassVar[int]
    #: Integer that selects this group's closed forms in compiled kernels (one per group).
    kernel_code: ClassVar[int]

    @classmethod
    @abc.abstractmethod
    def hat(cls, xi: ArrayLike) -> Array:
        """Coordinates -> Lie algebra matrix. Inverse of :meth:`vee`."""

    @classmethod
    @abc.abstractmethod
    def vee(cls, X: ArrayLike) -> Array:
        """Lie algebra matrix -> coordinates. Inverse of :meth:`hat`."""

    @classmethod
    @abc.abstractmethod
    def exp(cls, xi: ArrayLike) -> Array:
        """Exponential map, closed form: ``exp(xi) == scipy.linalg.expm(hat(xi))``."""

    @classmethod
    @abc.abstractmethod
    def log(cls, g: ArrayLike) -> Array:
        """Logarithm, the inverse of :meth:`exp` on its principal domain: ``exp(log(g)) == g``."""

    @classmethod
    @abc.abstractmethod
    def Ad(cls, g: ArrayLike) -> Array:
        """Adjoint representation: ``Ad(g) @ xi == vee(g hat(xi) g^-1)``."""

    @classmethod
    @abc.abstractmethod
    def ad(cls, xi: ArrayLike) -> Array:
        """Adjoint of the algebra: ``ad(xi) @ eta == [xi, eta]``."""

    @classmethod
    @abc.abstractmethod
    def inverse(cls, g: ArrayLike) -> Array:
        """Group inverse (closed form): ``g @ inverse(g) == identity()``."""

    @classmethod
    def coordinates(cls, xi: object, name: str = "xi") -> Array:
        """``xi`` as a float vector of length ``dim``; ``ValueError`` naming ``name`` otherwise."""
        array = np.asarray(xi, dtype=float)
        if array.shape != (cls.dim,):
            raise ValueError(
                f"{name} must be a vector of {cls.dim} Lie algebra coordinates for {cls.name}, "
                f"got shape {array.shape}"
            )
        return array

    @classmethod
    def matrix(cls, g: object, name: str = "g") -> Array:
        """``g`` as a float ``(k, k)`` matrix; ``ValueError`` naming ``name`` otherwise."""
        array = np.asarray(g, dtype=float)
        if array.shape != (cls.matrix_dim, cls.matrix_dim):
            k = cls.matrix_dim
            raise ValueError(
                f"{name} must be a ({k}, {k}) matrix for {cls.name}, got shape {array.shape}"
            )
        return array

    @classmethod
    def identity(cls) -> Array:
        """The identity element."""
        return np.eye(cls.matrix_dim)

    @classmethod
    def mul_exp(cls, g: ArrayLike, xi: ArrayLike) -> Array:
        """``g @ exp(xi)``; groups may override it with an exact composition rule."""
        return np.asarray(g, dtype=float) @ cls.exp(xi)

    @classmethod
    def ad_star(cls, xi: ArrayLike) -> Array:
        """Coadjoint operator ``ad*_xi`` as a matrix in the dual basis: ``ad(xi).T``."""
        return cls.ad(xi).T

    @classmethod
    def bracket(cls, xi: ArrayLike, eta: ArrayLike) -> Array:
        """Lie bracket ``[xi, eta] == ad(xi) @ eta``."""
        return cls.ad(xi) @ np.asarray(eta, dtype=float)

    @classmethod
    def dexpinv(cls, u: ArrayLike, v: ArrayLike) -> Array:
        """Inverse of the trivialised tangent of exp, truncated after third order.

        ``dexp_u^{-1} v = v - 1/2 [u, v] + 1/12 [u, [u, v]] + O(|u|^4 |v|)``; enough for a
        fourth-order Runge-Kutta-Munthe-Kaas method (Iserles et al., Acta Numerica 2000, sec. 5).
        """
        ad_u = cls.ad(u)
        v = np.asarray(v, dtype=float)
        w = ad_u @ v
        return v - 0.5 * w + (ad_u @ w) / 12.0

    @classmethod
    def structure_constants(cls) -> Array:
        """``C[k, i, j]`` with ``[x, y]_k == sum_ij C[k, i, j] x_i y_j`` (used by compiled kernels)."""
        n = cls.dim
        C = np.zeros((n, n, n))
        eye = np.eye(n)
        for i in range(n):
            C[:, i, :] = cls.ad(eye[i])
        return C

    @classmethod
    def distance_from_group(cls, g: ArrayLike) -> float:
        """How far a matrix is from the group (0 for an exact element); see subclasses."""
        raise NotImplementedError

    @classmethod
    def check_element(cls, name: str, g: object, tol: float = 1e-6) -> Array:
        """A float copy of ``g`` after checking it is a group element.

        Raises ``ValueError`` naming ``name`` unless ``g`` is a finite ``(k, k)`` matrix with
        :meth:`distance_from_group` at most ``tol`` (e.g. ``2 I`` or a reflection is rejected);
        :meth:`project` gives the nearest element of a matrix that drifted off by rounding.
        """
        k = cls.matrix_dim
        try:
            array = np.array(g, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} must be a ({k}, {k}) matrix of {cls.name}, got {g!r}"
            ) from None
        if array.shape != (k, k):
            raise ValueError(
                f"{name} must be a ({k}, {k}) matrix of {cls.name}, got shape {array.shape}"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite, got {array.tolist()}")
        distance = cls.distance_from_group(array)
        if not distance <= tol:
            raise ValueError(
                f"{name} is not an element of {cls.name}: distance from the group "
                f"{distance:.3e} > tol = {tol:g} (rotation block not orthogonal with det 1, or "
                f"last row not (0, ..., 0, 1)); {cls.name}.project({name}) is the nearest element"
            )
        return array

    @classmethod
    def project(cls, g: ArrayLike) -> Array:
        """The nearest group element: the rotation block replaced by its polar factor.

        For a matrix group of rigid motions (``SO(n)`` or ``SE(n)`` in homogeneous form) the
        rotation block ``R`` (the leading ``r x r`` block) is replaced by ``U V^T`` from its SVD
        ``R = U S V^T`` (the orthogonal matrix nearest ``R`` in the Frobenius norm), with the sign
        of the last singular direction flipped when ``det(U V^T) < 0``; the translation column is
        kept and the last row is reset to ``(0, ..., 0, 1)``. ``project(g) == g`` for a group
        element, to rounding.
        """
        g = np.array(g, dtype=float)
        k = cls.matrix_dim
        if g.shape != (k, k):
            raise ValueError(f"g must be a ({k}, {k}) matrix for {cls.name}, got shape {g.shape}")
        r = cls.rotation_dim
        U, _, Vt = np.linalg.svd(g[:r, :r])
        if np.linalg.det(U @ Vt) < 0.0:
            U[:, -1] = -U[:, -1]
        g[:r, :r] = U @ Vt
        if r < k:
            g[r, :] = 0.0
            g[r, r] = 1.0
        return g
