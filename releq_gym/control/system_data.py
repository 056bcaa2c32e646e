"""Per-system constants of Sections III-IV, computed once and cached.

``A_re``, ``ad_{xi_re}``, ``Q`` and ``M`` are decomposed once into spectral projectors
(:class:`~releq_gym.control.matrix_exponential.SpectralExponential`), so that
``e^{sigma A_re t}``, ``Ad_{exp(s sigma xi_re)} = e^{s sigma ad_{xi_re}}``, ``e^{sigma Q t}`` and
``e^{-sigma M t}`` are closed forms at every ``sigma`` and ``t``; the symmetric products
``<b_j : b_k>`` are tabulated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from ..mechanics import MechanicalSystem
from .matrix_exponential import SpectralExponential

Array = np.ndarray


@dataclass(frozen=True, eq=False)
class SystemData:
    """Cached constants of one :class:`~releq_gym.mechanics.MechanicalSystem`.

    Attributes:
        B: ``[b_1 ... b_m]``.
        A_re: ``A_re eta = -<xi_re : eta>``.
        ad_xi_re: ``ad_{xi_re}``.
        exp_A: spectral form of ``A_re``; ``exp_ad``: of ``ad_{xi_re}``.
        Q, M: ``A_re B = B Q`` (Assumption 1), ``ad_{xi_re} B = B M`` (Assumption 4), or ``None``
            when the assumption fails; ``exp_Q``, ``exp_M`` their spectral forms.
        S: ``(m, m, n)`` with ``S[j, k] = <b_j : b_k>``.
        B_pinv: the pseudoinverse of ``B``; B_max: ``max |B_ij|``.
        basis_inv: the inverse of ``[b_1 .. b_m xi_re]`` (Remark 9; ``None`` unless m = n - 1 and
            the standing assumption holds): ``v = B c + d xi_re`` with ``(c, d) = basis_inv @ v``.
        Phi: ``[B, -<b_j:b_k> (j < k)]``, the matrix of Proposition 7's decomposition of ``eta``;
            ``Phi_pinv`` its pseudoinverse.
    """

    B: Array
    A_re: Array
    ad_xi_re: Array
    exp_A: SpectralExponential
    exp_ad: SpectralExponential
    Q: Array | None
    M: Array | None
    exp_Q: SpectralExponential | None
    exp_M: SpectralExponential | None
    S: Array
    Phi: Array
    Phi_pinv: Array
    B_pinv: Array
    B_max: float
    B_column_norms: Array
    basis_inv: Array | None
    #: per-speed tables of Proposition 7 (Definition 4 and the integrals of (5), (6)), by sigma
    tables: dict = field(default_factory=dict, repr=False)
    verified: set = field(default_factory=set, repr=False)

    @property
    def Q_matrix(self) -> Array:
        """``Q`` (``ValueError`` when Assumption 1 fails and there is none)."""
        return _present(self.Q, "Q", "assumption 1")

    @property
    def M_matrix(self) -> Array:
        """``M`` (``ValueError`` when Assumption 4 fails and there is none)."""
        return _present(self.M, "M", "assumption 4")

    @property
    def exp_Q_form(self) -> SpectralExponential:
        """``exp_Q`` (``ValueError`` when Assumption 1 fails)."""
        return _present(self.exp_Q, "Q", "assumption 1")

    @property
    def exp_M_form(self) -> SpectralExponential:
        """``exp_M`` (``ValueError`` when Assumption 4 fails)."""
        return _present(self.exp_M, "M", "assumption 4")

    @property
    def basis_inverse(self) -> Array:
        """``basis_inv`` (``ValueError`` unless m = n - 1 and the standing assumption holds)."""
        return _present(self.basis_inv, "the basis {b_i, xi_re}", "assumption 5 or standing")

    def require(self, system: MechanicalSystem, names: tuple[str, ...]) -> None:
        """``system.require(*names)`` once per system (the report does not change)."""
        if names not in self.verified:
            system.require(*names)
            self.verified.add(names)


_T = TypeVar("_T")


def _present(value: _T | None, what: str, assumption: str) -> _T:
    if value is None:
        raise ValueError(f"{what} does not exist: {assumption} fails")
    return value


def system_data(system: MechanicalSystem) -> SystemData:
    """The cached :class:`SystemData` of ``system`` (built on first use, kept in the system's own
    cache, :meth:`~releq_gym.mechanics.MechanicalSystem.cached`)."""
    return system.cached("control.system_data", lambda: _build(system))


def _build(system: MechanicalSystem) -> SystemData:
    report = system.assumptions()
    B = np.array(system.B)
    m = system.m
    Q = np.array(system.Q) if report["assumption_1"].holds else None
    M = np.array(system.M) if report["assumption_4"].holds else None
    S = np.array([[system.symmetric_product(B[:, j], B[:, k]) for k in range(m)] for j in range(m)])
    pairs = [(j, k) for j in range(m) for k in range(j + 1, m)]
    Phi = np.column_stack([B] + [-S[j, k] for j, k in pairs])
    data = SystemData(
        B=B,
        A_re=np.array(system.A_re),
        ad_xi_re=np.array(system.ad_xi_re),
        exp_A=SpectralExponential(system.A_re),
        exp_ad=SpectralExponential(system.ad_xi_re),
        Q=Q,
        M=M,
        exp_Q=None if Q is None else SpectralExponential(Q),
        exp_M=None if M is None else SpectralExponential(M),
        S=S,
        Phi=Phi,
        Phi_pinv=np.linalg.pinv(Phi),
        B_pinv=np.linalg.pinv(B),
        B_max=float(np.abs(B).max()),
        B_column_norms=np.sqrt((B * B).sum(axis=0)),
        basis_inv=(
            np.linalg.inv(np.column_stack([B, system.xi_re]))
            if report.holds("assumption_5", "standing")
            else None
        ),
    )
    return data
