"""Aggregate statistics with bootstrap confidence intervals, as rliable computes them.

Reproduces, with numpy/scipy only, the methods of rliable (Agarwal et al., 2021,
"Deep RL at the edge of the statistical precipice"):

* :func:`iqm` -- the interquartile mean, ``scipy.stats.trim_mean(x, 0.25)`` over all scores
  pooled (rliable's ``aggregate_iqm``: the top and bottom ``floor(n/4)`` scores are dropped).
* :func:`stratified_bootstrap_ci` -- rliable's ``StratifiedBootstrap``: scores are a
  ``(runs, tasks)`` array (or one array per task, of any lengths); each bootstrap replicate
  resamples runs with replacement **within each task** and recomputes the statistic; the
  interval is the percentile interval of the replicates (rliable's default ``method="percentile"``,
  95%). rliable's default is 50,000 replicates; we use the same unless told otherwise.

The *unit* of resampling is what the caller passes: in the benchmark it is the training seed
for trained agents (one score per seed: the mean return over that seed's evaluation episodes)
and the evaluation episode for agents without training seeds (scripted, MPC, zero, random).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as _stats

__all__ = [
    "Interval",
    "iqm",
    "median",
    "stratified_bootstrap_ci",
    "iqm_ci",
    "median_ci",
    "DEFAULT_REPS",
]

#: rliable's default number of bootstrap replicates.
DEFAULT_REPS: int = 50_000

Statistic = Callable[[np.ndarray], np.ndarray]
"""A statistic over the last axis of a ``(replicates, n)`` array, returning ``(replicates,)``."""


@dataclass(frozen=True)
class Interval:
    """A point estimate with a confidence interval.

    Attributes:
        point: The statistic of the data.
        low: Lower end of the interval.
        high: Upper end of the interval.
        n: Number of scores (units) behind it.
    """

    point: float
    low: float
    high: float
    n: int

    def format(self, digits: int = 3) -> str:
        """``point [low, high]`` with ``digits`` significant digits."""

        def f(x: float) -> str:
            if np.isnan(x):
                return "n/a"
            if np.isinf(x):
                return "inf" if x > 0 else "-inf"
            return f"{x:.{digits}g}"

        if np.isnan(self.point):
            return "n/a"
        return f"{f(self.point)} [{f(self.low)}, {f(self.high)}]"


#: Scores of one task (a 1-D sequence) or of several tasks (one sequence per task, the strata).
Scores = np.ndarray | Sequence[float] | Sequence[Sequence[float]]


def _iqm_rows(x: np.ndarray) -> np.ndarray:
    return np.asarray(_stats.trim_mean(x, proportiontocut=0.25, axis=-1), dtype=np.float64)


def _median_rows(x: np.ndarray) -> np.ndarray:
    return np.median(x, axis=-1)


def iqm(scores: np.ndarray | Sequence[float]) -> float:
    """Interquartile mean of all scores pooled (rliable's ``aggregate_iqm``).

    Args:
        scores: Any array of scores.

    Returns:
        ``trim_mean(scores.ravel(), 0.25)``.
    """
    flat = np.asarray(scores, dtype=np.float64).ravel()
    if flat.size == 0:
        return float("nan")
    return float(_iqm_rows(flat[None])[0])


def median(scores: np.ndarray | Sequence[float]) -> float:
    """Median of all scores pooled."""
    flat = np.asarray(scores, dtype=np.float64).ravel()
    return float(np.median(flat)) if flat.size else float("nan")


def _strata(scores: Scores) -> list[np.ndarray]:
    if isinstance(scores, np.ndarray) or (len(scores) > 0 and np.isscalar(scores[0])):
        array = np.asarray(scores, dtype=np.float64)
        if array.ndim == 1:
            return [array]
        if array.ndim != 2:
            raise ValueError("scores must be 1-D, 2-D (runs, tasks) or a list of 1-D arrays")
        return [array[:, j] for j in range(array.shape[1])]
    return [np.asarray(s, dtype=np.float64).ravel() for s in scores]


def _percentiles(values: np.ndarray, low_q: float, high_q: float) -> tuple[float, float]:
    finite = np.all(np.isfinite(values))
    if finite:
        low, high = np.percentile(values, [low_q, high_q])
        return float(low), float(high)
    # infinite replicates (e.g. "never reached the target"): use order statistics, no interpolation
    return (
        float(np.percentile(values, low_q, method="lower")),
        float(np.percentile(values, high_q, method="higher")),
    )


def stratified_bootstrap_ci(
    scores: Scores,
    statistic: Statistic = _iqm_rows,
    reps: int = DEFAULT_REPS,
    confidence: float = 0.95,
    seed: int | None = 0,
    max_elements: int = 20_000_000,
) -> Interval:
    """Point estimate and stratified-bootstrap percentile interval of a statistic.

    Args:
        scores: ``(runs,)``, ``(runs, tasks)``, or a list of per-task arrays (strata).
        statistic: Vectorised statistic over the pooled scores of each replicate (last axis).
        reps: Bootstrap replicates.
        confidence: Interval size.
        seed: Seed of the resampling generator (results are reproducible for a fixed seed).
        max_elements: Replicates are processed in chunks of at most this many numbers.

    Returns:
        The :class:`Interval`; ``nan`` everywhere for empty input.
    """
    strata = [s[~np.isnan(s)] for s in _strata(scores)]
    strata = [s for s in strata if s.size]
    n = int(sum(s.size for s in strata))
    if n == 0:
        nan = float("nan")
        return Interval(nan, nan, nan, 0)
    pooled = np.concatenate(strata)
    point = float(statistic(pooled[None])[0])
    if n == 1:
        return Interval(point, point, point, n)
    rng = np.random.default_rng(seed)
    chunk = max(1, max_elements // n)
    replicates = np.empty(reps, dtype=np.float64)
    for start in range(0, reps, chunk):
        stop = min(reps, start + chunk)
        parts = [s[rng.integers(0, s.size, size=(stop - start, s.size))] for s in strata]
        replicates[start:stop] = statistic(np.concatenate(parts, axis=1))
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = _percentiles(replicates, tail, 100.0 - tail)
    return Interval(point, low, high, n)


def iqm_ci(
    scores: Scores,
    reps: int = DEFAULT_REPS,
    confidence: float = 0.95,
    seed: int | None = 0,
) -> Interval:
    """IQM with its 95% stratified-bootstrap percentile interval (rliable's default)."""
    return stratified_bootstrap_ci(scores, _iqm_rows, reps, confidence, seed)


def median_ci(
    scores: Scores,
    reps: int = DEFAULT_REPS,
    confidence: float = 0.95,
    seed: int | None = 0,
) -> Interval:
    """Median with its stratified-bootstrap percentile interval."""
    return stratified_bootstrap_ci(scores, _median_rows, reps, confidence, seed)
