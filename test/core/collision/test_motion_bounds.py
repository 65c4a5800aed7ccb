"""The distance-change bounds: no pair's distance changes by more than B @ |Δq| between two poses, for the
capsules and for the bounding-sphere centres, on both robots and on a robot with a prismatic joint."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from lwl2_ros.core.collision.bounding_spheres import BoundingSpheres
from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.collision.motion_bounds import capsule_motion_bounds
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.robot_spec import load_robot
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


def assert_bounds_hold(kin, caps, spheres, checker, rng, pairs_of_poses: int = 150) -> None:
    b_caps, b_spheres = capsule_motion_bounds(checker), spheres.motion_bounds()
    assert b_caps.shape == (len(caps.pairs), kin.n) and b_spheres.shape == (len(spheres.pairs), kin.n)
    assert (b_caps >= 0).all() and (b_caps.max(axis=1) > 0).all()  # every pair can move
    tight = 0.0
    for scale in (0.01, 0.1, 1.0):  # short and long moves
        for _ in range(pairs_of_poses // 3):
            q0 = kin.random_poses(1, rng)[0]
            q1 = np.clip(q0 + rng.normal(0.0, scale, kin.n), kin.lower, kin.upper)
            dq = np.abs(q1 - q0)
            for dist, bound in ((caps.distances, b_caps), (spheres.gaps, b_spheres)):
                change, allowed = np.abs(dist(q1) - dist(q0)), bound @ dq
                assert (change <= allowed + 1e-9).all(), (change - allowed).max()
                tight = max(tight, float((change / np.maximum(allowed, 1e-12)).max()))
    assert tight > 0.2  # the bounds are not vacuous: some pair moves by a good share of its bound


def test_bounds_hold(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    checker = FeasibilityChecker(kin, caps, exact)
    assert_bounds_hold(kin, caps, BoundingSpheres(kin, exact), checker, rng)


def test_bounds_hold_with_a_prismatic_joint(tmp_path, rng):
    """Theo with its elbows sliding instead of turning: the bounds still hold (the joint moves its points
    at its own speed and lengthens the chain above by its travel)."""
    folder = tmp_path / "theo_slide"
    shutil.copytree(load_robot("theo").folder, folder)
    urdf = folder / "theo.urdf"
    text = urdf.read_text()
    for joint in ("r_arm_el_y", "l_arm_el_y"):
        text = text.replace(f'<joint name="{joint}" type="revolute">', f'<joint name="{joint}" type="prismatic">')
    urdf.write_text(text)
    kin = RobotKinematics(load_robot(folder))
    assert any("Prismatic" in kin.model.joints[j].shortname() or kin.model.joints[j].shortname().startswith(
        "JointModelP") for j in range(1, kin.model.njoints))
    caps = CapsuleModel(kin)
    exact = CoalExactChecker(kin, caps.urdf)
    assert_bounds_hold(kin, caps, BoundingSpheres(kin, exact), FeasibilityChecker(kin, caps, exact), rng, 90)


def test_sphere_radius_of_unknown_geometry_is_refused():
    from lwl2_ros.core.collision.bounding_spheres import bounding_radius
    from lwl2_ros.core.errors import UrdfError
    from lwl2_ros.core.robot.urdf_model import CollisionPrimitive

    with pytest.raises(UrdfError, match="no bounding sphere for 'cone'"):
        bounding_radius(CollisionPrimitive("hand", 0, "cone", (), np.eye(4)))
    with pytest.raises(UrdfError, match="not a mesh"):  # a mesh primitive without its file
        bounding_radius(CollisionPrimitive("hand", 0, "mesh", (1.0, 1.0, 1.0), np.eye(4)))
