"""Every robot folder has the promised files and loads in Pinocchio, PyBullet and python-fcl."""

from __future__ import annotations

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core.collision.exact_collision import FclExactChecker
from lwl2_ros.core.robot.robot_spec import available_robots, load_robot
from lwl2_ros.sim.pybullet_robot import PyBulletRobot


def test_both_robots_are_found():
    assert {"theo", "coman"} <= set(available_robots())


@pytest.mark.parametrize("name", available_robots())
def test_folder_layout(name):
    spec = load_robot(name)
    for path in (spec.urdf_path, spec.capsules_path, spec.folder / "README.md", spec.folder / "LICENSE"):
        assert path.is_file(), f"{path} missing"
    assert len(spec.capsules()) >= 2
    assert set(spec.joints_of_interest) >= {"root", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow",
                                            "l_hand"}


@pytest.mark.parametrize("name", ["theo", "coman"])
def test_loads_in_pinocchio_pybullet_and_fcl(name, models):
    kin, caps, exact = models(name)
    assert kin.n == len(kin.spec.controlled_joints)
    with PyBulletRobot(kin.spec) as sim:
        assert set(kin.spec.controlled_joints) <= set(sim.joint_index)
        sim.set_pose(kin.neutral())
        # at q = 0 only pairs the filter skips may touch (Theo's closed gripper fingers do, on one rigid body)
        assert sim.self_contacts(exact.link_pairs) == []
        skipped = {frozenset((a, b)) for a, b, _ in exact.selection.excluded}
        names = dict(zip(exact.names, exact.links))
        skipped_links = {frozenset((names[a], names[b])) for a, b in map(tuple, skipped) if a in names and b in names}
        assert all(frozenset(c) in skipped_links for c in sim.self_contacts())
        sim.set_pose(np.array(ARMS_CROSSED[name]))
        contacts = sim.self_contacts(exact.link_pairs)
        assert contacts and all(frozenset(c) in exact.link_pairs for c in contacts)
    fcl_check = FclExactChecker(kin, exact)
    assert len(fcl_check.names) == len(caps.urdf.collisions) and not fcl_check.in_collision(kin.neutral())
    assert np.isfinite(caps.check(kin.neutral()).min_distance)


def test_theo_controls_the_documented_joints():
    spec = load_robot("theo")
    assert spec.controlled_joints == ("torso_y", "r_arm_sh_p1", "r_arm_sh_r", "r_arm_sh_p2", "r_arm_el_y",
                                      "r_arm_wr_r", "r_arm_wr_y", "l_arm_sh_p1", "l_arm_sh_r", "l_arm_sh_p2",
                                      "l_arm_el_y", "l_arm_wr_r", "l_arm_wr_y")
    coman = load_robot("coman")
    assert len(coman.controlled_joints) == 12 and "WaistLat" not in coman.controlled_joints
