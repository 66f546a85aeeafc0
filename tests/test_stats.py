"""Bootstrap CI: deterministic per seed, brackets the mean, narrows with more data, ignores NaNs."""

import math

import numpy as np
import pytest
import torch

from sfw_rl.stats import bootstrap_ci


def _sample(n: int, seed: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).normal(2.0, 1.0, size=n)


def test_deterministic_for_a_seed() -> None:
    x = _sample(50)
    assert bootstrap_ci(x, seed=3) == bootstrap_ci(x, seed=3)
    assert bootstrap_ci(x, seed=3)[1:] != bootstrap_ci(x, seed=4)[1:]


def test_interval_contains_the_mean() -> None:
    mean, low, high = bootstrap_ci(_sample(50))
    assert mean == pytest.approx(_sample(50).mean())
    assert low < mean < high


def test_interval_shrinks_with_n() -> None:
    _, low_small, high_small = bootstrap_ci(_sample(20))
    _, low_big, high_big = bootstrap_ci(_sample(2000))
    # the width scales like 1/sqrt(n): a 100x larger sample gives about a 10x narrower interval
    assert (high_big - low_big) < 0.2 * (high_small - low_small)


def test_nans_dropped_and_tensor_input() -> None:
    x = _sample(30)
    with_nans = torch.tensor(np.concatenate([x[:10], [math.nan], x[10:], [math.nan]]))
    assert bootstrap_ci(with_nans) == bootstrap_ci(x)


def test_degenerate_inputs() -> None:
    assert all(math.isnan(v) for v in bootstrap_ci([math.nan, math.nan]))
    assert bootstrap_ci([0.7]) == (0.7, 0.7, 0.7)
    with pytest.raises(ValueError):
        bootstrap_ci([1.0, 2.0], alpha=0.0)


def test_stratified_bootstrap_matches_mean_of_group_means_and_brackets_it():
    from sfw_rl.stats import stratified_bootstrap_ci

    groups = [np.array([1.0, 1.0, 0.0, 1.0]), np.array([0.0, 0.0]), np.array([np.nan]), np.array([5.0, 7.0])]
    mean, lo, hi = stratified_bootstrap_ci(groups, n_boot=500, seed=3)
    assert mean == pytest.approx((0.75 + 0.0 + 6.0) / 3)
    assert lo <= mean <= hi
    assert stratified_bootstrap_ci(groups, n_boot=500, seed=3) == (mean, lo, hi)
