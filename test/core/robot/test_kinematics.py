"""Kinematics on Pinocchio against PyBullet's FK, Jacobians against finite differences, bad input."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from lwl2_ros.core.errors import Lwl2Error, PoseError, RobotModelError, RobotNotFoundError, UrdfError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.robot_spec import load_robot
from lwl2_ros.sim.pybullet_robot import PyBulletRobot


def test_zero_pose_matches_tabulated_joints_of_interest(robot_name, models):
    kin = models(robot_name)[0]
    expected = {
        "theo": [[0.0, -0.245, 0.2915], [0.03, -0.432, 0.3485], [0.285, -0.417, 0.2915],
                 [0.0, 0.245, 0.2915], [0.03, 0.432, 0.3485], [0.285, 0.417, 0.2915]],
        "coman": [[0.0053, -0.1558, 0.3243], [0.0203, -0.1558, 0.1443], [0.0053, -0.1558, -0.0504],
                  [0.0053, 0.1558, 0.3243], [0.0203, 0.1558, 0.1443], [0.0053, 0.1558, -0.0504]],
    }[robot_name]
    np.testing.assert_allclose(kin.joi_positions(np.zeros(kin.n)), expected, atol=6e-5)
    assert kin.n == {"theo": 13, "coman": 12}[robot_name]


def test_fk_matches_pybullet(robot_name, models, rng):
    kin = models(robot_name)[0]
    with PyBulletRobot(kin.spec) as sim:
        links = [name for name in sim.link_index if name != kin.spec.base_link]
        for q in kin.random_poses(20, rng):
            sim.set_pose(q)
            ours = kin.frame_positions(q, links)
            theirs = np.array([sim.link_position(name) for name in links])
            np.testing.assert_allclose(ours, theirs, atol=1e-6)


def test_pin_q_index_places_each_controlled_joint(robot_name, models, rng):
    kin = models(robot_name)[0]
    q = kin.random_poses(1, rng)[0]
    qp = kin.to_pin(q)
    np.testing.assert_array_equal(qp[kin.pin_q_index], q)
    for c, name in enumerate(kin.joint_names):  # the index is the joint's own slot in Pinocchio's q
        assert kin.model.joints[kin.model.getJointId(name)].idx_q == kin.pin_q_index[c]


def test_fk_many_equals_single(models, rng):
    kin = models("theo")[0]
    qs = kin.random_poses(5, rng)
    many = kin.joi_positions_many(qs)
    for k, q in enumerate(qs):
        np.testing.assert_allclose(many[k], kin.joi_positions(q))


def test_frame_jacobian_matches_finite_differences(robot_name, models, rng):
    kin = models(robot_name)[0]
    eps = 1e-6
    for frame in kin.spec.joints_of_interest.values():
        q = kin.random_poses(1, rng)[0]
        jac = kin.frame_jacobian(q, frame)  # (6, n)
        base = kin.frame_placement(q, frame)
        for i in range(kin.n):
            dq = np.zeros(kin.n)
            dq[i] = eps
            plus = kin.frame_placement(q + dq, frame)
            np.testing.assert_allclose((plus[:3, 3] - base[:3, 3]) / eps, jac[:3, i], atol=1e-5)
            # angular: R_plus R^T ≈ I + [ω]× eps
            skew = (plus[:3, :3] @ base[:3, :3].T - np.eye(3)) / eps
            omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
            np.testing.assert_allclose(omega, jac[3:, i], atol=1e-5)


def test_point_jacobian_matches_finite_differences(models, rng):
    kin = models("theo")[0]
    q = kin.random_poses(1, rng)[0]
    frame = "r_arm_el_y_link"
    local = np.array([0.1, -0.02, -0.05])
    placement = kin.frame_placement(q, frame)
    point = placement[:3, :3] @ local + placement[:3, 3]
    jac = kin.point_jacobian(q, frame, point)
    eps = 1e-6
    for i in range(kin.n):
        dq = np.zeros(kin.n)
        dq[i] = eps
        m = kin.frame_placement(q + dq, frame)
        np.testing.assert_allclose((m[:3, :3] @ local + m[:3, 3] - point) / eps, jac[:, i], atol=1e-5)


def test_limits_are_the_tabulated_ones(models):
    kin = models("theo")[0]
    assert kin.joint_names[0] == "torso_y"
    assert kin.lower[0] == pytest.approx(-1.885, abs=1e-3) and kin.upper[4] == pytest.approx(1.2566, abs=1e-4)
    assert np.all(kin.velocity_limit == pytest.approx(6.5))
    coman = models("coman")[0]
    i = coman.joint_names.index("RElbj")
    assert (coman.lower[i], coman.upper[i]) == pytest.approx((-2.3562, 0.0))


def test_bad_poses_raise_clear_errors(models):
    kin = models("theo")[0]
    with pytest.raises(PoseError, match=r"shape \(12,\), expected \(13,\)"):
        kin.check_pose(np.zeros(12))
    q = np.zeros(13)
    q[3] = np.nan
    with pytest.raises(PoseError, match="NaN"):
        kin.check_pose(q)
    q = np.zeros(13)
    q[4] = 2.0
    with pytest.raises(PoseError, match="r_arm_el_y=2.0000"):
        kin.check_pose(q)
    assert issubclass(PoseError, Lwl2Error)


def test_unknown_robot():
    with pytest.raises(RobotNotFoundError, match="unknown robot 'atlas'.*coman.*theo"):
        load_robot("atlas")


@pytest.fixture
def robot_copy(tmp_path):
    folder = tmp_path / "theo_copy"
    shutil.copytree(load_robot("theo").folder, folder)
    return folder


def test_urdf_that_fails_to_parse(robot_copy):
    (robot_copy / "theo.urdf").write_text("<robot name='x'><link name='a'>")
    with pytest.raises(UrdfError, match="theo.urdf"):
        RobotKinematics(load_robot(robot_copy))


def test_unknown_controlled_joint(robot_copy):
    cfg = (robot_copy / "robot.yaml").read_text().replace("controlled_joints: [torso_y,",
                                                          "controlled_joints: [torso_x,")
    (robot_copy / "robot.yaml").write_text(cfg)
    with pytest.raises(RobotModelError, match="torso_x"):
        RobotKinematics(load_robot(robot_copy))


def test_joint_selection_switch(models):
    kin = RobotKinematics(load_robot("theo").with_joints("theo_15_all_arm"))
    assert kin.n == 15 and "r_arm_wr_p" in kin.joint_names
    with pytest.raises(RobotModelError, match="no joint selection 'nope'"):
        load_robot("theo").with_joints("nope")
