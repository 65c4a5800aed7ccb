"""The swept check: a segment it certifies is free at every one of 2000 dense samples (an oracle written here:
Pinocchio FK and the numpy segment reference, no coal), segments through a collision are refused, the native
and Python verdicts are the same, and what the depth or work limits cannot certify is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lwl2_ros.core.collision.segment_distance import closest_points_batch
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.swept import SweptChecker

SAMPLES = 2000


def oracle(caps, q0: np.ndarray, q1: np.ndarray, samples: int = SAMPLES) -> tuple[float, float]:
    """(smallest capsule signed distance [m], where: t) over `samples` evenly spaced poses of q0 → q1, ends
    included: FK by Pinocchio, each pair's segment distance by the numpy reference, minus the radii."""
    kin, fids = caps.kin, caps.frame_ids
    ts = np.linspace(0.0, 1.0, samples)
    frames = np.empty((samples, len(fids), 4, 4))  # base ← capsule frame
    for s, t in enumerate(ts):
        kin.forward(q0 + t * (q1 - q0))
        oMf = kin.data.oMf
        frames[s] = [oMf[fid].homogeneous for fid in fids]
    rot, pos = frames[..., :3, :3], frames[..., :3, 3]
    a = np.einsum("skij,kj->ski", rot, caps.local_a) + pos  # (samples, n_caps, 3) segment ends in the base frame
    b = np.einsum("skij,kj->ski", rot, caps.local_b) + pos
    i, j = caps.pairs[:, 0], caps.pairs[:, 1]
    d, _, _ = closest_points_batch(a[:, i].reshape(-1, 3), b[:, i].reshape(-1, 3), a[:, j].reshape(-1, 3),
                                   b[:, j].reshape(-1, 3))
    signed = d.reshape(samples, len(i)) - (caps.radii[i] + caps.radii[j])  # (samples, n_pairs)
    low = signed.min(axis=1)
    k = int(np.argmin(low))
    return float(low[k]), float(ts[k])


def feasible(checker, rng, count: int) -> list[np.ndarray]:
    kin = checker.kin
    return [q for q in kin.random_poses(count, rng) if checker.is_feasible(q)]


