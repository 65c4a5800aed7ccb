"""Collision resolution: at least 99% of 1,000 random colliding poses become collision-free."""

from __future__ import annotations

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core.collision.resolve import resolve
from lwl2_ros.core.errors import ResolveError


def test_resolve_random_colliding_poses(robot_name, models):
    kin, caps, exact = models(robot_name)
    rng = np.random.default_rng(7)
    poses = kin.random_poses(20000, rng)
    colliding = poses[caps.min_distance_many(poses) < 0][:1000]
    assert len(colliding) == 1000
    solved = 0
    for q in colliding:
        try:
            res = resolve(caps, q, exact)
        except ResolveError as err:
            assert err.pairs or "exact" in str(err)
            continue
        solved += 1
        assert kin.within_limits(res.q)
        assert caps.min_distance(res.q)[0] >= caps.margin
        assert not exact.in_collision(res.q)
    assert solved >= 990


def test_resolve_keeps_free_pose_and_moves_little(models):
    kin, caps, exact = models("theo")
    q = kin.neutral()
    res = resolve(caps, q, exact)
    assert res.iterations == 0 and np.array_equal(res.q, q)
    crossed = np.array(ARMS_CROSSED["theo"])
    res = resolve(caps, crossed, exact)
    assert caps.check(res.q).collision_free and res.moved > 0.05


def test_resolve_reports_failure(models):
    kin, caps, exact = models("theo")
    with pytest.raises(ResolveError, match="after 0 iterations") as info:
        resolve(caps, np.array(ARMS_CROSSED["theo"]), exact, max_iterations=0)
    assert info.value.pairs and info.value.penetration > 0
