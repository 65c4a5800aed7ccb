"""The full feasibility check: limits, velocity over a control period, capsules, exact geometry."""

from __future__ import annotations

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core import native
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE, STEP_TOLERANCE


def test_feasibility_reasons(models):
    kin, caps, exact = models("theo")
    feas = FeasibilityChecker(kin, caps, exact, second_opinion=True)
    zero = kin.neutral()
    assert feas.is_feasible(zero) and feas.check(zero).ok
    crossed = np.array(ARMS_CROSSED["theo"])
    report = feas.check(crossed)
    assert not feas.is_feasible(crossed) and not report.ok
    kinds = {r.split(":")[0] for r in report.reasons}
    assert {"capsules", "exact (coal)", "exact (python-fcl)"} <= kinds
    out = zero.copy()
    out[1] = 3.0
    assert not feas.is_feasible(out)
    assert any(r.startswith("joint limit: r_arm_sh_p1") for r in feas.check(out).reasons)


def test_velocity_limit_over_control_period(models):
    kin, caps, exact = models("theo")
    feas = FeasibilityChecker(kin, caps, exact)
    q0 = kin.neutral()
    q1 = q0.copy()
    q1[0] = 6.5 * 0.008 * 0.9
    assert feas.check(q1, q0, 0.008).ok
    q1[0] = 6.5 * 0.008 * 1.5
    report = feas.check(q1, q0, 0.008)
    assert not report.ok and report.reasons[0].startswith("velocity limit: torso_y")


def test_bad_shapes_are_reported_not_raised(models):
    kin, caps, exact = models("coman")
    feas = FeasibilityChecker(kin, caps, exact)
    assert not feas.check(np.zeros(3)).ok
    bad = kin.neutral()
    bad[2] = np.nan
    assert not feas.check(bad).ok


def test_within_limits_matches_the_array_comparison(models, rng):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    span = kin.upper - kin.lower
    qs = kin.lower + rng.uniform(-0.05, 1.05, size=(3000, kin.n)) * span  # (3000, n), some just outside
    qs[::7, 3] = kin.upper[3]  # exactly on a limit: inside
    qs[::11, 5] = kin.lower[5]
    qs[::13, 2] = np.nan  # NaN: outside
    for q in qs:
        assert checker.within_limits(q) == bool(np.all(q >= kin.lower - LIMIT_TOLERANCE)
                                                and np.all(q <= kin.upper + LIMIT_TOLERANCE))
    assert checker.within_limits(list(kin.neutral())) and not checker.within_limits(kin.neutral()[:-1])
    assert any(checker.within_limits(q) for q in qs) and not all(checker.within_limits(q) for q in qs)


OFFSETS = (-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0)  # in tolerances, outwards from the limit: > 1 is outside


def test_every_verdict_agrees_at_just_inside_and_just_outside_a_limit(models, robot_name):
    """Each joint exactly at, just inside and just outside each limit (within and beyond LIMIT_TOLERANCE): the
    fast verdicts (Python, native), the full report, the kinematics helper and the stream check all say the
    same, and a pose is within iff lower - LIMIT_TOLERANCE <= q <= upper + LIMIT_TOLERANCE."""
    from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility

    kin, caps, exact = models(robot_name)
    fast = [FeasibilityChecker(kin, caps, exact, native=False)]
    if native.available():
        fast.append(FeasibilityChecker(kin, caps, exact, native=True))
    full = fast[0]
    base = kin.neutral()
    seen = set()
    for i in range(kin.n):
        for limit, sign in ((kin.lower[i], -1.0), (kin.upper[i], 1.0)):
            for k in OFFSETS:
                q = base.copy()
                q[i] = limit + sign * k * LIMIT_TOLERANCE
                within = bool(kin.lower[i] - LIMIT_TOLERANCE <= q[i] <= kin.upper[i] + LIMIT_TOLERANCE)
                assert within == (k <= 1.0)  # (the offsets are exact enough at these magnitudes)
                report = full.check(q)
                assert any(r.startswith("joint limit") for r in report.reasons) == (not within)
                assert kin.within_limits(q) == within
                for checker in fast:
                    assert checker.within_limits(q) == within
                    if checker.native is not None:
                        assert checker.native.within_limits(q) == within
                    assert (checker.feasible_clearance(q) is not None) == report.ok  # fast verdict = full report
                    assert (StreamFeasibility(checker).feasible_clearance(q) is not None) == report.ok
                seen.add((within, report.ok))
    assert (False, False) in seen and (True, True) in seen  # poses on both sides, some of them feasible


@pytest.mark.parametrize("k", OFFSETS)
def test_the_velocity_step_test_uses_the_step_tolerance(models, k):
    """A step of exactly (velocity limit · scale) · dt plus k step tolerances: a reason iff k > 1."""
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    q0 = kin.neutral()
    for scale, dt in ((1.0, 0.008), (0.5, 0.003)):
        q1 = q0.copy()
        step = (kin.velocity_limit[0] * scale) * dt + k * STEP_TOLERANCE
        q1[0] = q0[0] + step
        assert q1[0] - q0[0] == step  # (q0[0] is 0: the step is exact)
        reasons = [r for r in checker.check(q1, q0, dt, scale).reasons if r.startswith("velocity limit")]
        assert bool(reasons) == (k > 1.0)
