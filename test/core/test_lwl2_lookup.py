"""LWL² lookup over a pose bank: self-query, largest feasible k, bank growth, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.feasibility import FeasibilityChecker
from lwl2_ros.core.lwl2_lookup import Lwl2Lookup, PoseBank, PoseBankError


@pytest.fixture
def bank_and_checker(models):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    rng = np.random.default_rng(11)
    poses = np.array([q for q in kin.random_poses(1500, rng) if checker.is_feasible(q)])
    codes = rng.normal(size=(len(poses), 3))  # any embedding works for the lookup itself
    return PoseBank(poses, codes, checker), checker


def test_self_query_returns_the_bank_pose(bank_and_checker):
    bank, checker = bank_and_checker
    lookup = Lwl2Lookup(bank, checker, k_max=1)
    for i in (0, 7, 100):
        res = lookup.query(bank.codes[i])
        assert res.k == 1 and res.neighbours[0] == i
        np.testing.assert_array_equal(res.q, bank.poses[i])


def test_result_is_always_feasible_with_the_largest_feasible_k(bank_and_checker, rng):
    bank, checker = bank_and_checker
    lookup = Lwl2Lookup(bank, checker, k_max=3)
    ks = []
    for z in rng.normal(size=(200, 3)):
        res = lookup.query(z)
        assert checker.is_feasible(res.q) and res.min_distance >= 0
        ks.append(res.k)
        if res.k < 3:  # every larger k was infeasible
            idx = res.neighbours
            dist = np.linalg.norm(bank.codes[idx] - z, axis=1)
            for k in range(3, res.k, -1):
                blend = lookup.weights(dist[:k]) @ bank.poses[idx[:k]]
                assert not checker.is_feasible(blend)
    assert 3 in ks


def test_weights_and_kernels(bank_and_checker):
    bank, checker = bank_and_checker
    d = np.array([0.1, 0.2, 0.4])
    for kernel in ("inverse_distance", "gaussian", "uniform"):
        w = Lwl2Lookup(bank, checker, kernel=kernel).weights(d)
        assert w.sum() == pytest.approx(1.0) and np.all(np.diff(w) <= 1e-12)
    with pytest.raises(ConfigError, match="unknown kernel"):
        Lwl2Lookup(bank, checker, kernel="cubic")
    with pytest.raises(ConfigError, match="k_max"):
        Lwl2Lookup(bank, checker, k_max=0)


def test_neighbours_exact_at_eps_0_and_within_the_eps_factor_otherwise(bank_and_checker, rng):
    bank, checker = bank_and_checker
    exact = Lwl2Lookup(bank, checker, knn_eps=0.0)
    loose = Lwl2Lookup(bank, checker, knn_eps=1.0)
    for z in rng.normal(size=(100, 3)) * 1.5:
        true = np.sort(np.linalg.norm(bank.codes - z, axis=1))[:3]  # brute force
        res = exact.query(z)
        np.testing.assert_allclose(np.linalg.norm(bank.codes[res.neighbours] - z, axis=1), true)
        approx = loose.query(z)
        got = np.linalg.norm(bank.codes[approx.neighbours] - z, axis=1)
        assert np.all(got <= 2.0 * true + 1e-12) and checker.is_feasible(approx.q)
    with pytest.raises(ConfigError, match="knn_eps"):
        Lwl2Lookup(bank, checker, knn_eps=-0.1)
    with pytest.raises(ConfigError, match="knn_eps"):
        Lwl2Lookup(bank, checker, knn_eps=float("nan"))


def test_add_poses_refuses_infeasible(bank_and_checker):
    bank, checker = bank_and_checker
    kin = checker.kin
    crossed = np.array([0.0, -0.02, -1.57, -1.57, -0.56, 2.83, 0.66, 0.02, 1.57, 1.57, 0.56, -2.83, -0.66])
    before = bank.size
    added = bank.add_poses(np.vstack([kin.neutral(), crossed]), np.array([[9.0, 9, 9], [8.0, 8, 8]]), checker)
    assert added == 1 and bank.size == before + 1
    res = Lwl2Lookup(bank, checker, k_max=1).query(np.array([9.0, 9, 9]))
    np.testing.assert_array_equal(res.q, kin.neutral())


def test_bad_input(bank_and_checker):
    bank, checker = bank_and_checker
    lookup = Lwl2Lookup(bank, checker)
    with pytest.raises(PoseBankError, match="latent code"):
        lookup.query(np.array([np.nan, 0, 0]))
    with pytest.raises(PoseBankError, match="latent code"):
        lookup.query(np.zeros(5))
    with pytest.raises(PoseBankError, match="joints"):
        PoseBank(np.zeros((3, 4)), np.zeros((3, 2)), checker)
