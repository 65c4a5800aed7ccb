"""The trained artifacts shipped in models/<robot>/: they load without torch, fit their robot, are signed for its
current safety model with every file in their checksums, and the pose graph is connected in practice; one clip
through the shipped LWL² model gives feasible targets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwl2_ros.core.data.model_manifest import MODEL_FILES, REQUIRED_FILES
from lwl2_ros.core.retarget.features import pose_features, skeleton_hip_line
from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup, PoseBank
from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.robot.robot_spec import load_robot
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.safety_model import check_recorded
from lwl2_ros.io.mocap import load_clip
from lwl2_ros.io.model_artifacts import ModelArtifactError, load_model_folder


@pytest.mark.parametrize("method", ["lwl2", "ale"])
def test_shipped_model_loads_and_fits_its_robot(robot_name, method, models):
    kin, _, _ = models(robot_name)
    art = load_model_folder(load_robot(robot_name).folder / method, robot=kin)
    assert art.manifest["robot"] == robot_name and tuple(art.joint_names) == tuple(kin.joint_names)
    assert art.bank_q.shape[1] == kin.n and len(art.bank_q) >= 100_000
    other = "coman" if robot_name == "theo" else "theo"
    with pytest.raises(ModelArtifactError, match=other):
        load_model_folder(load_robot(robot_name).folder / method, robot=other)


@pytest.mark.parametrize("method", ["lwl2", "ale"])
def test_shipped_model_is_signed_for_the_current_safety_model(robot_name, method, models):
    """Fails once the capsules, margin, meshes or limits change without the models being checked again: run
    `lwl2 model verify --robot R --model models/R/<method>` (it re-signs when every pose passes) or rebuild."""
    kin, _, _ = models(robot_name)
    folder = load_robot(robot_name).folder / method
    manifest = json.loads((folder / "manifest.json").read_text())
    check_recorded(manifest, kin, folder / "manifest.json", folder)
    present = {k for k, name in MODEL_FILES.items() if (folder / name).exists()}
    assert set(manifest["files"]) == present and set(REQUIRED_FILES) <= present
    assert ("pose_graph" in present) == (method == "lwl2")


def test_shipped_graph_and_lookup(robot_name, models):
    kin, caps, exact = models(robot_name)
    folder = load_robot(robot_name).folder / "lwl2"
    graph = PoseGraph.load(folder / "pose_graph.npz", FeasibilityChecker(kin, caps, exact))
    assert graph.n_nodes == 10_000 and graph.summary()["largest_component_share"] > 0.99
    art = load_model_folder(folder, robot=kin)
    checker = FeasibilityChecker(kin, caps, exact)
    lookup = Lwl2Lookup(PoseBank(art.bank_q, art.bank_z.astype(float), checker), checker)
    skel = load_clip("punch")
    z = art.encode_human(pose_features(skel.keypoint_positions()[::10], skeleton_hip_line(skel)[::10]))
    for code in z:
        found = lookup.query(code)
        assert found.k in lookup.possible_k and checker.is_feasible(found.q)
        assert np.all(np.isfinite(found.q))
