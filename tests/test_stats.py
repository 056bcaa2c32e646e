"""Statistics of the benchmark tables against known values (rliable's methods)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from experiments.stats import iqm, iqm_ci, median, median_ci, stratified_bootstrap_ci


def test_iqm_known_values() -> None:
    assert iqm(np.arange(1, 9)) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert iqm([1.0, 2.0, 3.0, 100.0]) == pytest.approx(2.5)  # drops 1 and 100
    assert iqm([5.0, 1.0, 3.0, 2.0, 4.0]) == pytest.approx(3.0)  # floor(5/4) = 1 dropped per end
    assert iqm(np.array([[1.0, 2.0], [3.0, 4.0]])) == pytest.approx(2.5)  # pooled over tasks
    assert median([3.0, 1.0, 2.0]) == 2.0


def test_interval_of_constant_and_single_scores() -> None:
    ci = iqm_ci(np.full(7, -2.5), reps=1000)
    assert (ci.point, ci.low, ci.high, ci.n) == (-2.5, -2.5, -2.5, 7)
    one = median_ci([4.0])
    assert (one.point, one.low, one.high) == (4.0, 4.0, 4.0)
    assert np.isnan(iqm_ci([]).point)


def test_two_point_bootstrap_percentiles_are_exact() -> None:
    # resampling [0, 1]: the mean is 0, 0.5 or 1 with probabilities 1/4, 1/2, 1/4
    ci = stratified_bootstrap_ci([0.0, 1.0], statistic=lambda x: x.mean(axis=-1), reps=20_000)
    assert (ci.low, ci.high) == (0.0, 1.0)
    assert ci.point == 0.5


def test_stratification_keeps_every_task() -> None:
    # task A scores are all 0, task B all 1: a stratified replicate always holds three of each,
    # so the IQM never moves; pooled (unstratified) resampling would.
    scores = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    ci = iqm_ci(scores, reps=5000)
    assert ci.point == pytest.approx(0.5)
    assert ci.low == pytest.approx(0.5) and ci.high == pytest.approx(0.5)
    unstratified = iqm_ci(scores.ravel(), reps=5000)
    assert unstratified.low < 0.5 < unstratified.high


def test_strata_of_different_sizes() -> None:
    ci = median_ci([[1.0, 2.0, 3.0], [10.0, 11.0]], reps=2000)
    assert ci.n == 5 and ci.point == 3.0
    assert ci.low <= ci.point <= ci.high


def test_mean_interval_matches_normal_theory() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(3.0, 2.0, size=400)
    ci = stratified_bootstrap_ci(x, statistic=lambda s: s.mean(axis=-1), reps=20_000)
    half = 1.959964 * x.std(ddof=1) / np.sqrt(x.size)
    assert ci.low == pytest.approx(x.mean() - half, abs=0.03)
    assert ci.high == pytest.approx(x.mean() + half, abs=0.03)


def test_median_interval_matches_scipy_percentile_bootstrap() -> None:
    rng = np.random.default_rng(2)
    x = rng.exponential(1.0, size=60)
    ours = median_ci(x, reps=20_000, seed=3)
    ref = sps.bootstrap(
        (x,), np.median, n_resamples=20_000, method="percentile", random_state=4
    ).confidence_interval
    assert ours.low == pytest.approx(ref.low, abs=0.05)
    assert ours.high == pytest.approx(ref.high, abs=0.05)


def test_iqm_interval_is_reproducible_and_ignores_nan() -> None:
    x = np.array([1.0, 2.0, np.nan, 4.0, 8.0, 16.0])
    a, b = iqm_ci(x, reps=3000, seed=7), iqm_ci(x, reps=3000, seed=7)
    assert a == b and a.n == 5
    assert a.low <= a.point <= a.high


def test_infinite_scores_give_order_statistics() -> None:
    # "never reached the target" is +inf: the interval must not become nan
    ci = median_ci([1.0, 2.0, np.inf, np.inf, np.inf], reps=2000)
    assert ci.point == np.inf
    assert ci.low >= 1.0 and ci.high == np.inf
    assert ci.format().endswith("inf]")
