"""The synthetic experiments (Fig. 2, Fig. 3): data generators, LA-DPP batches on imbalanced data, and tiny runs
that return finite errors of the right shapes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lwl2_ros.core.errors import ConfigError, Lwl2Error
from lwl2_ros.learning.synthetic import (
    FIG2_RUNS,
    METHODS,
    Square,
    SyntheticConfig,
    _Batches,
    fig3_data,
    imbalanced_points,
    latent_coverage,
    prior_grid,
    run_fig2,
    run_fig3_trial,
    run_synthetic,
    surface_map,
    total_steps,
    train_shared_latent,
    transfer,
    uniform_points,
)

torch.set_num_threads(1)

X_DENSE, Y_DENSE = SyntheticConfig().x_dense, SyntheticConfig().y_dense
TINY = {"n_domain": 400, "n_glue": 10, "n_test": 300, "steps": 30, "fig2_steps": 30, "glue_steps": 30,
        "batch_size": 32, "width": 16, "blocks": 1, "discriminator_width": 16, "ladpp_bank": 4}


def test_uniform_points_fill_the_domain(rng):
    x = uniform_points(5000, rng)
    assert x.shape == (5000, 2) and np.all(np.abs(x) <= 1.0)
    assert np.allclose(x.mean(axis=0), 0.0, atol=0.05)
    counts = np.histogram2d(x[:, 0], x[:, 1], bins=4, range=[[-1, 1], [-1, 1]])[0]  # (4, 4)
    assert counts.min() > 0.7 * 5000 / 16


def test_imbalanced_set_has_half_its_samples_in_the_small_square(rng):
    x = imbalanced_points(4000, rng, X_DENSE, 0.5)
    assert x.shape == (4000, 2) and np.all(np.abs(x) <= 1.0)
    share = X_DENSE.contains(x).mean()
    # exactly half is drawn in the square; the uniform half adds its area share (9 % of 2000 rows)
    assert 0.5 <= share <= 0.5 + 0.5 * X_DENSE.area_fraction + 0.02
    assert X_DENSE.area_fraction == pytest.approx(0.09)
    assert not Y_DENSE.contains(np.array([X_DENSE.centre]))[0]
    assert X_DENSE.contains(x[:2000]).mean() > 0.3  # shuffled: the dense rows are not all at the end
    with pytest.raises(ConfigError, match="fraction"):
        imbalanced_points(10, rng, X_DENSE, 1.5)


def test_square_and_config_validation():
    with pytest.raises(ConfigError, match=r"must lie inside \[-1, 1\]²"):
        Square((0.9, 0.0), 0.2)
    with pytest.raises(Lwl2Error, match="SyntheticConfig.steps must be an integer"):
        SyntheticConfig(steps=0)
    with pytest.raises(ConfigError, match="exceeds n_domain"):
        SyntheticConfig(n_domain=100, batch_size=64)
    with pytest.raises(ConfigError, match="outside the domain"):
        SyntheticConfig(dense_half=0.4, dense_offset=0.7)
    assert SyntheticConfig.quick().steps < SyntheticConfig().steps


def test_surface_map_values():
    x = np.array([[0.5, 0.0], [0.0, 0.3], [-0.5, 1.0]])
    y = surface_map(x)
    assert y.shape == (3, 3)
    assert np.allclose(y[:, :2], x)
    assert np.allclose(y[:, 2], [1.0, 0.0, 1.0])


def test_fig3_data_shapes():
    cfg = SyntheticConfig(**TINY)
    d = fig3_data(cfg, 0)
    assert d.glue_x.shape == (10, 2) and d.glue_y.shape == (10, 3)
    assert d.x_balanced.shape == d.x_imbalanced.shape == (400, 2)
    assert d.y_balanced.shape == d.y_imbalanced.shape == (400, 3)
    assert d.test_x.shape == (300, 2) and np.allclose(d.test_y, surface_map(d.test_x))
    assert d.x_square == X_DENSE and d.y_square == Y_DENSE
    assert X_DENSE.contains(d.x_imbalanced).mean() >= 0.5
    assert Y_DENSE.contains(d.y_imbalanced[:, :2]).mean() >= 0.5  # y1, y2 = x1, x2
    assert X_DENSE.contains(d.x_balanced).mean() < 0.2
    assert np.array_equal(fig3_data(cfg, 0).glue_x, d.glue_x)
    assert not np.array_equal(fig3_data(cfg, 1).glue_x, d.glue_x)


def test_ladpp_batches_spread_over_the_support(rng):
    """On the imbalanced set, uniform batches put half their rows in the dense square; LA-DPP batches few."""
    cfg = SyntheticConfig(n_domain=2000, batch_size=64, ladpp_bank=8)
    x = imbalanced_points(2000, rng, X_DENSE, 0.5)
    uniform = _Batches(x, cfg, False, np.random.default_rng(0), 0)
    ladpp = _Batches(x, cfg, True, np.random.default_rng(0), 0)
    assert ladpp.bank.shape == (8, 64)
    share_uniform = np.mean([X_DENSE.contains(uniform.next().numpy()).mean() for _ in range(20)])
    share_ladpp = np.mean([X_DENSE.contains(ladpp.next().numpy()).mean() for _ in range(20)])
    assert share_uniform > 0.4
    assert share_ladpp < 0.25


def test_tiny_fig3_trial_returns_finite_errors():
    cfg = SyntheticConfig(**TINY)
    calls: list[tuple[str, int]] = []
    trial = run_fig3_trial(cfg, 0, lambda phase, n: calls.append((phase, n)))
    assert sorted(trial.errors) == sorted(METHODS)
    for m in METHODS:
        assert np.isfinite(trial.errors[m]) and trial.errors[m] > 0, m
        assert trial.predictions[m].shape == (300, 3)
        assert trial.errors[m] == pytest.approx(np.linalg.norm(trial.predictions[m] - trial.data.test_y, axis=1).mean())
    assert sum(n for _, n in calls) == total_steps(cfg, 1, fig2=False)


def test_shared_latent_training_is_seeded():
    cfg = SyntheticConfig(**(TINY | {"steps": 10}))
    d = fig3_data(cfg, 0)
    a, b = (transfer(train_shared_latent(d.x_imbalanced, d.y_imbalanced, d.glue_x, d.glue_y, cfg, True, 3), d.test_x)
            for _ in range(2))
    assert np.array_equal(a, b)


def test_tiny_fig2_runs():
    cfg = SyntheticConfig(**TINY)
    runs = run_fig2(cfg, 0)
    assert [(r.dataset, r.ladpp) for r in runs] == list(FIG2_RUNS)
    for r in runs:
        assert r.codes.shape == (400, 2) and r.decoded_grid.shape == (prior_grid().shape[0], 2)
        assert np.isfinite(r.rec_err) and np.isfinite(r.rec_err_sparse)
        for share in (r.square_share_latent, r.decoded_outside, r.latent_coverage):
            assert 0 <= share <= 1
    assert np.array_equal(runs[0].data, runs[1].data) and not np.array_equal(runs[0].data, runs[2].data)


def test_latent_coverage():
    assert latent_coverage(prior_grid(10)) == 1.0
    assert latent_coverage(np.array([[0.05, 0.05], [0.06, 0.07], [5.0, 0.0]])) == 0.01


def test_worker_processes_give_the_same_result():
    """Two spawned workers: the same numbers as in-process (every run is seeded on its own)."""
    cfg = SyntheticConfig(**(TINY | {"steps": 10, "fig2_steps": 10, "glue_steps": 10}))
    seen: list[int] = []
    pooled = run_synthetic(cfg, [0], lambda phase, n: seen.append(n), fig2=False, jobs=2)
    serial = run_synthetic(cfg, [0], fig2=False, jobs=1)
    assert pooled.jobs == 2 and serial.jobs == 1 and pooled.fig2 == []
    assert pooled.trials[0].errors == serial.trials[0].errors
    assert sum(seen) == total_steps(cfg, 1, fig2=False)
    with pytest.raises(ConfigError, match="jobs"):
        run_synthetic(cfg, [0], jobs=0)
