"""The standing assumption and Assumptions 1-5 of Section III/IV, checked numerically."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .system import MechanicalSystem

DESCRIPTIONS = {
    "standing": "xi_re is not in span{b_1..b_m}",
    "assumption_1": "span{b_i} is invariant under A_re (lack of linear controllability)",
    "assumption_2": "span{b_i, <b_i:b_j>} is the whole algebra and <b_i:b_i> in span{b_i} "
    "(nonlinear controllability)",
    "assumption_3": "<xi_re : <b_i:b_j>> in span{b_i} for i != j",
    "assumption_4": "span{b_i} is invariant under ad_{xi_re}",
    "assumption_5": "m = n - 1 control forces",
}


@dataclass(frozen=True)
class AssumptionResult:
    """One assumption: whether it holds and the residual it was judged by."""

    name: str
    holds: bool
    residual: float
    description: str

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
        for name in names:
            result = self[name]
            if not result.holds:
                raise ValueError(
                    f"{self.system_name}: {name.replace('_', ' ')} fails ({result.description}); "
                    f"residual {result.residual:.3e}"
                )

    def __str__(self) -> str:
        return "\n".join(str(r) for r in self.results)


def _distance_from_span(B: np.ndarray, v: np.ndarray) -> float:
    """Relative Euclidean distance of ``v`` from the column span of ``B``."""
    norm = float(np.linalg.norm(v))
    if norm == 0.0:
        return 0.0
    coefficients, *_ = np.linalg.lstsq(B, v, rcond=None)
    return float(np.linalg.norm(B @ coefficients - v)) / norm


def check_assumptions(system: MechanicalSystem) -> AssumptionReport:
    """Evaluate every assumption with a relative residual; ``holds`` compares it to ``system.tol``.

    The residual of a span condition is the relative distance of the vector from the span; that
    of the rank condition in Assumption 2 is the smallest singular value relative to the largest;
    that of the standing assumption is the distance of ``xi_re`` from span{b_i} (it holds when
    this distance is *larger* than the tolerance).
    """
    B, n, m, tol = system.B, system.n, system.m, system.tol
    sp = system.symmetric_product
    pairs = [(i, j) for i in range(m) for j in range(m)]
    results = []

    standing = _distance_from_span(B, system.xi_re)
    results.append(AssumptionResult("standing", standing > tol, standing, DESCRIPTIONS["standing"]))

    _, q_res = system.Q_with_residual()
    results.append(AssumptionResult("assumption_1", q_res <= tol, q_res, DESCRIPTIONS["assumption_1"]))

    vectors = [B[:, i] for i in range(m)] + [sp(B[:, i], B[:, j]) for i, j in pairs if i < j]
    singular = np.linalg.svd(np.column_stack(vectors), compute_uv=False)
    rank_ratio = float(singular[n - 1] / singular[0]) if len(singular) >= n else 0.0
    diagonal = max((_distance_from_span(B, sp(B[:, i], B[:, i])) for i in range(m)), default=0.0)
    holds2 = rank_ratio > tol and diagonal <= tol
    # residual: the diagonal condition's distance, or 1 - s_n/s_1 when the rank condition fails
    a2 = max(diagonal, 0.0 if rank_ratio > tol else 1.0 - rank_ratio)
    results.append(AssumptionResult("assumption_2", bool(holds2), float(a2), DESCRIPTIONS["assumption_2"]))

    a3 = max(
        (_distance_from_span(B, sp(system.xi_re, sp(B[:, i], B[:, j]))) for i, j in pairs if i != j),
        default=0.0,
    )
    results.append(AssumptionResult("assumption_3", a3 <= tol, a3, DESCRIPTIONS["assumption_3"]))

    _, m_res = system.M_with_residual()
    results.append(AssumptionResult("assumption_4", m_res <= tol, m_res, DESCRIPTIONS["assumption_4"]))

    a5 = float(abs(m - (n - 1)))
    results.append(AssumptionResult("assumption_5", a5 == 0.0, a5, DESCRIPTIONS["assumption_5"]))
    return AssumptionReport(tuple(results), system.name)
