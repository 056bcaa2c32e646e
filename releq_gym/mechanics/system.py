"""Simple mechanical control systems on Lie groups, Sigma = (G, I, {f_1, ..., f_m}).

Equation numbers refer to Nordkvist & Bullo, "Control algorithms along relative equilibria of
underactuated Lagrangian systems on Lie groups":

* (1) ``g_dot = g xi``;
* (2) ``I xi_dot = ad*_xi I xi + sum_i f_i u_i``;
* (3) ``xi_dot = -1/2 <xi : xi> + sum_i b_i u_i`` with ``b_i = I^{-1} f_i`` and the symmetric
  product ``<xi : eta> = -I^{-1}(ad*_xi I eta + ad*_eta I xi)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from ..lie import MatrixLieGroup
from .assumptions import AssumptionReport, SystemScale, check_assumptions, system_scale

_V = TypeVar("_V")

Array = np.ndarray


def _solve_right(B: Array, target: Array) -> tuple[Array, float]:
    """Least-squares ``X`` with ``B X = target`` and the relative residual ``|B X - target|``."""
    X, *_ = np.linalg.lstsq(B, target, rcond=None)
    scale = max(1.0, float(np.abs(target).max()))
    return X, float(np.abs(B @ X - target).max()) / scale


@dataclass(frozen=True, eq=False)
class MechanicalSystem:
    """A simple mechanical control system on a matrix Lie group with a chosen relative equilibrium.

    Args:
        group: the configuration group ``G`` (e.g. :class:`~releq_gym.lie.SO3`).
        inertia: the inertia tensor ``I`` as a symmetric positive-definite ``(n, n)`` matrix.
        forces: the body forces ``f_1..f_m`` as the columns of an ``(n, m)`` matrix (dual basis).
        xi_re: the relative equilibrium ``xi_re`` (must satisfy ``<xi_re : xi_re> = 0``).
        name: a label for reprs and error messages.
        tol: relative tolerance of the assumption checks.

    Raises:
        ValueError: for non-finite or mis-shaped data, a non-SPD inertia, or an ``xi_re`` that is
            not a relative equilibrium.
    """

    group: type[MatrixLieGroup]
    inertia: Array
    forces: Array
    xi_re: Array
    name: str = "system"
    tol: float = 1e-9
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.group, type) and issubclass(self.group, MatrixLieGroup)):
            raise TypeError(
                f"group must be a group class of releq_gym.lie (e.g. SO3), got {self.group!r}"
            )
        n = self.group.dim
        arrays = {}
        for label, value in (
            ("inertia", self.inertia),
            ("forces", self.forces),
            ("xi_re", self.xi_re),
        ):
            try:
                arrays[label] = np.array(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{label} must be an array of numbers, got {value!r}") from None
        inertia, forces, xi_re = arrays["inertia"], arrays["forces"], arrays["xi_re"]
        if forces.ndim == 1:
            forces = forces[:, None]
        if inertia.shape != (n, n):
            raise ValueError(
                f"inertia must be ({n}, {n}) for {self.group.name}, got {inertia.shape}"
            )
        if forces.ndim != 2 or forces.shape[0] != n or forces.shape[1] < 1:
            raise ValueError(f"forces must be ({n}, m) with m >= 1, got {forces.shape}")
        if xi_re.shape != (n,):
            raise ValueError(f"xi_re must have shape ({n},), got {xi_re.shape}")
        for label, value in (("inertia", inertia), ("forces", forces), ("xi_re", xi_re)):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{label} must be finite, got {value.tolist()}")
        if not isinstance(self.tol, (int, float)) or not 0.0 < float(self.tol) < 1.0:
            raise ValueError(f"tol must be a number in (0, 1), got {self.tol!r}")
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * np.abs(inertia).max()):
            raise ValueError("inertia must be symmetric")
        if np.linalg.eigvalsh(inertia).min() <= 0:
            raise ValueError("inertia must be positive definite (all principal inertias > 0)")
        if not np.any(forces):
            raise ValueError("forces must not all be zero")
        if not np.any(xi_re):
            raise ValueError("xi_re must be nonzero")
        for label, value in (("inertia", inertia), ("forces", forces), ("xi_re", xi_re)):
            value.setflags(write=False)
            object.__setattr__(self, label, value)
        residual = self.relative_equilibrium_residual(xi_re)
        threshold = self.scale.zero_tolerance(self.tol)
        if residual > threshold:
            raise ValueError(
                f"xi_re = {xi_re.tolist()} is not a relative equilibrium: "
                f"|<xi_re : xi_re>| is {residual:.3e} of its scale K |xi_re|_I^2 "
                f"> tol = {threshold:.1e}"
            )

    # ------------------------------------------------------------------ sizes and matrices
    @property
    def n(self) -> int:
        """Dimension of the group."""
        return self.group.dim

    @property
    def m(self) -> int:
        """Number of control forces."""
        return int(self.forces.shape[1])

    def cached(self, key: str, fn: Callable[[], _V]) -> _V:
        """``fn()``, computed once per system and kept under ``key`` (arrays made read-only).

        The one cache of per-system constants: the system's own matrices here, and the
        constants of other layers (e.g. :func:`releq_gym.control.system_data.system_data`) under
        their own keys.
        """
        if key not in self._cache:
            value = fn()
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            self._cache[key] = value
        return self._cache[key]

    @property
    def scale(self) -> SystemScale:
        """The frame-independent yardsticks the assumption checks use (kinetic-energy norm, ``K``)."""
        return self.cached("scale", lambda: system_scale(self.group, self.inertia))

    @property
    def inertia_inv(self) -> Array:
        """``I^{-1}``."""
        return self.cached("Iinv", lambda: np.linalg.inv(self.inertia))

    @property
    def B(self) -> Array:
        """``B = [b_1 ... b_m]`` with ``b_i = I^{-1} f_i`` (Section III)."""
        return self.cached("B", lambda: self.inertia_inv @ self.forces)

    def b(self, i: int) -> Array:
        """``b_i = I^{-1} f_i`` (1-based index as in the paper)."""
        if not 1 <= i <= self.m:
            raise IndexError(f"b_i exists for i in 1..{self.m}, got {i}")
        return self.B[:, i - 1].copy()

    # ------------------------------------------------------------------ the dynamics
    def symmetric_product(self, xi: Array, eta: Array) -> Array:
        """``<xi : eta> = -I^{-1}(ad*_xi I eta + ad*_eta I xi)`` (Section II)."""
        G, I = self.group, self.inertia
        xi = np.asarray(xi, dtype=float)
        eta = np.asarray(eta, dtype=float)
        return -self.inertia_inv @ (G.ad_star(xi) @ (I @ eta) + G.ad_star(eta) @ (I @ xi))

    def velocity_rhs(self, xi: Array, u: Array | None = None) -> Array:
        """Right-hand side of (3): ``-1/2 <xi : xi> + B u``."""
        xi = np.asarray(xi, dtype=float)
        out = self.inertia_inv @ (self.group.ad_star(xi) @ (self.inertia @ xi))
        if u is not None:
            out = out + self.B @ np.asarray(u, dtype=float)
        return out

    def momentum_rhs(self, xi: Array, u: Array | None = None) -> Array:
        """Right-hand side of (2): ``ad*_xi I xi + sum_i f_i u_i`` (equals ``I xi_dot``)."""
        xi = np.asarray(xi, dtype=float)
        out = self.group.ad_star(xi) @ (self.inertia @ xi)
        if u is not None:
            out = out + self.forces @ np.asarray(u, dtype=float)
        return out

    def dynamics(self, g: Array, xi: Array, u: Array | None = None) -> tuple[Array, Array]:
        """``(g_dot, xi_dot)`` from (1) and (3)."""
        return np.asarray(g) @ self.group.hat(xi), self.velocity_rhs(xi, u)

    def kinetic_energy(self, xi: Array) -> float:
        """``1/2 xi^T I xi``; conserved with zero force."""
        xi = np.asarray(xi, dtype=float)
        return 0.5 * float(xi @ self.inertia @ xi)

    def spatial_momentum(self, g: Array, xi: Array) -> Array:
        """``Ad*_{g^-1} I xi = Ad_{g^-1}^T I xi``; conserved with zero force (left invariance)."""
        G = self.group
        return G.Ad(G.inverse(g)).T @ (self.inertia @ np.asarray(xi, dtype=float))

    # ------------------------------------------------------------------ relative equilibria
    def relative_equilibrium_residual(self, xi: Array) -> float:
        """``|<xi : xi>|_I / (K |xi|_I^2)`` (kinetic-energy norm, scale ``K`` of
        :class:`~releq_gym.mechanics.assumptions.SystemScale`): zero iff ``t -> g0 exp(t xi)``
        solves (1), (3) with ``u = 0``; frame- and scale-independent."""
        xi = np.asarray(xi, dtype=float)
        sc = self.scale
        denominator = sc.K * sc.norm(xi) ** 2
        if denominator == 0.0:
            return 0.0
        return sc.norm(self.symmetric_product(xi, xi)) / denominator

    def is_relative_equilibrium(self, xi: Array) -> bool:
        """The test ``<xi : xi> = 0`` of Section II, to the system's tolerance."""
        return self.relative_equilibrium_residual(xi) <= self.scale.zero_tolerance(self.tol)

    @property
    def A_re(self) -> Array:
        """``A_re eta = -<xi_re : eta>`` as an ``(n, n)`` matrix (Section II)."""

        def build() -> Array:
            eye = np.eye(self.n)
            return np.column_stack([-self.symmetric_product(self.xi_re, e) for e in eye])

        return self.cached("A_re", build)

    @property
    def ad_xi_re(self) -> Array:
        """``ad_{xi_re}`` as a matrix."""
        return self.cached("ad_xi_re", lambda: self.group.ad(self.xi_re))

    def Q_with_residual(self) -> tuple[Array, float]:
        """``Q`` with ``A_re B = B Q`` (Assumption 1), and the relative residual of that equation."""
        return _solve_right(self.B, self.A_re @ self.B)

    def M_with_residual(self) -> tuple[Array, float]:
        """``M`` with ``ad_{xi_re} B = B M`` (Assumption 4), and the relative residual."""
        return _solve_right(self.B, self.ad_xi_re @ self.B)

    @property
    def Q(self) -> Array:
        """``Q`` of Assumption 1 (raises ``ValueError`` if Assumption 1 fails)."""
        self.require("assumption_1")
        return self.cached("Q", lambda: self.Q_with_residual()[0])

    @property
    def M(self) -> Array:
        """``M`` of Assumption 4 (raises ``ValueError`` if Assumption 4 fails)."""
        self.require("assumption_4")
        return self.cached("M", lambda: self.M_with_residual()[0])

    # ------------------------------------------------------------------ the basis {b_i, xi_re}
    @property
    def basis(self) -> Array:
        """``[b_1 ... b_m xi_re]``, a basis of the algebra when ``m = n - 1`` (Remark 9)."""
        self.require("assumption_5", "standing")
        return self.cached("basis", lambda: np.column_stack([self.B, self.xi_re]))

    def split(self, v: Array) -> tuple[Array, float]:
        """``(c, d)`` with ``v = B c + d xi_re`` (Remark 9). ``d`` is the speed along ``xi_re``."""
        coefficients = np.linalg.solve(self.basis, np.asarray(v, dtype=float))
        return coefficients[:-1], float(coefficients[-1])

    def speed(self, xi: Array) -> float:
        """The coefficient of ``xi_re`` when ``xi`` is written in the basis ``{b_1..b_m, xi_re}``."""
        return self.split(xi)[1]

    def P_xi(self, v: Array) -> Array:
        """``P_xi_re(v) = (v . xi_re) xi_re`` in the dot product making ``{b_i, xi_re}`` orthonormal."""
        return self.split(v)[1] * self.xi_re

    def P_B(self, v: Array) -> Array:
        """``P_B = id - P_xi_re`` (Remark 9)."""
        c, _ = self.split(v)
        return self.B @ c

    # ------------------------------------------------------------------ assumptions
    def assumptions(self) -> AssumptionReport:
        """Which of the standing assumption and Assumptions 1-5 hold, with residuals."""
        return self.cached("assumptions", lambda: check_assumptions(self))

    def require(self, *names: str) -> None:
        """Raise ``ValueError`` naming the first of ``names`` that fails (e.g. ``"assumption_2"``)."""
        self.assumptions().require(*names)

    # ------------------------------------------------------------------ change of body frame
    def in_body_frame(self, h: Array, name: str | None = None) -> MechanicalSystem:
        """The same mechanical system written in the body frame moved by ``h`` (a group element).

        With ``A = Ad_h``: ``xi' = A xi``, ``I' = A^-T I A^-1``, ``f' = A^-T f``,
        ``xi_re' = A xi_re``; a trajectory ``(g, xi)`` of this system is the trajectory
        ``(g h^-1, Ad_h xi)`` of the returned one under the same inputs ``u``. Every assumption check
        gives the same verdict and residual in both frames (they are frame-independent).
        """
        G = self.group
        h = G.check_element("h", h)
        A = G.Ad(h)
        A_inv = np.linalg.inv(A)
        inertia = A_inv.T @ self.inertia @ A_inv
        inertia = 0.5 * (inertia + inertia.T)
        return MechanicalSystem(
            G,
            inertia,
            A_inv.T @ self.forces,
            A @ self.xi_re,
            name=name or f"{self.name} (body frame moved)",
            tol=self.tol,
        )

    def __repr__(self) -> str:
        return (
            f"MechanicalSystem(name={self.name!r}, group={self.group.name}, n={self.n}, m={self.m}, "
            f"xi_re={self.xi_re.tolist()})"
        )
