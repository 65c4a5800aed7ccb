"""The stream verdict is the full check's verdict on every pose of a stream, its clearance a lower bound
of the capsule clearance, and it skips work only with a proof: random walks of small and large steps
that collide now and then, with and without the python-fcl second opinion."""

from __future__ import annotations

import numpy as np

from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility


def walk(kin, rng, start: np.ndarray, steps: tuple[float, ...], per_scale: int) -> np.ndarray:
    """(len(steps) * per_scale, n) a random walk inside the limits, step sizes in turn."""
    q, out = start.copy(), []
    for scale in steps:
        for _ in range(per_scale):
            q = np.clip(q + rng.normal(0.0, scale, kin.n), kin.lower, kin.upper)
            out.append(q.copy())
    return np.array(out)


def test_same_verdict_as_the_full_check_on_a_stream(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    for second_opinion in (False, True):
        checker = FeasibilityChecker(kin, caps, exact, second_opinion=second_opinion)
        stream = StreamFeasibility(checker)
        poses = walk(kin, rng, kin.neutral(), (0.003, 0.02, 0.1, 0.4), 250)
        feasible = 0
        for q in poses:
            ours, full = stream.feasible_clearance(q), checker.feasible_clearance(q)
            assert (ours is None) == (full is None)
            if ours is not None:
                feasible += 1
                assert caps.margin <= ours <= full + 1e-12  # a lower bound of the capsule clearance
        assert 0 < feasible < len(poses)  # the walk met collisions as well as free poses
        assert stream.calls == len(poses)
        assert stream.certified > 0  # some poses needed no geometry at all


def test_exact_checks_run_when_objects_may_touch(robot_name, models, rng):
    """Random poses, far apart: every one is computed, those whose bounding spheres touch go to coal and
    python-fcl, and the verdicts are the full check's."""
    kin, caps, exact = models(robot_name)
    checker = FeasibilityChecker(kin, caps, exact, second_opinion=True)
    stream = StreamFeasibility(checker)
    poses = kin.random_poses(400, rng)
    verdicts = [(stream.feasible_clearance(q) is None, checker.feasible_clearance(q) is None) for q in poses]
    assert all(a == b for a, b in verdicts)
    assert stream.exact_runs > 0


def test_outside_the_limits_is_refused(models):
    kin, caps, exact = models("theo")
    stream = StreamFeasibility(FeasibilityChecker(kin, caps, exact))
    q = kin.neutral()
    assert stream.feasible_clearance(q) is not None
    q[0] = kin.upper[0] + 1e-3
    assert stream.feasible_clearance(q) is None
