"""Capsule checks on the real robots: ours (coal) vs the numpy reference, hand-built poses, filters."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.fcl_capsules import FclCapsuleChecker
from lwl2_ros.core.collision.segment_distance import capsule_signed_distance
from lwl2_ros.core.errors import CapsuleFileError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.robot_spec import load_robot


def test_ours_matches_numpy_reference(robot_name, models, rng):
    _, caps, _ = models(robot_name)
    poses = caps.kin.random_poses(400, rng)
    ours = caps.distances_many(poses)  # (400, n_pairs)
    ref = np.array([caps.reference_distances(q) for q in poses])
    assert np.abs(ours - ref).max() < 1e-9
    assert (ours < 0).any(), "random poses should include collisions"
    np.testing.assert_allclose(caps.min_distance_many(poses), ref.min(axis=1), atol=1e-9)


def test_reference_per_pair_scalar(models, rng):
    _, caps, _ = models("theo")
    q = caps.kin.random_poses(1, rng)[0]
    seg = caps.segments(q)
    scalar = [capsule_signed_distance(seg[i], caps.radii[i], seg[j], caps.radii[j]) for i, j in caps.pairs]
    np.testing.assert_allclose(caps.distances(q), scalar, atol=1e-9)


def test_zero_pose_is_free_and_arms_crossed_collide(robot_name, models):
    _, caps, _ = models(robot_name)
    zero = caps.check(caps.kin.neutral())
    assert zero.collision_free and zero.min_distance > 0.01
    crossed = caps.check(np.array(ARMS_CROSSED[robot_name]))
    assert not crossed.collision_free
    assert crossed.min_distance < -0.01
    assert any(("hand" in p or "wr_p" in p) for p in crossed.colliding)  # COMAN's r_hand, Theo's *_arm_wr_p


def test_pair_counts_and_filter_reasons(models):
    theo = models("theo")[1]
    # Theo: 30 capsules fitted to ROBOTIS' meshes (tools/fit_capsules.py), 338 pairs pass the filter
    assert len(theo.capsules) == 30 and len(theo.pairs) == 338
    reasons = {frozenset((a, b)): why for a, b, why in theo.selection.excluded}
    assert reasons[frozenset(("chest_0", "chest_1"))] == "same link"
    assert "joint(s) apart" in reasons[frozenset(("pelvis_0", "chest_0"))]
    assert reasons[frozenset(("l_arm_sh_p2_0", "l_arm_el_y_0"))] == "1 joint(s) apart"
    assert reasons[frozenset(("l_arm_wr_p", "l_arm_grip"))] == "same link" or \
        reasons[frozenset(("l_arm_wr_p", "l_arm_grip"))] == "1 joint(s) apart"
    assert not any(why.startswith("overlap") for why in reasons.values())  # no fitted capsules touch at q = 0
    coman = models("coman")[1]
    why = {frozenset((a, b)): w for a, b, w in coman.selection.excluded}
    assert why[frozenset(("r_elbow_forearm", "r_hand"))].startswith("rigid")  # wrist joints are locked
    assert why[frozenset(("pelvis", "torso"))].startswith("overlap at q=0")
    assert len(coman.pairs) == 35


def test_margin_and_allow_list(models):
    kin = models("theo")[0]
    q = kin.neutral()
    plain = CapsuleModel(kin)
    clearance = plain.check(q).min_distance
    strict = CapsuleModel(kin, margin=clearance + 0.01)
    assert not strict.check(q).collision_free and not strict.is_free(q)
    with pytest.raises(CapsuleFileError, match="margin"):
        CapsuleModel(kin, margin=-1.0)


def test_allowed_pairs_from_robot_yaml(tmp_path):
    folder = tmp_path / "theo"
    shutil.copytree(load_robot("theo").folder, folder)
    text = (folder / "robot.yaml").read_text().replace("allowed_pairs: []", "allowed_pairs: [[head_p_0, l_arm_wr_p]]")
    (folder / "robot.yaml").write_text(text)
    caps = CapsuleModel(RobotKinematics(load_robot(folder)))
    assert len(caps.pairs) == 337 and "l_arm_wr_p|head_p_0" not in caps.pair_names


@pytest.mark.parametrize("content, match", [
    ("capsules: []", "non-empty 'capsules' list"),
    ("capsules: [{name: a, link: chest_link, a: [0, 0], b: [0, 0, 1], radius: 0.1}]", "expected 3"),
    ("capsules: [{name: a, link: chest_link, a: [0, 0, 0], b: [0, 0, 1], radius: -1}]", "radius must be > 0"),
    ("capsules: [{name: a, link: chest_link, a: [0, 0, 0], b: [0, 0, 1]}]", "missing"),
    ("capsules: [{name: a, link: nowhere, a: [0, 0, 0], b: [0, 0, 1], radius: 0.1}]", "capsule 'a'.*nowhere"),
    ("capsules: {{{", "not valid YAML"),
])
def test_malformed_capsule_file(tmp_path, content, match):
    folder = tmp_path / "theo"
    shutil.copytree(load_robot("theo").folder, folder)
    (folder / "capsules.yaml").write_text(content)
    with pytest.raises(CapsuleFileError, match=match):
        CapsuleModel(RobotKinematics(load_robot(folder)))


def test_missing_capsule_file(tmp_path):
    folder = tmp_path / "theo"
    shutil.copytree(load_robot("theo").folder, folder)
    (folder / "capsules.yaml").unlink()
    with pytest.raises(CapsuleFileError, match="not found"):
        load_robot(folder).capsules()


def test_python_fcl_peer_agrees_roughly(models, rng):
    _, caps, _ = models("theo")
    fcl_caps = FclCapsuleChecker(caps)
    for q in caps.kin.random_poses(20, rng):
        # python-fcl's GJK is approximate for capsules (DESIGN §7: off by up to ~3 cm)
        assert np.abs(fcl_caps.distances(q) - caps.reference_distances(q)).max() < 0.05
