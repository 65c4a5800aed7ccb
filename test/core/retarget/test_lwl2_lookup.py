"""LWL² lookup over a pose bank: self-query, largest feasible k, the linear fit, bank growth, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup, PoseBank, PoseBankError
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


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
    lookup = Lwl2Lookup(bank, checker, k_max=1, fit="average")
    for i in (0, 7, 100):
        res = lookup.query(bank.codes[i])
        assert res.k == 1 and res.neighbours[0] == i
        np.testing.assert_array_equal(res.q, bank.poses[i])


def test_result_is_always_feasible_with_the_largest_feasible_k(bank_and_checker, rng):
    bank, checker = bank_and_checker
    lookup = Lwl2Lookup(bank, checker, k_max=3, fit="average")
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
    exact = Lwl2Lookup(bank, checker, knn_eps=0.0, fit="average")
    loose = Lwl2Lookup(bank, checker, knn_eps=1.0, fit="average")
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
    res = Lwl2Lookup(bank, checker, k_max=1, fit="average").query(np.array([9.0, 9, 9]))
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


def test_linear_fit_recovers_an_affine_map_that_the_average_cannot(models, rng):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    codes = rng.uniform(-1, 1, size=(400, 3))  # (M, 3)
    slope = rng.normal(scale=0.05, size=(3, kin.n))  # (3, n): small moves around the neutral pose
    poses = kin.neutral() + codes @ slope  # (M, n), poses exactly affine in the codes
    lookup = Lwl2Lookup(PoseBank(poses, codes), checker, fit="linear", k_fit=12, ridge=1e-9)
    for z in rng.uniform(-0.8, 0.8, size=(20, 3)):
        dist, idx = lookup.bank.tree.query(z, k=12)
        truth = kin.neutral() + z @ slope
        np.testing.assert_allclose(lookup.linear_fit(z, dist, idx), truth, atol=1e-6)
    z = np.array([0.99, 0.99, 0.99])  # a corner: the neighbours lie on one side of it
    dist, idx = lookup.bank.tree.query(z, k=12)
    truth = kin.neutral() + z @ slope
    fit_err = np.abs(lookup.linear_fit(z, dist, idx) - truth).max()
    avg_err = np.abs(lookup.weights(dist[:3]) @ poses[idx[:3]] - truth).max()
    assert fit_err < 1e-6 < avg_err
    res = lookup.query(z)
    if checker.feasible_clearance(truth) is not None:
        assert res.k == 12
        np.testing.assert_allclose(res.q, truth, atol=1e-6)


def test_linear_fit_falls_back_to_the_averages_and_stays_feasible(bank_and_checker, rng):
    bank, checker = bank_and_checker  # random codes: the fit extrapolates wildly, often infeasibly
    lookup = Lwl2Lookup(bank, checker, k_max=3, fit="linear", k_fit=8, ridge=1e-6)
    ks = []
    for z in rng.normal(size=(150, 3)):
        res = lookup.query(z)
        assert checker.is_feasible(res.q) and res.min_distance >= 0
        ks.append(res.k)
        assert res.k in (8, 3, 2, 1)
        if res.k != 8:  # the fit was infeasible, then the paper's averages
            dist = np.linalg.norm(bank.codes[res.neighbours] - z, axis=1)
            fitted = lookup.linear_fit(z, dist, res.neighbours)
            assert fitted is None or not checker.is_feasible(fitted)
    assert 8 in ks and any(k < 8 for k in ks)


def test_linear_fit_options_are_checked(bank_and_checker):
    bank, checker = bank_and_checker
    with pytest.raises(ConfigError, match="unknown fit"):
        Lwl2Lookup(bank, checker, fit="quadratic")
    with pytest.raises(ConfigError, match="k_fit"):
        Lwl2Lookup(bank, checker, fit="linear", k_fit=1)
    for ridge in (0.0, float("nan")):
        with pytest.raises(ConfigError, match="ridge"):
            Lwl2Lookup(bank, checker, fit="linear", ridge=ridge)


@pytest.mark.parametrize("fit", ["linear", "average"])
def test_a_refinement_is_kept_only_when_feasible(bank_and_checker, rng, fit):
    """query(refine=...): every answer feasible; an unrefined answer is the look-up's own; a refined one is
    the refinement of the look-up's own answer, or of the linear fit when only its refinement is feasible."""
    from lwl2_ros.core.retarget.joi_refine import JoiRefiner

    bank, checker = bank_and_checker
    kin = checker.kin
    lookup = Lwl2Lookup(bank, checker, fit=fit)
    refiner = JoiRefiner(checker, 3, posture=0.0)
    kept = 0
    for z in rng.normal(size=(120, 3)):
        goal = kin.joi_positions(kin.random_poses(1, rng)[0])  # (6, 3): often far, so refusals happen
        plain = lookup.query(z)
        res = lookup.query(z, lambda q, goal=goal: refiner.refine(q, goal))
        assert checker.is_feasible(res.q)
        assert res.min_distance == pytest.approx(checker.capsules.min_distance(res.q)[0])
        if res.refined:
            kept += 1
            assert (np.allclose(res.q, refiner.refine(plain.q, goal), atol=1e-12)
                    or (fit == "linear" and res.k == lookup.k_fit and plain.k != lookup.k_fit))
        else:  # (a plain callable runs the Python look-up, `plain` the native one where built: rounding apart)
            assert res.k == plain.k
            np.testing.assert_allclose(res.q, plain.q, atol=1e-12)
    assert 0 < kept < 120
    colliding = next(q for q in kin.random_poses(500, rng) if checker.feasible_clearance(q) is None)
    for z in rng.normal(size=(20, 3)):
        res, plain = lookup.query(z, lambda q: colliding.copy()), lookup.query(z)
        assert not res.refined and res.k == plain.k
        np.testing.assert_allclose(res.q, plain.q, atol=1e-12)
