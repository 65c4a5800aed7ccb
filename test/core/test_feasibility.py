"""The full feasibility check: limits, velocity over a control period, capsules, exact geometry."""

from __future__ import annotations

import numpy as np
from known_poses import ARMS_CROSSED

from lwl2_ros.core.feasibility import FeasibilityChecker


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
        assert checker.within_limits(q) == bool(np.all(q >= kin.lower) and np.all(q <= kin.upper))
    assert checker.within_limits(list(kin.neutral())) and not checker.within_limits(kin.neutral()[:-1])
    assert any(checker.within_limits(q) for q in qs) and not all(checker.within_limits(q) for q in qs)
