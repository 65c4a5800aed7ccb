"""Exact URDF-geometry checks: coal and python-fcl agree; the capsules enclose the geometry."""

from __future__ import annotations

import numpy as np
from known_poses import ARMS_CROSSED

from lwl2_ros.core.collision.enclosure import check_enclosure
from lwl2_ros.core.collision.exact_collision import FclExactChecker


def test_coal_and_python_fcl_verdicts_agree(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    fcl_check = FclExactChecker(kin, exact)
    poses = np.vstack([kin.random_poses(300, rng), [kin.neutral(), ARMS_CROSSED[robot_name]]])
    coal_v = np.array([exact.in_collision(q) for q in poses])
    fcl_v = np.array([fcl_check.in_collision(q) for q in poses])
    assert np.array_equal(coal_v, fcl_v)
    assert coal_v.any() and not coal_v.all()
    assert coal_v[-1] and not coal_v[-2]
    for q in poses[coal_v][:20]:
        assert exact.colliding_pairs(q) == fcl_check.colliding_pairs(q)


def test_python_fcl_broad_phase_loses_no_pair(robot_name, models, rng):
    """The bounding-sphere broad phase only skips pairs that cannot touch: same pairs as all-pairs narrow phase."""
    import fcl

    kin, caps, exact = models(robot_name)
    checker = FclExactChecker(kin, exact)
    poses = np.vstack([kin.random_poses(100, rng), [ARMS_CROSSED[robot_name]]])
    for q in poses:
        kin.forward(q)
        for obj, fid, origin in zip(checker._objects, checker.spheres.frames, checker._origins):
            m = kin.data.oMf[fid].homogeneous @ origin
            obj.setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))
        every = [checker.pair_names[k] for k, (i, j) in enumerate(checker.pairs)
                 if fcl.collide(checker._objects[i], checker._objects[j], fcl.CollisionRequest(),
                                fcl.CollisionResult()) > 0]
        assert checker.colliding_pairs(q) == every


def test_capsules_enclose_the_collision_geometry(robot_name, models):
    kin, caps, exact = models(robot_name)
    report = check_enclosure(caps.capsules, caps.urdf.collisions)
    assert report.enclosed, report.offenders()
    assert len(report.excess) == len(exact.names)


def test_exact_collision_implies_capsule_collision(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    poses = kin.random_poses(1000, rng)
    exact_hit = np.array([exact.in_collision(q) for q in poses])
    capsule_hit = caps.min_distance_many(poses) < 0
    assert exact_hit.any()
    assert not np.any(exact_hit & ~capsule_hit)


def test_enclosure_reports_offenders(models):
    _, caps, _ = models("theo")
    shrunk = [c.__class__(c.name, c.link, c.a, c.b, c.radius * 0.5) for c in caps.capsules]
    report = check_enclosure(shrunk, caps.urdf.collisions)
    assert not report.enclosed and any("sticks out" in o for o in report.offenders())


def test_coal_broad_phase_verdict_matches_every_pair(robot_name, models, rng):
    """in_collision (coal's AABB tree) says True exactly when the all-pairs pass finds a colliding pair."""
    kin, caps, exact = models(robot_name)
    poses = np.vstack([kin.random_poses(400, rng), [kin.neutral(), ARMS_CROSSED[robot_name]]])
    verdicts = np.array([exact.in_collision(q) for q in poses])
    every = np.array([bool(exact.colliding_pairs(q)) for q in poses])
    assert np.array_equal(verdicts, every)
    assert verdicts.any() and not verdicts.all()
