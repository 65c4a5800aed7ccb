"""LA-DPP selection: ours (lazy rounds, O(N) memory) against the plain full-kernel greedy, the paper's block
scheme, random selections; the mini-batch sampler; argument validation."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

from lwl2_ros.core.data.ladpp import (
    LadppBatchSampler,
    first_index,
    greedy_select_full,
    ladpp_log_objective,
    ladpp_select,
    min_pairwise_distance,
    paper_block_select,
    selection_log_scores,
    zscore,
)
from lwl2_ros.core.errors import ConfigError, Lwl2Error


def _clustered(n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 2): half uniform in the unit square, half in a 0.05-wide square at (0.5, 0.5)."""
    half = n // 2
    return np.vstack([rng.uniform(size=(n - half, 2)), 0.5 + 0.05 * rng.uniform(size=(half, 2))])


def _in_small_square(x: np.ndarray) -> np.ndarray:
    return np.all((x >= 0.5) & (x <= 0.55), axis=1)


DATASETS = {
    "uniform_2d": lambda rng: (rng.uniform(size=(2000, 2)), 100),
    "clustered_2d": lambda rng: (_clustered(2000, rng), 100),
    "gauss_6d": lambda rng: (rng.normal(size=(1500, 6)), 150),
    "anisotropic_14d": lambda rng: (rng.normal(size=(1200, 14)) * np.linspace(0.1, 3.0, 14), 300),
}