def crossing(checker, rng, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Up to `count` (q0, q1), both ends feasible, with a pose in between where a pair is below 0 (the numpy
    reference at t = 1/4, 1/2, 3/4)."""
    caps, poses, out = checker.capsules, feasible(checker, rng, 600), []
    for q0 in poses[:40]:
        for q1 in poses[40:80]:
            if any(caps.reference_distances(q0 + t * (q1 - q0)).min() < 0.0 for t in (0.25, 0.5, 0.75)):
                out.append((q0, q1))
                if len(out) == count:
                    return out
    return out


def grazing(checker, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """The pose of q0 → q1 just before its first contact (within 1/512 of the segment, by bisection on the
    numpy reference): a segment from q0 to it comes within a hair of a collision at its end."""
    caps = checker.capsules
    ts = np.linspace(0.0, 1.0, 65)
    hit = next(t for t in ts if caps.reference_distances(q0 + t * (q1 - q0)).min() < 0.0)
    lo, hi = hit - ts[1], hit
    for _ in range(3):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if caps.reference_distances(q0 + mid * (q1 - q0)).min() >= 0.0 else (lo, mid)
    return q0 + lo * (q1 - q0)


def segments(checker, rng) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """Seeded (q0, q1, kind) with both ends within the limits and capsule-free: command steps (up to the velocity
    limit over one period on every joint), steps of four periods, long moves between random feasible poses (a
    few through a collision) and moves that end a hair before a contact."""
    kin = checker.kin
    step = kin.velocity_limit * kin.spec.control_period_s  # (n,)
    poses = feasible(checker, rng, 700)
    out = []
    for k, q0 in enumerate(poses[:120]):
        for kind, scale in (("step", 1.0), ("steps", 4.0)):
            q1 = np.clip(q0 + rng.uniform(-1.0, 1.0, kin.n) * step * scale, kin.lower, kin.upper)
            if checker.is_feasible(q1):
                out.append((q0, q1, kind))
        out.append((q0, poses[-1 - k], "long"))
    out += [(q0, grazing(checker, q0, q1), "graze") for q0, q1 in crossing(checker, rng, 12)]
    return out


@pytest.fixture(scope="module")
def setup(models, robot_name):
    kin, caps, exact = models(robot_name)
    checker = FeasibilityChecker(kin, caps, exact)
    return kin, caps, checker, segments(checker, np.random.default_rng(20))


def test_certified_segments_are_free_at_dense_samples(setup):
    kin, caps, checker, segs = setup
    swept = SweptChecker(checker)
    certified = bisected = grazed = 0
    for q0, q1, kind in segs:
        res = swept.certify(q0, q1)
        if res.free and (kind == "graze" or res.evaluations > 2 and bisected < 20 or certified - bisected < 12):
            low, t = oracle(caps, q0, q1)
            assert low >= -1e-9, f"certified {kind} segment collides at t={t:.4f} ({low * 1e3:.3f} mm)"
            certified += 1
            bisected += res.evaluations > 2
            grazed += kind == "graze"
    # certificates with and without bisection were put to the test, some of them a hair from a contact
    assert certified >= 15 and bisected >= 3 and grazed >= 3


def test_segments_through_a_collision_are_refused(setup):
    """Both ends feasible, a pose in between has a pair below 0 (the numpy reference): refused, with the reason."""
    kin, caps, checker, _ = setup
    swept = SweptChecker(checker)
    through = crossing(checker, np.random.default_rng(3), 200)
    for q0, q1 in through:
        assert not swept.is_free(q0, q1)
        assert swept.why(q0, q1).startswith("swept: capsules ")
    assert len(through) >= 20


def test_a_dip_below_the_threshold_between_the_ends_is_refused(setup):
    """The tightest test of the rule: a segment whose smallest distance m (the oracle's, inside the segment) lies
    below both ends' is refused when the threshold is m + 0.1 mm (it dips below it, if only briefly), native and
    Python alike; with m - 2 mm it can be certified."""
    kin, caps, checker, segs = setup
    slow_checker = FeasibilityChecker(kin, caps, checker.exact, native=False)
    dips = passed = 0
    for q0, q1, kind in segs:
        if kind == "graze" or dips >= 12:
            continue
        ends = min(caps.min_distance(q0)[0], caps.min_distance(q1)[0])
        if not 0.02 < oracle(caps, q0, q1, 50)[1] < 0.98:  # (a coarse look first: the smallest inside?)
            continue
        low, t = oracle(caps, q0, q1)
        if not (0.0 < t < 1.0 and low > 2e-4 and ends > low + 5e-4):
            continue
        dips += 1
        for chk in (checker, slow_checker):
            assert not SweptChecker(chk, threshold=low + 1e-4).is_free(q0, q1)
        passed += SweptChecker(checker, threshold=max(0.0, low - 2e-3)).is_free(q0, q1)
    assert dips >= 4 and passed >= 2  # (how many qualify depends on the robot's geometry: Theo 5, seeded)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([0.5, 1.0, 2.0, 8.0]),
       margin=st.sampled_from([0.0, 0.01]))
def test_certificates_hold_for_any_seed(models, seed, scale, margin):
    """Hypothesis: random feasible poses, a random step of `scale` periods, threshold 0 or 10 mm: certified ⇒ the
    oracle finds every pair at least the threshold apart at 2000 samples."""
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    swept = SweptChecker(checker, threshold=margin)
    rng = np.random.default_rng(seed)
    step = kin.velocity_limit * kin.spec.control_period_s * scale
    q0 = next(q for q in kin.random_poses(200, rng) if checker.is_feasible(q))
    q1 = np.clip(q0 + rng.uniform(-1.0, 1.0, kin.n) * step, kin.lower, kin.upper)
    if swept.is_free(q0, q1):
        assert oracle(caps, q0, q1)[0] >= margin - 1e-9


def test_native_and_python_verdicts_are_the_same(setup):
    kin, caps, checker, segs = setup
    slow_checker = FeasibilityChecker(kin, caps, checker.exact, native=False)
    fast, slow = SweptChecker(checker, native=True), SweptChecker(slow_checker)
    assert fast.native and not slow.native
    statuses = set()
    for q0, q1, _ in segs:
        d0, d1 = checker.feasible_clearance(q0), checker.feasible_clearance(q1)
        for ends in ((None, None), (d0, d1), (d0 - 0.005, None)):
            a, b = fast.certify(q0, q1, *ends), slow.certify(q0, q1, *ends)
            assert (a.status, a.pair, a.evaluations) == (b.status, b.pair, b.evaluations)
            if not a.free:
                assert a.t == b.t and a.distance == pytest.approx(b.distance, abs=1e-12)
                assert fast.reason(a) == slow.reason(b)
            statuses.add(a.status)
    assert {"free", "collision"} <= statuses


def test_the_depth_and_work_limits_refuse_what_they_cannot_certify(setup):
    """A free segment (by the oracle) that needs bisection: refused with max_depth 0 or 2 evaluations, as
    `uncertified`, by both implementations."""
    kin, caps, checker, segs = setup
    swept = SweptChecker(checker)
    q0, q1 = next((a, b) for a, b, _ in segs if (r := swept.certify(a, b)).free and r.evaluations > 2)
    assert oracle(caps, q0, q1)[0] >= 0.0
    slow_checker = FeasibilityChecker(kin, caps, checker.exact, native=False)
    for chk in (checker, slow_checker):
        for limits in ({"max_depth": 0}, {"max_evaluations": 2}):
            res = SweptChecker(chk, **limits).certify(q0, q1)
            assert res.status == "uncertified" and not res.free
            assert "not certified" in SweptChecker(chk, **limits).why(q0, q1)


def test_end_clearances_save_work_and_never_change_the_verdict(setup):
    kin, caps, checker, segs = setup
    swept = SweptChecker(checker)
    saved = 0
    slow = kin.velocity_limit * kin.spec.control_period_s * 0.1  # (n,) a tenth of the velocity limit
    for q0, q1, _ in segs + [(a, np.clip(a + slow, kin.lower, kin.upper), "slow") for a, *_ in segs[::3]]:
        d0, d1 = checker.feasible_clearance(q0), checker.feasible_clearance(q1)
        if d1 is None:
            continue
        plain, known = swept.certify(q0, q1), swept.certify(q0, q1, d0, d1)
        assert plain.free == known.free == swept.certify(q0, q1, d0 - 0.01, d1 - 0.02).free  # lower bounds
        assert known.evaluations <= plain.evaluations
        saved += known.evaluations == 0
    assert saved > 0  # some segments are certified by the ends' clearances alone
    q = kin.neutral()
    res = swept.certify(q, q, checker.feasible_clearance(q), checker.feasible_clearance(q))
    assert res.free and res.evaluations == 0  # standing still: nothing moves


def test_bad_input_and_settings(setup):
    kin, caps, checker, _ = setup
    swept = SweptChecker(checker)
    q = kin.neutral()
    for bad in (np.full(kin.n, np.nan), q[:-1], np.zeros((2, kin.n)), "pose"):
        assert not swept.is_free(q, bad) and not swept.is_free(bad, q)
        assert "not finite poses" in swept.why(q, bad)
    out = q.copy()
    out[0] = kin.upper[0] + 1e-3
    assert swept.certify(q, out).status == "limits" and "joint limits" in swept.why(q, out)
    assert swept.why(q, q) is None
    for bad_settings in ({"threshold": -0.01}, {"threshold": math.nan}, {"max_depth": -1}, {"max_evaluations": 1}):
        with pytest.raises(ConfigError):
            SweptChecker(checker, **bad_settings)
