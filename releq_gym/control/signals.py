"""Analytic control signals: finite sums of ``L e^{kappa X (t + shift)} p(t)`` with trigonometric ``p``.

Every control of Propositions 7 and 8 has this form (Lemma 3 turns a trigonometric ``w`` into
``u = -sigma Q w + w_dot``; the second-order terms carry ``e^{sigma Q (t - 2 pi)}`` or
``e^{-sigma M t}``), so a signal is built once per primitive and then evaluated, vectorised over an
array of times, with exact derivatives (:meth:`AnalyticSignal.derivative`); no finite differences
and no ``expm`` per evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .matrix_exponential import SpectralExponential

Array = np.ndarray


@dataclass(frozen=True)
class TrigSeries:
    """``p(t) = sum_f (S_f sin(nu_f t) + C_f cos(nu_f t))`` with vector coefficients.

    Attributes:
        nu: ``(F,)`` angular frequencies.
        sin: ``(F, m)`` sine coefficients.
        cos: ``(F, m)`` cosine coefficients.
    """

    nu: Array
    sin: Array
    cos: Array

    @staticmethod
    def sines(nu: Array, amplitudes: Array) -> TrigSeries:
        """``sum_f amplitudes[f] sin(nu[f] t)``."""
        amplitudes = np.asarray(amplitudes, dtype=float)
        return TrigSeries(np.asarray(nu, dtype=float), amplitudes, np.zeros_like(amplitudes))

    @property
    def dim(self) -> int:
        return int(self.sin.shape[1])

    def __call__(self, t: Array) -> Array:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        phase = np.multiply.outer(t, self.nu)
        return np.sin(phase) @ self.sin + np.cos(phase) @ self.cos

    def derivative(self) -> TrigSeries:
        """Exact derivative: ``d/dt sin(nu t) = nu cos(nu t)``, ``d/dt cos(nu t) = -nu sin(nu t)``."""
        scale = self.nu[:, None]
        return TrigSeries(self.nu, -scale * self.cos, scale * self.sin)


@dataclass(frozen=True)
class _Term:
    left: Array | None  # (m, m) or None for the identity
    exponential: SpectralExponential | None  # X, or None for e^{0} = I
    kappa: float
    shift: float
    series: TrigSeries


@dataclass(frozen=True)
class AnalyticSignal:
    """A vector signal ``t -> sum_terms L e^{kappa X (t + shift)} p(t)`` in ``R^m``.

    Instances are immutable; ``a + b``, ``L @ a`` (left multiplication by a matrix), ``c * a`` and
    :meth:`derivative` return new signals. Calling the signal on an array ``t`` of shape ``(T,)``
    returns ``(T, m)``; on a scalar it returns ``(m,)``.
    """

    dim: int
    terms: tuple[_Term, ...] = field(default=())

    #: make ``ndarray @ signal`` defer to :meth:`__rmatmul__`
    __array_ufunc__ = None

    @staticmethod
    def zero(dim: int) -> AnalyticSignal:
        return AnalyticSignal(dim, ())

    @staticmethod
    def trig(series: TrigSeries) -> AnalyticSignal:
        """The purely trigonometric signal ``p(t)``."""
        return AnalyticSignal(series.dim, (_Term(None, None, 0.0, 0.0, series),))

    @staticmethod
    def exp_times(
        exponential: SpectralExponential, kappa: float, shift: float, series: TrigSeries
    ) -> AnalyticSignal:
        """``e^{kappa X (t + shift)} p(t)``."""
        return AnalyticSignal(
            series.dim, (_Term(None, exponential, float(kappa), float(shift), series),)
        )

    def __add__(self, other: AnalyticSignal) -> AnalyticSignal:
        if not isinstance(other, AnalyticSignal):
            return NotImplemented
        if other.dim != self.dim:
            raise ValueError(f"cannot add signals of dimension {self.dim} and {other.dim}")
        return AnalyticSignal(self.dim, self.terms + other.terms)

    def __rmatmul__(self, L: Array) -> AnalyticSignal:
        L = np.asarray(L, dtype=float)
        if L.ndim != 2 or L.shape[1] != self.dim:
            raise ValueError(f"left factor must be (k, {self.dim}), got {L.shape}")
        terms = tuple(
            _Term(L if t.left is None else L @ t.left, t.exponential, t.kappa, t.shift, t.series)
            for t in self.terms
        )
        return AnalyticSignal(L.shape[0], terms)

    def __rmul__(self, c: float) -> AnalyticSignal:
        return self.__rmatmul__(float(c) * np.eye(self.dim))

    def derivative(self) -> AnalyticSignal:
        """Exact derivative: ``d/dt L e^{kX(t+s)} p = L (kX) e^{kX(t+s)} p + L e^{kX(t+s)} p_dot``."""
        terms: list[_Term] = []
        for t in self.terms:
            terms.append(_Term(t.left, t.exponential, t.kappa, t.shift, t.series.derivative()))
            if t.exponential is not None and t.kappa != 0.0:
                kX = t.kappa * t.exponential.X
                left = kX if t.left is None else t.left @ kX
                terms.append(_Term(left, t.exponential, t.kappa, t.shift, t.series))
        return AnalyticSignal(self.dim, tuple(terms))

    def simplified(self) -> AnalyticSignal:
        """The same signal with fewer terms (cheaper to evaluate).

        Purely trigonometric terms absorb their left factor into their coefficients and merge into
        one series; terms sharing ``(X, kappa, shift)`` and left factor merge their series.
        """
        trig: list[TrigSeries] = []
        groups: dict[tuple, list[_Term]] = {}
        order: list[tuple] = []
        for t in self.terms:
            if t.exponential is None or t.kappa == 0.0:
                series = t.series
                if t.left is not None:
                    series = TrigSeries(series.nu, series.sin @ t.left.T, series.cos @ t.left.T)
                trig.append(series)
                continue
            key = (
                id(t.exponential),
                t.kappa,
                t.shift,
                None if t.left is None else t.left.tobytes(),
            )
            if key not in groups:
                groups[key] = []
                order.append(key)
            groups[key].append(t)
        terms: list[_Term] = []
        if trig:
            merged = TrigSeries(
                np.concatenate([p.nu for p in trig]),
                np.vstack([p.sin for p in trig]),
                np.vstack([p.cos for p in trig]),
            )
            terms.append(_Term(None, None, 0.0, 0.0, merged))
        for key in order:
            group = groups[key]
            first = group[0]
            merged = TrigSeries(
                np.concatenate([t.series.nu for t in group]),
                np.vstack([t.series.sin for t in group]),
                np.vstack([t.series.cos for t in group]),
            )
            terms.append(_Term(first.left, first.exponential, first.kappa, first.shift, merged))
        return AnalyticSignal(self.dim, tuple(terms))

    def sample(self, grid: SampleGrid) -> Array:
        """The signal at the times of ``grid``, ``(len(grid.t), dim)``: the same numbers as
        ``self(grid.t)``, with the grid's cached ``sin``/``cos`` tables and exponentials."""
        t = grid.t
        out = np.zeros((t.shape[0], self.dim))
        for term in self.terms:
            sines, cosines = grid.trig(term.series.nu)
            p = sines @ term.series.sin + cosines @ term.series.cos  # (T, k)
            if term.exponential is not None and term.kappa != 0.0:
                E = grid.exponential(term.exponential, term.kappa, term.shift)
                p = np.einsum("tij,tj->ti", E, p)
            out += p if term.left is None else p @ term.left.T
        return out

    def __call__(self, t: Array | float) -> Array:
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((t.shape[0], self.dim))
        exponentials: dict[tuple, Array] = {}
        for term in self.terms:
            p = term.series(t)  # (T, k)
            if term.exponential is not None and term.kappa != 0.0:
                key = (id(term.exponential), term.kappa, term.shift)
                E = exponentials.get(key)
                if E is None:
                    E = exponentials[key] = term.exponential(term.kappa * (t + term.shift))
                p = np.einsum("tij,tj->ti", E, p)
            out += p if term.left is None else p @ term.left.T
        return out[0] if scalar else out


