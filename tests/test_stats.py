"""Bootstrap CI: deterministic per seed, brackets the mean, narrows with more data, ignores NaNs."""

import math

import numpy as np
import pytest
import torch

from sfw_rl.results.stats import bootstrap_ci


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
    from sfw_rl.results.stats import stratified_bootstrap_ci

    groups = [np.array([1.0, 1.0, 0.0, 1.0]), np.array([0.0, 0.0]), np.array([np.nan]), np.array([5.0, 7.0])]
    mean, lo, hi = stratified_bootstrap_ci(groups, n_boot=500, seed=3)
    assert mean == pytest.approx((0.75 + 0.0 + 6.0) / 3)
    assert lo <= mean <= hi
    assert stratified_bootstrap_ci(groups, n_boot=500, seed=3) == (mean, lo, hi)


# ------------------------------------------------------------------ against independent computations


def _quantile(sorted_x: np.ndarray, q: float) -> float:
    """The linear-interpolation quantile (numpy's default, Hyndman-Fan type 7), written out."""
    h = (len(sorted_x) - 1) * q
    lo = math.floor(h)
    hi = min(lo + 1, len(sorted_x) - 1)
    return float(sorted_x[lo] + (h - lo) * (sorted_x[hi] - sorted_x[lo]))


def test_interval_is_the_2_5_and_97_5_percent_quantiles_of_resampled_means() -> None:
    x = np.array([0.3, 1.9, 2.2, 0.0, 5.1, 1.4, 3.3, 2.8])
    n_boot = 400
    # every resample draws len(x) indices from default_rng(seed), all resamples at once (row = resample)
    idx = np.random.default_rng(7).integers(0, len(x), size=(n_boot, len(x)))
    means = np.sort(np.array([sum(x[i] for i in row) / len(x) for row in idx]))
    mean, low, high = bootstrap_ci(x, n_boot=n_boot, seed=7)
    assert mean == pytest.approx(sum(x) / len(x))
    assert low == pytest.approx(_quantile(means, 0.025), abs=1e-12)
    assert high == pytest.approx(_quantile(means, 0.975), abs=1e-12)
    assert bootstrap_ci(x, n_boot=n_boot, seed=7, alpha=0.1)[1:] == pytest.approx(
        (_quantile(means, 0.05), _quantile(means, 0.95)), abs=1e-12)


def test_width_matches_the_normal_approximation_of_a_95_percent_interval() -> None:
    # for a large sample the bootstrap distribution of the mean is ~ N(mean, s^2 / n) (s: plug-in std), so the
    # 95% percentile interval is mean +- 1.96 s / sqrt(n); a 90% interval would be 16% narrower (1.645)
    x = np.random.default_rng(11).normal(0.0, 2.0, size=400)
    s = math.sqrt(sum((v - x.mean()) ** 2 for v in x) / len(x))
    half = 1.959964 * s / math.sqrt(len(x))
    mean, low, high = bootstrap_ci(x, n_boot=4000, seed=0)
    assert (high - low) / (2 * half) == pytest.approx(1.0, abs=0.06)
    assert (low + high) / 2 == pytest.approx(mean, abs=0.1 * half)


def test_every_value_is_resampled_including_the_last() -> None:
    # one nonzero value, placed last: the resampled means must sometimes include it (a resample of 5 misses
    # it with probability (4/5)^5 = 0.33), so the interval reaches above zero and averages about 1/5
    x = [0.0, 0.0, 0.0, 0.0, 1.0]
    mean, low, high = bootstrap_ci(x, n_boot=2000, seed=1)
    assert mean == pytest.approx(0.2)
    assert low == 0.0 and high >= 0.6  # P(mean >= 0.6) = P(at least 3 of 5 draws hit it) = 0.058 > 2.5%
    assert bootstrap_ci(x[::-1], n_boot=2000, seed=1)[2] >= 0.6  # and the first value too


def test_stratified_hand_case_constant_groups_of_different_sizes() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    # every resample of a constant group has that constant as its mean, so the mean of group means is
    # always (10 + 0) / 2 = 5: a degenerate interval [5, 5]. Pooling the 10 runs would give mean 1.
    mean, low, high = stratified_bootstrap_ci([[10.0], [0.0] * 9], n_boot=300, seed=2)
    assert (mean, low, high) == pytest.approx((5.0, 5.0, 5.0), abs=1e-12)