@pytest.mark.parametrize("name", sorted(DATASETS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ours_equals_full_kernel_greedy(name, seed):
    x, m = DATASETS[name](np.random.default_rng(100 + seed))
    full = greedy_select_full(x, m, seed=seed)
    for pool in (4096, 200, 31):  # one round over all points; many rounds of lazy candidates
        ours = ladpp_select(x, m, seed=seed, pool=pool)
        assert ours.shape == (m,) and len(np.unique(ours)) == m
        np.testing.assert_array_equal(ours, full)


def test_small_pool_rounds_still_exact():
    x, m = DATASETS["gauss_6d"](np.random.default_rng(7))
    np.testing.assert_array_equal(ladpp_select(x, m, seed=3, pool=5), greedy_select_full(x, m, seed=3))


def test_select_all_points_is_a_permutation_in_greedy_order():
    x = np.random.default_rng(8).normal(size=(300, 3))
    ours = ladpp_select(x, 300, seed=4)
    np.testing.assert_array_equal(np.sort(ours), np.arange(300))
    np.testing.assert_array_equal(ours, greedy_select_full(x, 300, seed=4))


def test_log_domain_equals_linear_kernel_where_nothing_underflows():
    """At β = 10 on z-scored 2-D data exp(−β d²) stays far above the float64 underflow, so the literal Σ K
    greedy of the paper and our log-domain rule are the same computation."""
    x = np.random.default_rng(9).uniform(size=(1500, 2))
    for seed in range(3):
        np.testing.assert_array_equal(ladpp_select(x, 120, beta=10.0, seed=seed),
                                      greedy_select_full(x, 120, beta=10.0, seed=seed, domain="linear"))


def test_duplicates_tie_to_the_same_scores():
    """A grid with many duplicates: once every distinct point is taken, scores differ below float64 resolution;
    the per-step scores (the greedy's objective) still agree and the distinct points all come first."""
    x = np.random.default_rng(10).integers(0, 6, size=(1500, 2)).astype(float)
    ours, full = ladpp_select(x, 300, seed=0), greedy_select_full(x, 300, seed=0)
    np.testing.assert_allclose(selection_log_scores(x, ours), selection_log_scores(x, full), rtol=1e-12, atol=1e-12)
    distinct = len(np.unique(x, axis=0))
    assert len(np.unique(x[ours[:distinct]], axis=0)) == distinct
    assert set(ours[:distinct]) == set(full[:distinct])


def test_clustered_data_gives_a_spread_balanced_selection():
    rng = np.random.default_rng(11)
    x = _clustered(4000, rng)
    sel = ladpp_select(x, 150, seed=0)
    rand = rng.choice(len(x), 150, replace=False)
    assert _in_small_square(x[rand]).mean() > 0.35
    assert _in_small_square(x[sel]).mean() < 0.05  # the dense square gets about its area's share, not half
    z = zscore(x)
    assert min_pairwise_distance(z[sel]) >= 1.5 * min_pairwise_distance(z[rand])
    # the whole unit square is covered: every point is near a selected one
    from scipy.spatial import cKDTree

    assert cKDTree(z[sel]).query(z)[0].max() < 0.5


@pytest.mark.parametrize("seed", [0, 1])
def test_min_distance_beats_random_in_14d(seed):
    rng = np.random.default_rng(12 + seed)
    x = rng.normal(size=(20000, 14))
    sel = ladpp_select(x, 1000, seed=seed)
    rand = rng.choice(len(x), 1000, replace=False)
    z = zscore(x)
    assert min_pairwise_distance(z[sel]) >= 1.5 * min_pairwise_distance(z[rand])


def test_memory_is_linear_in_n():
    x = np.random.default_rng(13).normal(size=(50000, 8))
    tracemalloc.start()
    try:
        sel = ladpp_select(x, 300, seed=0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(np.unique(sel)) == 300
    assert peak < 40 * x.nbytes  # a few copies of the data, nothing quadratic
    assert peak < 1e-3 * len(x) ** 2 * 8  # N² · 8 bytes would be 20 GB


def test_paper_scheme_branches():
    rng = np.random.default_rng(14)
    x = rng.normal(size=(2000, 5))
    # N <= block: the full kernel; block < N <= split_above: kernel columns per block; both the plain greedy
    full = greedy_select_full(x, 80, seed=5)
    np.testing.assert_array_equal(paper_block_select(x, 80, seed=5), full)
    np.testing.assert_array_equal(paper_block_select(x, 80, seed=5, block=300, split_above=5000), full)
    # N > split_above: divide and conquer; valid, unique, starts at the shared first point, well spread
    big = rng.normal(size=(6000, 5))
    sel = paper_block_select(big, 200, seed=6, block=500, split_above=1500)
    assert sel.shape == (200,) and len(np.unique(sel)) == 200
    assert sel.min() >= 0 and sel.max() < len(big)
    assert sel[0] == first_index(len(big), 6) == ladpp_select(big, 200, seed=6)[0]
    z = zscore(big)
    rand = rng.choice(len(big), 200, replace=False)
    assert min_pairwise_distance(z[sel]) > min_pairwise_distance(z[rand])


def test_all_schemes_share_the_first_point():
    x = np.random.default_rng(15).normal(size=(500, 3))
    for seed in range(5):
        firsts = {int(f(x, 10, seed=seed)[0]) for f in (ladpp_select, greedy_select_full, paper_block_select)}
        assert firsts == {first_index(500, seed)}


def test_objective_and_scores_match_a_direct_computation():
    x = np.random.default_rng(16).normal(size=(40, 3))
    sel = ladpp_select(x, 12, beta=1.0, seed=0)
    z = zscore(x)[sel]
    d2 = ((z[:, None] - z[None]) ** 2).sum(-1)
    kernel = np.exp(-d2)
    assert ladpp_log_objective(x, sel, beta=1.0) == pytest.approx(np.log(np.triu(kernel, 1).sum()), rel=1e-12)
    scores = selection_log_scores(x, sel, beta=1.0)
    assert scores[0] == -np.inf
    np.testing.assert_allclose(scores[1:], [np.log(kernel[k, :k].sum()) for k in range(1, 12)], rtol=1e-12)
    # each step took the lowest-score point at that time, so our greedy's score is the minimum available
    full = greedy_select_full(x, 12, beta=1.0, seed=0)
    np.testing.assert_array_equal(sel, full)


def test_zscore_columns():
    x = np.column_stack([np.arange(10.0), np.full(10, 3.0), np.linspace(-5, 5, 10) ** 3])
    z = zscore(x)
    np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(z.std(axis=0), [1.0, 0.0, 1.0], atol=1e-12)


# ------------------------------------------------------------------ batch sampler
def test_batch_sampler_unique_deterministic_and_spread():
    rng = np.random.default_rng(17)
    x = _clustered(6000, rng)
    sampler = LadppBatchSampler(x, 64, seed=3)
    batches = list(sampler)
    assert len(batches) == len(sampler) == 6000 // 64
    for b in batches:
        assert b.shape == (64,) and len(np.unique(b)) == 64 and b.min() >= 0 and b.max() < len(x)
    again = list(LadppBatchSampler(x, 64, seed=3))
    assert all(np.array_equal(a, b) for a, b in zip(batches, again))
    other = list(LadppBatchSampler(x, 64, seed=4))
    assert not all(np.array_equal(a, b) for a, b in zip(batches, other))
    assert not np.array_equal(list(sampler)[0], batches[0])  # the next epoch draws new batches
    z = zscore(x)
    ours = np.mean([min_pairwise_distance(z[b]) for b in batches[:20]])
    rand = np.mean([min_pairwise_distance(z[rng.choice(len(x), 64, replace=False)]) for _ in range(20)])
    assert ours > 3 * rand
    assert np.mean([_in_small_square(x[b]).mean() for b in batches]) < 0.15  # random batches: ~0.5


def test_batch_sampler_pool_and_speed():
    rng = np.random.default_rng(18)
    x = rng.normal(size=(200000, 14))
    sampler = LadppBatchSampler(x, 256, seed=0)
    it = iter(sampler)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        batch = next(it)
        times.append(time.perf_counter() - t0)
        assert len(np.unique(batch)) == 256
    assert np.median(times) < 0.05
    pooled = LadppBatchSampler(x[:3000], 32, seed=1, pool_size=500, batches_per_epoch=4)
    assert len(pooled.pool) == 500
    for b in pooled:
        assert np.isin(b, pooled.pool).all() and len(np.unique(b)) == 32


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize("fn", [ladpp_select, greedy_select_full, paper_block_select])
def test_bad_arguments_are_named(fn):
    x = np.random.default_rng(19).normal(size=(50, 3))
    with pytest.raises(ConfigError, match="got 51"):
        fn(x, 51)
    with pytest.raises(ConfigError, match="got 0"):
        fn(x, 0)
    with pytest.raises(ConfigError, match="integer"):
        fn(x, 2.5)
    with pytest.raises(ConfigError, match="beta.*got -1.0"):
        fn(x, 5, beta=-1.0)
    with pytest.raises(ConfigError, match="beta.*got nan"):
        fn(x, 5, beta=float("nan"))
    bad = x.copy()
    bad[7, 2] = np.nan
    with pytest.raises(ConfigError, match="row 7, column 2 is nan"):
        fn(bad, 5)
    with pytest.raises(Lwl2Error, match=r"shape \(50,\)"):
        fn(x[:, 0], 5)
    with pytest.raises(ConfigError, match="seed.*got -1"):
        fn(x, 5, seed=-1)


def test_bad_sampler_and_option_arguments():
    x = np.random.default_rng(20).normal(size=(100, 2))
    with pytest.raises(ConfigError, match="got 101"):
        LadppBatchSampler(x, 101)
    with pytest.raises(ConfigError, match="oversample"):
        LadppBatchSampler(x, 10, oversample=0.5)
    with pytest.raises(ConfigError, match="pool"):
        ladpp_select(x, 10, pool=0)
    with pytest.raises(ConfigError, match="log_tol"):
        ladpp_select(x, 10, log_tol=5.0)
    with pytest.raises(ConfigError, match="max_n"):
        greedy_select_full(x, 10, max_n=50)
    with pytest.raises(ConfigError, match="domain"):
        greedy_select_full(x, 10, domain="linear-ish")


def test_positive_pairs_matches_nonzero():
    from lwl2_ros.core.data.ladpp import _positive_pairs

    rng = np.random.default_rng(21)
    for shape in [(1, 1), (3, 5), (7, 13), (64, 129), (10, 800)]:
        g = rng.normal(size=shape) - 1.5  # sparse positives
        rows, cols = _positive_pairs(g)
        want_r, want_c = np.nonzero(g > 0)
        np.testing.assert_array_equal(rows, want_r)
        np.testing.assert_array_equal(cols, want_c)