class SampleGrid:
    """Fixed sampling times ``t`` for :meth:`AnalyticSignal.sample`, with the quantities that
    depend only on ``t`` cached: ``sin(nu t)``, ``cos(nu t)`` per frequency vector ``nu`` and
    ``e^{kappa X (t + shift)}`` per ``(X, kappa, shift)``.

    For a caller that evaluates many signals at the same times (the scripted agent samples every
    primitive's controls at the midpoints of its steps): the values are computed by the same
    operations as :meth:`AnalyticSignal.__call__` and are bitwise equal to them. Each cache holds
    at most ``max_entries`` items (emptied when full).

    Args:
        t: 1-D array of finite times.
        max_entries: the bound of each cache (``>= 1``).
    """

    def __init__(self, t: Array, max_entries: int = 64) -> None:
        t = np.array(t, dtype=float)
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ValueError(f"t must be a 1-D array of finite times, got shape {t.shape}")
        if isinstance(max_entries, bool) or not isinstance(max_entries, int) or max_entries < 1:
            raise ValueError(f"max_entries must be an integer >= 1, got {max_entries!r}")
        t.setflags(write=False)
        self.t = t
        self.max_entries = max_entries
        self._trig: dict[bytes, tuple[Array, Array]] = {}
        self._exp: dict[tuple[int, str, str], tuple[SpectralExponential, Array]] = {}

    def trig(self, nu: Array) -> tuple[Array, Array]:
        """``(sin(t nu^T), cos(t nu^T))``, each ``(len(t), len(nu))`` (read-only)."""
        nu = np.asarray(nu, dtype=float)
        key = nu.tobytes()
        hit = self._trig.get(key)
        if hit is None:
            phase = np.multiply.outer(self.t, nu)
            hit = (np.sin(phase), np.cos(phase))
            for array in hit:
                array.setflags(write=False)
            if len(self._trig) >= self.max_entries:
                self._trig.clear()
            self._trig[key] = hit
        return hit

    def exponential(self, exponential: SpectralExponential, kappa: float, shift: float) -> Array:
        """``e^{kappa X (t + shift)}`` of ``exponential`` (``X``), ``(len(t), k, k)`` (read-only)."""
        key = (id(exponential), float(kappa).hex(), float(shift).hex())  # exact
        hit = self._exp.get(key)
        if hit is None or hit[0] is not exponential:
            E = exponential(kappa * (self.t + shift))
            E.setflags(write=False)
            if len(self._exp) >= self.max_entries:
                self._exp.clear()
            hit = self._exp[key] = (exponential, E)  # the reference keeps id(exponential) unique
        return hit[1]