def test_stratified_hand_case_one_group_varies() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    # group A constant 2; group B = {0, 1}: its resampled mean is 0, 0.5, 1 with probability 1/4, 1/2, 1/4,
    # widened by sqrt(2 / 1) around 0.5 to 0.5 -+ 0.7071 (plug-in variance 1/8 -> unbiased 1/4), so the mean
    # of group means is 1.25 -+ 0.35355; with 4000 resamples the 2.5% and 97.5% quantiles are those extremes
    mean, low, high = stratified_bootstrap_ci([[2.0, 2.0, 2.0], [0.0, 1.0]], n_boot=4000, seed=5)
    assert mean == pytest.approx(1.25)  # pooled runs would give 7 / 5 = 1.4
    half = math.sqrt(2.0) * 0.5 / 2
    assert (low, high) == pytest.approx((1.25 - half, 1.25 + half), abs=1e-12)


def test_stratified_widening_makes_the_resampled_variance_unbiased() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    # 200 groups of 2 runs drawn from N(0, 1): the mean of group means has variance 1 / (2 * 200) = 1 / 400,
    # so its 95% interval is about -+1.96 / 20 = -+0.098 wide on each side; without the sqrt(2) widening
    # the plug-in bootstrap gives about -+0.069 (sqrt(1/2) of it)
    x = np.random.default_rng(5).normal(0.0, 1.0, size=(200, 2))
    mean, low, high = stratified_bootstrap_ci(list(x), n_boot=4000, seed=1)
    assert (high - low) / 2 == pytest.approx(1.959964 / 20, rel=0.12)


def test_stratified_interval_resamples_within_groups_only() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    # two groups far apart: resampling the pooled runs would mix them and vary the mean of group means by
    # a lot; within groups the spread is that of each group's own mean
    a = np.random.default_rng(3).normal(0.0, 0.1, size=20)
    b = np.random.default_rng(4).normal(100.0, 0.1, size=5)
    n_boot = 500
    rng = np.random.default_rng(9)
    ma = a[rng.integers(0, a.size, size=(n_boot, a.size))].mean(axis=1)  # groups in order, one rng
    mb = b[rng.integers(0, b.size, size=(n_boot, b.size))].mean(axis=1)
    ma = a.mean() + math.sqrt(20 / 19) * (ma - a.mean())  # each widened by sqrt(n / (n - 1))
    mb = b.mean() + math.sqrt(5 / 4) * (mb - b.mean())
    means = np.sort((ma + mb) / 2)
    mean, low, high = stratified_bootstrap_ci([a, b], n_boot=n_boot, seed=9)
    assert mean == pytest.approx((a.mean() + b.mean()) / 2)
    assert (low, high) == pytest.approx((_quantile(means, 0.025), _quantile(means, 0.975)), abs=1e-12)
    assert high - low < 0.2


# ------------------------------------------------------------------ defaults, validation, input types


def test_defaults_are_1000_resamples_seed_0_and_95_percent() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    x = np.random.default_rng(21).exponential(2.0, size=25)  # continuous: resampled means (almost) never tie
    idx = np.random.default_rng(0).integers(0, len(x), size=(1000, len(x)))
    means = np.sort(x[idx].mean(axis=1))
    want = (x.mean(), _quantile(means, 0.025), _quantile(means, 0.975))
    assert bootstrap_ci(x) == pytest.approx(want, abs=1e-12)
    # one group: the plain bootstrap, widened by sqrt(n / (n - 1)) around the mean
    widen = math.sqrt(25 / 24)
    assert stratified_bootstrap_ci([x]) == pytest.approx(
        (x.mean(), x.mean() + widen * (want[1] - x.mean()), x.mean() + widen * (want[2] - x.mean())), abs=1e-12)


@pytest.mark.parametrize("name", ["bootstrap_ci", "stratified_bootstrap_ci"])
def test_argument_checks(name) -> None:
    import sfw_rl.results.stats as stats

    f = getattr(stats, name)
    data = [1.0, 2.0, 4.0] if name == "bootstrap_ci" else [[1.0, 2.0, 4.0]]
    mean, low, high = f(data, n_boot=1)  # one resample is allowed: a degenerate interval
    assert mean == pytest.approx(7 / 3) and low == high
    with pytest.raises(ValueError, match=rf"{name}: n_boot must be >= 1, got 0"):
        f(data, n_boot=0)
    for alpha in (0.0, 1.0, 1.5, -0.1):
        with pytest.raises(ValueError, match=rf"{name}: alpha must be in \(0, 1\), got {alpha}"):
            f(data, alpha=alpha)


