"""The standing assumption and Assumptions 1-5 of Sections III/IV, checked against a system scale.

Every condition of the paper is "a vector lies in span{b_1..b_m}" (or its negation, or a rank
condition). A numerical check needs a norm and a yardstick; both are chosen so that the verdict is
a property of the mechanical system, not of the coordinates it is written in:

* **The norm is the kinetic-energy norm** ``|x|_I = sqrt(x^T I x)``. A change of body frame
  ``xi -> A xi`` with ``A = Ad_h`` maps ``I -> A^-T I A^-1``, ``b_i -> A b_i`` and every symmetric
  product and bracket by ``A`` (``Ad_h`` is a Lie algebra automorphism), and it is an isometry of
  this norm; distances from ``span{b_i}`` are therefore frame-independent. The computation works in
  the coordinates ``y = L^T x`` of a Cholesky factor ``I = L L^T``, where the norm is Euclidean.
* **The yardstick of a product is the size it could have.** With ``K`` the Frobenius norm of the
  bilinear map ``(x, y) -> <x : y>`` in those coordinates (and ``K_ad`` that of the bracket), the
  residual of ``<x : y>`` is ``dist_I(<x : y>, span B) / (K |x|_I |y|_I)``: a product that vanishes
  up to rounding has a residual at rounding level whatever its own size (a vector of norm 1e-17
  is not "100% outside the span"). Residuals are invariant under ``I -> c I``, ``f -> d f``,
  ``xi_re -> s xi_re``.
* **Tolerances.** A "vanishes" condition holds when its residual is at most
  ``max(tol, 100 eps_mach cond(I))`` (rounding in ``I^-1`` scales with the conditioning of ``I``);
  a "does not vanish" condition (the standing assumption, the rank in Assumption 2) holds when its
  residual exceeds ``tol``.

The checks, with ``B = [b_1 .. b_m]``:

* standing: ``dist_I(xi_re, span B) / |xi_re|_I > tol``;
* 1: ``A_re b_i = -<xi_re : b_i>`` in span B;
* 2: the components of the ``<b_i : b_j>`` (all ``i <= j``) I-orthogonal to span B span the
  remaining ``n - m`` dimensions (the ``(n - m)``-th singular value of these components, divided
  by the largest, exceeds ``tol``, and the largest stands out of rounding: relative to its scale
  ``K |b_i|_I |b_j|_I`` it exceeds ``100 eps_mach``), and ``<b_i : b_i>`` is in span B;
* 3: ``<xi_re : <b_i : b_j>>`` in span B for ``i != j`` (scale ``K^2 |xi_re| |b_i| |b_j|``);
* 4: ``ad_{xi_re} b_i = [xi_re, b_i]`` in span B (scale ``K_ad |xi_re| |b_i|``);
* 5: ``m == n - 1``.

A failure names the assumption, the offending product and its size relative to the scale.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..lie import MatrixLieGroup

Array = np.ndarray


class CheckedSystem(Protocol):
    """What :func:`check_assumptions` reads of a system (a
    :class:`~releq_gym.mechanics.MechanicalSystem`)."""

    @property
    def group(self) -> type[MatrixLieGroup]: ...
    @property
    def B(self) -> Array: ...
    @property
    def n(self) -> int: ...
    @property
    def m(self) -> int: ...
    @property
    def tol(self) -> float: ...
    @property
    def xi_re(self) -> Array: ...
    @property
    def name(self) -> str: ...
    @property
    def scale(self) -> SystemScale: ...

    def symmetric_product(self, xi: Array, eta: Array) -> Array: ...


DESCRIPTIONS = {
    "standing": "xi_re is not in span{b_1..b_m}",
    "assumption_1": "span{b_i} is invariant under A_re (lack of linear controllability)",
    "assumption_2": "span{b_i, <b_i:b_j>} is the whole algebra and <b_i:b_i> in span{b_i} "
    "(nonlinear controllability)",
    "assumption_3": "<xi_re : <b_i:b_j>> in span{b_i} for i != j",
    "assumption_4": "span{b_i} is invariant under ad_{xi_re}",
    "assumption_5": "m = n - 1 control forces",
}

#: Factor of ``eps_mach * cond(I)`` in the rounding floor of the "vanishes" conditions.
ROUNDING_FACTOR = 100.0


@dataclass(frozen=True)
class AssumptionResult:
    """One assumption: whether it holds, the relative residual it was judged by, and what it was.

    Attributes:
        name: ``"standing"`` or ``"assumption_<k>"``.
        holds: the verdict.
        residual: the relative residual (distance over scale; ``1 - s_n/s_1``-like for the rank).
        description: the paper's condition in words.
        product: the worst product, e.g. ``"<b_1 : b_2>"`` (empty when not applicable).
        distance: its distance from span{b_i} in the kinetic-energy norm.
        scale: the yardstick the distance was divided by.
        threshold: the tolerance the residual was compared with.
    """

    name: str
    holds: bool
    residual: float
    description: str
    product: str = ""
    distance: float = 0.0
    scale: float = 1.0
    threshold: float = 0.0

    def explain(self) -> str:
        """One sentence: the offending product and its size relative to the scale."""
        if self.name == "assumption_5":
            return f"{self.description}: |m - (n - 1)| = {self.residual:g}"
        what = f"{self.product} " if self.product else ""
        if self.name == "standing":
            return (
                f"{what}is at relative distance {self.residual:.3e} from span{{b_i}} "
                f"(needs > {self.threshold:.1e})"
            )
        if self.name == "assumption_2" and self.product.startswith("rank"):
            return (
                f"{self.product}: the parts of the <b_i : b_j> off span{{b_i}} have relative "
                f"singular value {1.0 - self.residual:.3e} (needs > {self.threshold:.1e}); the "
                f"largest is {self.distance:.3e} of its scale K |b_i|_I |b_j|_I"
            )
        return (
            f"{what}lies off span{{b_i}} by {self.distance:.3e} in the kinetic-energy norm, "
            f"{self.residual:.3e} of its scale {self.scale:.3e} (tolerance {self.threshold:.1e})"
        )

    def __str__(self) -> str:
        mark = "holds" if self.holds else "FAILS"
        return f"{self.name:<13} {mark:<5} residual {self.residual:.2e}  ({self.description})"


@dataclass(frozen=True)
class AssumptionReport:
    """The report of :func:`check_assumptions`; index it by name (``report["assumption_2"]``)."""

    results: tuple[AssumptionResult, ...]
    system_name: str

    def __getitem__(self, name: str) -> AssumptionResult:
        for result in self.results:
            if result.name == name:
                return result
        raise KeyError(f"unknown assumption {name!r}; known: {list(DESCRIPTIONS)}")

    def holds(self, *names: str) -> bool:
        return all(self[name].holds for name in names)

    def require(self, *names: str) -> None:
        """``ValueError`` naming the first of ``names`` that fails, its product and relative size."""
        for name in names:
            result = self[name]
            if not result.holds:
                raise ValueError(
                    f"{self.system_name}: {name.replace('_', ' ')} fails ({result.description}): "
                    f"{result.explain()}"
                )

    def __str__(self) -> str:
        return "\n".join(str(r) for r in self.results)


@dataclass(frozen=True)
class SystemScale:
    """The frame-independent yardsticks of a system (see the module docstring).

    Attributes:
        L: lower Cholesky factor of ``I`` (``I = L L^T``); ``|x|_I = |L^T x|``.
        K: Frobenius norm of ``(y1, y2) -> L^T <L^-T y1 : L^-T y2>``.
        K_ad: Frobenius norm of ``(y1, y2) -> L^T [L^-T y1, L^-T y2]``.
        condition: ``cond(I)``.
    """

    L: Array
    K: float
    K_ad: float
    condition: float

    def norm(self, x: Array) -> float:
        """The kinetic-energy norm ``sqrt(x^T I x)``."""
        return float(np.linalg.norm(self.L.T @ np.asarray(x, dtype=float)))

    def zero_tolerance(self, tol: float) -> float:
        """Threshold of the "vanishes" conditions: ``max(tol, 100 eps_mach cond(I))``."""
        return max(tol, ROUNDING_FACTOR * float(np.finfo(float).eps) * self.condition)


def symmetric_product(
    group: type[MatrixLieGroup], inertia: Array, inertia_inv: Array, x: Array, y: Array
) -> Array:
    """``<x : y> = -I^{-1}(ad*_x I y + ad*_y I x)`` (Section II)."""
    return -inertia_inv @ (group.ad_star(x) @ (inertia @ y) + group.ad_star(y) @ (inertia @ x))


def system_scale(group: type[MatrixLieGroup], inertia: Array) -> SystemScale:
    """The :class:`SystemScale` of ``(group, inertia)``; ``inertia`` must be SPD."""
    inertia = np.asarray(inertia, dtype=float)
    n = inertia.shape[0]
    L = np.linalg.cholesky(inertia)
    Linv_T = np.linalg.inv(L).T  # columns: the I-orthonormal basis vectors in paper coordinates
    inertia_inv = np.linalg.inv(inertia)
    sym = np.zeros((n, n, n))
    br = np.zeros((n, n, n))
    for i in range(n):
        for j in range(n):
            x, y = Linv_T[:, i], Linv_T[:, j]
            sym[:, i, j] = L.T @ symmetric_product(group, inertia, inertia_inv, x, y)
            br[:, i, j] = L.T @ group.bracket(x, y)
    eig = np.linalg.eigvalsh(inertia)
    return SystemScale(
        L=L,
        K=float(np.linalg.norm(sym)),
        K_ad=float(np.linalg.norm(br)),
        condition=float(eig[-1] / eig[0]),
    )


def distance_from_span(scale: SystemScale, B: Array, v: Array) -> float:
    """Distance of ``v`` from the column span of ``B`` in the kinetic-energy norm."""
    Y = scale.L.T @ np.asarray(B, dtype=float)
    y = scale.L.T @ np.asarray(v, dtype=float)
    if Y.size == 0 or not np.any(Y):
        return float(np.linalg.norm(y))
    coefficients, *_ = np.linalg.lstsq(Y, y, rcond=None)
    return float(np.linalg.norm(Y @ coefficients - y))


def _worst(
    scale: SystemScale,
    B: Array,
    items: list[tuple[str, Array, float]],
) -> tuple[str, float, float, float]:
    """``(label, distance, scale, residual)`` of the item farthest (relatively) from span B."""
    best = ("", 0.0, 1.0, 0.0)
    for label, vector, yardstick in items:
        distance = distance_from_span(scale, B, vector)
        residual = distance / yardstick if yardstick > 0.0 else 0.0
        if residual > best[3] or not best[0]:
            best = (label, distance, yardstick, residual)
    return best


def _rank_condition(
    scale: SystemScale,
    B: Array,
    products: dict[tuple[int, int], Array],
    norms: list[float],
    n: int,
    tol: float,
) -> tuple[bool, float, float]:
    """Assumption 2's rank condition: the components of the ``<b_i : b_j>`` I-orthogonal to
    span B span the rest of the algebra.

    Returns ``(holds, residual, size)``: ``size`` is the largest such component relative to its
    scale ``K |b_i|_I |b_j|_I`` (it must stand out of rounding, ``> 100 eps_mach``); ``residual``
    is ``1 - s`` with ``s`` the ``(n - m)``-th singular value of the components divided by the
    largest one (it holds when ``s > tol``).
    """
    m = B.shape[1]
    need = n - m
    if need <= 0:
        return True, 0.0, 1.0
    Y = scale.L.T @ B
    U, sv, _ = np.linalg.svd(Y, full_matrices=False)
    U = U[:, sv > sv[0] * 1e-12] if sv.size else U
    rows = []
    size = 0.0
    for (i, j), v in products.items():
        y = scale.L.T @ v
        r = y - U @ (U.T @ y)
        rows.append(r)
        size = max(size, float(np.linalg.norm(r)) / (scale.K * norms[i] * norms[j]))
    R = np.column_stack(rows) if rows else np.zeros((n, 0))
    top = float(np.linalg.norm(R, 2)) if rows else 0.0
    if top == 0.0 or size <= ROUNDING_FACTOR * float(np.finfo(float).eps):
        return False, 1.0, size
    singular = np.linalg.svd(R / top, compute_uv=False)
    s = float(singular[need - 1]) if singular.size >= need else 0.0
    return s > tol, 1.0 - s, size


def check_assumptions(system: CheckedSystem) -> AssumptionReport:
    """Evaluate the standing assumption and Assumptions 1-5 of ``system`` (see the module docstring)."""
    B, n, m, tol = system.B, system.n, system.m, system.tol
    scale = system.scale
    zero_tol = scale.zero_tolerance(tol)
    sp: Callable[[Array, Array], Array] = system.symmetric_product
    xi_re = system.xi_re
    K, K_ad = scale.K, scale.K_ad
    norms = [scale.norm(B[:, i]) for i in range(m)]
    xi_norm = scale.norm(xi_re)
    results = []

    def span_result(key: str, items: list[tuple[str, Array, float]]) -> AssumptionResult:
        label, distance, yardstick, residual = _worst(scale, B, items)
        return AssumptionResult(
            key,
            residual <= zero_tol,
            residual,
            DESCRIPTIONS[key],
            label,
            distance,
            yardstick,
            zero_tol,
        )

    standing_distance = distance_from_span(scale, B, xi_re)
    standing = standing_distance / xi_norm
    results.append(
        AssumptionResult(
            "standing",
            standing > tol,
            standing,
            DESCRIPTIONS["standing"],
            "xi_re",
            standing_distance,
            xi_norm,
            tol,
        )
    )

    results.append(
        span_result(
            "assumption_1",
            [
                (
                    f"A_re b_{i + 1} = -<xi_re : b_{i + 1}>",
                    sp(xi_re, B[:, i]),
                    K * xi_norm * norms[i],
                )
                for i in range(m)
            ],
        )
    )

    products = {(i, j): sp(B[:, i], B[:, j]) for i in range(m) for j in range(i, m)}
    diagonal = span_result(
        "assumption_2",
        [(f"<b_{i + 1} : b_{i + 1}>", products[i, i], K * norms[i] ** 2) for i in range(m)],
    )
    rank_ok, rank_residual, rank_size = _rank_condition(scale, B, products, norms, n, tol)
    if not rank_ok:
        results.append(
            AssumptionResult(
                "assumption_2",
                False,
                rank_residual,
                DESCRIPTIONS["assumption_2"],
                f"rank of span{{b_i, <b_i:b_j>}} < n = {n}",
                rank_size,
                1.0,
                tol,
            )
        )
    else:
        results.append(diagonal)

    results.append(
        span_result(
            "assumption_3",
            [
                (
                    f"<xi_re : <b_{i + 1} : b_{j + 1}>>",
                    sp(xi_re, products[i, j]),
                    K * K * xi_norm * norms[i] * norms[j],
                )
                for (i, j) in products
                if i != j
            ],
        )
    )

    G = system.group
    results.append(
        span_result(
            "assumption_4",
            [
                (f"ad_xi_re b_{i + 1}", G.bracket(xi_re, B[:, i]), K_ad * xi_norm * norms[i])
                for i in range(m)
            ],
        )
    )

    a5 = float(abs(m - (n - 1)))
    results.append(
        AssumptionResult("assumption_5", a5 == 0.0, a5, DESCRIPTIONS["assumption_5"], "m", a5)
    )
    return AssumptionReport(tuple(results), system.name)
