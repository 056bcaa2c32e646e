"""Closed-form matrix exponentials ``e^{tau X}`` and their trigonometric integrals.

The controls of Propositions 7 and 8 and the integrals of Definition 4 and of (5), (6) involve
``e^{sigma A_re t}``, ``Ad_{exp(s sigma xi_re)} = e^{s sigma ad_{xi_re}}``, ``e^{sigma Q t}`` and
``e^{-sigma M t}`` at many times ``t`` and for every speed ``sigma``. Calling
``scipy.linalg.expm`` at every time costs milliseconds per primitive; instead each matrix ``X`` is
decomposed *once* (per system) into its spectral projectors,

    e^{tau X} = sum_c e^{tau lambda_c} sum_{p < k_c} tau^p (X - lambda_c I)^p P_c / p!,

where ``lambda_c`` are the distinct eigenvalues (clustered to a tolerance), ``k_c`` their algebraic
multiplicities and ``P_c`` the projectors onto the generalised eigenspaces. This is exact for
defective matrices too (the planar body's ``A_re = ad_{xi_re}`` and ``Q`` are nilpotent, so
an eigendecomposition alone would fail). Evaluating at an array of ``tau`` is a single
``(T, K) @ (K, n*n)`` product, and the integrals ``int_0^T e^{kappa s X} sin(nu s) ds`` (and the
cosine and the time-reversed forms) reduce to the scalar moments ``int_0^T s^p e^{a s} ds``,
which have closed forms (:func:`exponential_moments`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .._numba import nb

Array = np.ndarray


_SERIES_TERMS = 26
_SERIES_K = np.arange(_SERIES_TERMS)
_FACTORIALS = np.array([math.factorial(k) for k in range(_SERIES_TERMS)], dtype=float)


def exponential_moments(a: Array, T: float, p_max: int) -> Array:
    """``I_p(a) = int_0^T s^p e^{a s} ds`` for ``p = 0..p_max`` and every complex ``a``.

    For ``|a T| < 1`` the power series ``T^{p+1} sum_k (aT)^k / (k! (p + k + 1))`` is used (it
    covers ``a = 0``, where ``I_p = T^{p+1}/(p+1)``); otherwise the recursion
    ``I_0 = (e^{aT} - 1)/a``, ``I_p = (T^p e^{aT} - p I_{p-1})/a``, which loses at most a factor
    ``p!`` of relative accuracy for ``|aT| >= 1``.

    Args:
        a: complex array of exponents (any shape).
        T: upper limit of integration.
        p_max: highest power.

    Returns:
        Complex array of shape ``(p_max + 1,) + a.shape``.
    """
    a = np.asarray(a, dtype=complex)
    z = a * T
    small = np.abs(z) < 1.0
    if p_max == 0 and not small.any():
        return ((np.exp(z) - 1.0) / a)[None]
    out = np.empty((p_max + 1,) + a.shape, dtype=complex)
    large = ~small
    if large.any():
        al = a[large]
        e = np.exp(z[large])
        rec = (e - 1.0) / al
        out[0][large] = rec
        for p in range(1, p_max + 1):
            rec = (T**p * e - p * rec) / al
            out[p][large] = rec
    if small.any():
        powers = z[small][:, None] ** _SERIES_K  # (S, k)
        orders = np.arange(p_max + 1)
        coefficients = 1.0 / (_FACTORIALS[:, None] * (orders[None, :] + _SERIES_K[:, None] + 1))
        values = (powers @ coefficients) * T ** (orders + 1.0)  # (S, p)
        for q in range(p_max + 1):
            out[q][small] = values[:, q]
    return out


@nb.njit(cache=True, nogil=True)
def _moment(a: complex, T: float, p: int) -> complex:  # pragma: no cover - compiled
    """``int_0^T s^p e^{a s} ds`` (scalar twin of :func:`exponential_moments`)."""
    z = a * T
    if abs(z) < 1.0:
        term = 1.0 + 0.0j
        total = 0.0j
        for k in range(26):
            total += term / (p + k + 1)
            term = term * z / (k + 1)
        return T ** (p + 1) * total
    e = np.exp(z)
    rec = (e - 1.0) / a
    for q in range(1, p + 1):
        rec = (T**q * e - q * rec) / a
    return rec


@nb.njit(cache=True, nogil=True)
def _trig_integral_kernel(lam, power, C, kappa, T, nu, sine, reverse):  # pragma: no cover
    """Compiled body of :meth:`SpectralExponential.trig_integral`: ``(F, k*k)`` real."""
    F = nu.shape[0]
    K = lam.shape[0]
    out = np.zeros((F, C.shape[1]))
    for f in range(F):
        for j in range(K):
            total = 0.0j
            for sign in (1.0, -1.0):
                if sine:
                    weight = sign / 2j
                else:
                    weight = 0.5 + 0.0j
                w = 1j * sign * nu[f]
                if reverse:
                    value = np.exp(w * T) * _moment(kappa * lam[j] - w, T, power[j])
                else:
                    value = _moment(kappa * lam[j] + w, T, power[j])
                total += weight * value
            total *= kappa ** power[j]
            for c in range(C.shape[1]):
                out[f, c] += (total * C[j, c]).real
    return out


_SIGNS = np.array([1.0, -1.0])[:, None, None]
_SIN_WEIGHTS = np.array([1.0 / 2j, -1.0 / 2j])[:, None, None]
_COS_WEIGHTS = np.array([0.5, 0.5], dtype=complex)[:, None, None]


class SpectralExponential:
    """``tau -> e^{tau X}`` for a fixed real square matrix ``X``, exact and vectorised.

    Args:
        X: real ``(k, k)`` matrix.
        cluster_tol: eigenvalues closer than ``cluster_tol * max(1, |X|)`` are treated as one
            (repeated) eigenvalue with a nilpotent part. The decomposition is checked against
            ``scipy.linalg.expm`` at ``tau = +-1`` once; if that check fails the tolerance is
            widened (``1e-8``, ``1e-6``, ``1e-4``, ``1e-2``).

    Raises:
        ValueError: if ``X`` is not a finite square matrix or no tolerance reproduces ``expm``.
    """

    def __init__(self, X: Array, cluster_tol: float = 1e-8) -> None:
        X = np.array(X, dtype=float)
        if X.ndim != 2 or X.shape[0] != X.shape[1] or not np.all(np.isfinite(X)):
            raise ValueError(f"X must be a finite square matrix, got shape {X.shape}")
        self.X = X
        self.size = X.shape[0]
        reference = {s: scipy.linalg.expm(s * X) for s in (1.0, -1.0)}
        last_error = np.inf
        for tol in sorted({cluster_tol, 1e-8, 1e-6, 1e-4, 1e-2}):
            if tol < cluster_tol:
                continue
            self._decompose(tol)
            last_error = max(
                float(np.abs(self(np.array([s]))[0] - ref).max())
                / max(1.0, float(np.abs(ref).max()))
                for s, ref in reference.items()
            )
            if last_error < 1e-10:
                self.cluster_tol = tol
                return
        raise ValueError(
            f"could not decompose X = {X.tolist()} into spectral projectors (error {last_error:.2e})"
        )

    def _decompose(self, tol: float) -> None:
        X, k = self.X, self.size
        eigenvalues = np.linalg.eigvals(X)
        scale = max(1.0, float(np.linalg.norm(X, 2)))
        clusters: list[list[complex]] = []
        for lam in eigenvalues:
            for cluster in clusters:
                if abs(lam - np.mean(cluster)) <= tol * scale:
                    cluster.append(lam)
                    break
            else:
                clusters.append([lam])
        centres = [complex(np.mean(c)) for c in clusters]
        sizes = [len(c) for c in clusters]
        bases = []
        for mu, size in zip(centres, sizes):
            shifted = X - mu * np.eye(k)
            power = np.linalg.matrix_power(shifted, size)
            _, _, vh = np.linalg.svd(power)
            bases.append(vh[-size:].conj().T)
        W = np.hstack(bases)
        Winv = np.linalg.inv(W)
        lambdas, powers, mats = [], [], []
        col = 0
        for mu, size, basis in zip(centres, sizes, bases):
            P = basis @ Winv[col : col + size]
            col += size
            shifted = X - mu * np.eye(k)
            Np = P.copy()
            for p in range(size):
                lambdas.append(mu)
                powers.append(p)
                mats.append(Np / math.factorial(p))
                Np = shifted @ Np
        self.eigenvalues = np.array(centres)
        self._lambda = np.array(lambdas, dtype=complex)
        self._power = np.array(powers, dtype=int)
        self._C = np.array(mats, dtype=complex).reshape(len(mats), k * k)
        self._p_max = int(self._power.max())
        self._power_f = self._power.astype(float)[None, :]
        # real fast path when every eigenvalue is real
        self._real = bool(np.all(np.abs(self._lambda.imag) == 0.0)) and bool(
            np.all(np.abs(self._C.imag) < 1e-300 + 1e-14 * max(1.0, np.abs(self._C).max()))
        )
        if self._real:
            self._lambda_r = self._lambda.real.copy()
            self._C_r = self._C.real.copy()

    def __call__(self, tau: Array) -> Array:
        """``e^{tau X}`` for every entry of the 1-D array ``tau``: shape ``(len(tau), k, k)``."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        k = self.size
        if self._real:
            coeff = np.exp(np.multiply.outer(tau, self._lambda_r)) * tau[:, None] ** self._power
            return (coeff @ self._C_r).reshape(tau.shape[0], k, k)
        coeff = np.exp(np.multiply.outer(tau, self._lambda)) * tau[:, None] ** self._power
        return (coeff @ self._C).real.reshape(tau.shape[0], k, k)

    def single(self, tau: float) -> Array:
        """``e^{tau X}`` for one scalar ``tau``: shape ``(k, k)``."""
        return self(np.array([float(tau)]))[0]

    def trig_integral(
        self,
        kappa: float,
        T: float,
        nu: Array,
        kind: str = "sin",
        reverse: bool = False,
        compiled: bool = True,
    ) -> Array:
        """Closed form of ``int_0^T e^{kappa s X} trig(nu s) ds`` (or ``e^{kappa (T - s) X}``).

        Args:
            kappa: scalar multiplying ``X`` (e.g. ``sigma``).
            T: the upper limit (``2 pi`` in the paper).
            nu: 1-D array of angular frequencies.
            kind: ``"sin"`` or ``"cos"``.
            reverse: use ``e^{kappa (T - s) X}`` (the kernel of ``bar f^sigma(T)``, Section II).
            compiled: use the numba kernel (same formulas, scalar loops); ``False`` runs the
                vectorised NumPy version (:func:`exponential_moments`).

        Returns:
            Array of shape ``(len(nu), k, k)``.
        """
        if kind not in ("sin", "cos"):
            raise ValueError(f"kind must be 'sin' or 'cos', got {kind!r}")
        nu = np.atleast_1d(np.asarray(nu, dtype=float))
        if compiled:
            out = _trig_integral_kernel(
                self._lambda,
                self._power,
                self._C,
                float(kappa),
                float(T),
                nu,
                kind == "sin",
                reverse,
            )
            return out.reshape(nu.shape[0], self.size, self.size)
        lam = kappa * self._lambda  # (K,)
        # trig(nu s) = w_+ e^{i nu s} + w_- e^{-i nu s}
        weights = _SIN_WEIGHTS if kind == "sin" else _COS_WEIGHTS  # (2, 1, 1)
        signed = _SIGNS * nu[None, :, None]  # (2, F, 1)
        if reverse:
            # int e^{lam (T - s)} (T - s)^p e^{i sign nu s} ds = e^{i sign nu T} I_p(lam - i sign nu)
            a = lam[None, None, :] - 1j * signed
            weights = weights * np.exp(1j * T * signed)
        else:
            a = lam[None, None, :] + 1j * signed
        moments = exponential_moments(a, T, self._p_max)  # (p, 2, F, K)
        if self._p_max == 0:
            picked = moments[0]
        else:
            picked = np.take_along_axis(moments, self._power[None, None, None, :], axis=0)[0]
        total = (weights * picked).sum(axis=0)
        if self._p_max > 0:
            total = total * kappa**self._power_f
        k = self.size
        return (total @ self._C).real.reshape(nu.shape[0], k, k)