def test_float32_and_grad_inputs_are_computed_in_double() -> None:
    from sfw_rl.results.stats import stratified_bootstrap_ci

    x32 = np.array([0.1, 0.7, 0.3, 1e4, 2.2, 0.9], dtype=np.float32)
    as64 = [float(v) for v in x32]
    assert bootstrap_ci(x32, n_boot=300, seed=4) == bootstrap_ci(as64, n_boot=300, seed=4)
    assert stratified_bootstrap_ci([x32, x32[:3]], n_boot=300, seed=4) == \
        stratified_bootstrap_ci([as64, as64[:3]], n_boot=300, seed=4)
    t = torch.tensor(as64, dtype=torch.float32, requires_grad=True)  # e.g. straight from a network's output
    assert bootstrap_ci(t, n_boot=300, seed=4) == bootstrap_ci(x32, n_boot=300, seed=4)
    assert stratified_bootstrap_ci([t], n_boot=300, seed=4) == stratified_bootstrap_ci([x32], n_boot=300, seed=4)


def test_seed_interval_is_the_student_t_interval():
    from sfw_rl.results.stats import seed_interval, t_quantile_975

    # 3 seeds 70, 80, 90: mean 80, sd 10, half width 4.303 * 10 / sqrt(3) = 24.843
    m, lo, hi = seed_interval([70.0, 80.0, 90.0])
    assert m == 80.0 and lo == pytest.approx(80 - 24.8434, abs=1e-3) and hi == pytest.approx(80 + 24.8434, abs=1e-3)
    m, lo, hi = seed_interval([0.5])  # one seed: no spread to estimate
    assert m == 0.5 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in seed_interval([math.nan]))
    assert t_quantile_975(2) == 4.303
    assert t_quantile_975(20) == pytest.approx(2.086, abs=2e-3) and t_quantile_975(60) == pytest.approx(2.000, abs=2e-3)


def test_seed_episode_interval_counts_seeds_and_episodes():
    from sfw_rl.results.stats import seed_episode_interval, seed_interval

    # 3 seeds x 2 episodes [[1, 3], [3, 5], [5, 7]]: seed means 2, 4, 6 (variance 4, / 3 seeds = 1.3333);
    # episode means 3, 5 (variance 2, / 2 episodes = 1); variance of the mean 2.3333, Satterthwaite's
    # df = 2.3333^2 / (1.3333^2 / 2 + 1^2 / 1) = 2.88 -> 2, t = 4.303, half width 4.303 * sqrt(2.3333) = 6.573
    m, lo, hi = seed_episode_interval([[1.0, 3.0], [3.0, 5.0], [5.0, 7.0]])
    half = 4.303 * math.sqrt(4 / 3 + 1)
    assert m == pytest.approx(4.0) and (lo, hi) == pytest.approx((4.0 - half, 4.0 + half), abs=1e-9)
    # Student-t over the seed means alone would be 4.303 * 2 / sqrt(3) = 4.969 each side: narrower
    assert seed_interval([2.0, 4.0, 6.0])[2] - 4.0 < half
    # one episode: only the seeds vary, and it is the Student-t over seeds
    assert seed_episode_interval([[2.0], [4.0], [9.0]]) == pytest.approx(seed_interval([2.0, 4.0, 9.0]))
    # a seed with no defined cell is left out; NaN cells are skipped in their seed's and episode's means
    assert seed_episode_interval([[2.0, math.nan], [math.nan, math.nan], [4.0, 6.0]])[0] == pytest.approx((2 + 5) / 2)
    m, lo, hi = seed_episode_interval([[0.7, 0.9]])  # one seed: NaN bounds
    assert m == pytest.approx(0.8) and math.isnan(lo) and math.isnan(hi)
    assert seed_episode_interval([[1.0, 1.0], [1.0, 1.0]]) == (1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"expected cells \[seeds, episodes\], got shape \(3,\)"):
        seed_episode_interval([1.0, 2.0, 3.0])


def test_no_event_bound_is_the_exact_clopper_pearson_bound():
    from sfw_rl.results.stats import no_event_bound

    # at the bound, seeing 0 events in n trials has probability exactly alpha / 2
    for n in (1, 6, 128, 1000):
        p = no_event_bound(n)
        assert (1 - p) ** n == pytest.approx(0.025)
    assert no_event_bound(128) == pytest.approx(0.028408, abs=1e-6)  # ~ the rule of three's 3.69 / n
    assert no_event_bound(10, alpha=0.1) == pytest.approx(1 - 0.05 ** 0.1)
    with pytest.raises(ValueError, match="no_event_bound: n must be >= 1, got 0"):
        no_event_bound(0)
