"""Loading a model folder at run time: no torch, outputs as exported, and a clear error for each bad folder."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.io.dataset_store import DatasetStore
from lwl2_ros.io.model_artifacts import ModelArtifactError, ModelFolderMissingError, load_model_folder

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    from lwl2_ros.learning.config import TrainConfig, WaeConfig
    from lwl2_ros.learning.pipeline import train_and_export

    root = tmp_path_factory.mktemp("store")
    build_dataset(BuildSettings(n_robot=300, n_human_model=200, clips=["walk"]), root, log=lambda s: None)
    out = tmp_path_factory.mktemp("model") / "lwl2"
    train_and_export(DatasetStore(root, "theo"), WaeConfig(latent_dim=3, width=16, blocks=1, discriminator_width=8),
                     TrainConfig(steps=10, batch_size=32, paired_batch_size=8, eval_every=5, threads=1), out)
    return out


@pytest.fixture
def copy(folder, tmp_path) -> Path:
    dst = tmp_path / "model"
    shutil.copytree(folder, dst)
    return dst


def edit_manifest(path: Path, **changes) -> None:
    doc = json.loads((path / "manifest.json").read_text())
    doc.update(changes)
    (path / "manifest.json").write_text(json.dumps(doc))


def rehash(path: Path, key: str) -> None:
    doc = json.loads((path / "manifest.json").read_text())
    doc["files"][key]["sha256"] = hashlib.sha256((path / doc["files"][key]["file"]).read_bytes()).hexdigest()
    (path / "manifest.json").write_text(json.dumps(doc))


def test_loads_without_torch_in_a_subprocess(folder):
    code = ("import sys, json, numpy as np\n"
            "from lwl2_ros.io.model_artifacts import load_model_folder\n"
            f"art = load_model_folder({str(folder)!r}, 'theo')\n"
            "z = art.encode_human(np.zeros((2, 15)) + 0.2)\n"
            "q = art.decode_robot(z)\n"
            "zb = art.encode_robot(art.bank_q[:5])\n"
            "print(json.dumps({'torch': 'torch' in sys.modules, 'z': list(z.shape), 'q': list(q.shape),\n"
            "                  'bank_diff': float(np.abs(zb - art.bank_z[:5]).max())}))\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out == {"torch": False, "z": [2, 3], "q": [2, 13], "bank_diff": out["bank_diff"]}
    assert out["bank_diff"] <= 1e-6  # the bank codes are the robot encoder's


def test_api_and_robot_check(folder):
    kin = RobotKinematics("theo")
    art = load_model_folder(folder, kin)
    assert art.robot == "theo" and art.method == "lwl2" and art.joint_names == kin.joint_names
    assert art.bank_q.shape[1] == 13 and art.bank_z.shape == (len(art.bank_q), 3) and len(art.bank_q) >= 290
    assert art.manifest["pose_bank"]["poses"] + art.manifest["pose_bank"]["infeasible_dropped"] == 300
    assert art.bank_q.dtype == np.float64  # the stored float32 poses, clipped into the limits
    assert np.all(art.bank_q >= kin.lower) and np.all(art.bank_q <= kin.upper)
    assert art.sessions["encoder_human"].get_session_options().intra_op_num_threads == 1
    assert art.encode_human(np.full(15, 0.1)).shape == (1, 3)  # one pose as a (15,) vector
    with pytest.raises(ModelArtifactError, match=r"human features must have shape \(B, 15\)"):
        art.encode_human(np.zeros((2, 14)))
    with pytest.raises(ModelArtifactError, match="model is for robot 'theo', not 'coman'"):
        load_model_folder(folder, "coman")
    with pytest.raises(ModelArtifactError, match="model is for robot 'theo', not 'coman'"):
        load_model_folder(folder, RobotKinematics("coman"))


def test_one_row_calls_match_batches_and_are_copies(folder, rng):
    """A single row goes through onnxruntime's IO binding (bound buffers): the same codes as a batch, and each
    answer its own array (the buffer is reused)."""
    art = load_model_folder(folder, "theo")
    feats = rng.normal(size=(6, 15))
    batch = art.encode_human(feats)
    ones = [art.encode_human(f) for f in feats]
    np.testing.assert_allclose(np.vstack(ones), batch, rtol=1e-6, atol=1e-6)
    assert not np.shares_memory(ones[0], ones[1])
    np.testing.assert_allclose(art.decode_robot(batch[:1]), art.decode_robot(batch)[:1], rtol=1e-6, atol=1e-6)
    with pytest.raises(ModelArtifactError, match=r"latent codes must have shape"):
        art.decode_robot(np.zeros((1, 5)))


def test_missing_folder_manifest_and_file(copy, tmp_path):
    with pytest.raises(ModelFolderMissingError, match="model folder not found"):
        load_model_folder(tmp_path / "nowhere")
    (copy / "decoder_robot.onnx").unlink()
    with pytest.raises(ModelArtifactError, match="model file missing: .*decoder_robot.onnx"):
        load_model_folder(copy)
    (copy / "manifest.json").unlink()
    with pytest.raises(ModelArtifactError, match="has no manifest.json"):
        load_model_folder(copy)


def test_sha256_mismatch(copy):
    with open(copy / "encoder_human.onnx", "ab") as fh:
        fh.write(b"\0")
    with pytest.raises(ModelArtifactError, match="encoder_human.onnx: sha256 .* does not match"):
        load_model_folder(copy)


def test_corrupt_onnx_and_npz(copy, folder):
    data = (copy / "encoder_robot.onnx").read_bytes()
    (copy / "encoder_robot.onnx").write_bytes(data[: len(data) // 3])
    rehash(copy, "encoder_robot")
    with pytest.raises(ModelArtifactError, match="encoder_robot.onnx: corrupt ONNX model"):
        load_model_folder(copy)
    shutil.copy(folder / "encoder_robot.onnx", copy / "encoder_robot.onnx")
    rehash(copy, "encoder_robot")
    data = (copy / "pose_bank.npz").read_bytes()
    (copy / "pose_bank.npz").write_bytes(data[: len(data) // 2])
    rehash(copy, "pose_bank")
    with pytest.raises(ModelArtifactError, match="pose_bank.npz: corrupt pose bank"):
        load_model_folder(copy)


def test_other_joint_names_schema_and_bad_manifest(copy):
    kin = RobotKinematics("theo")
    names = list(kin.joint_names)
    edit_manifest(copy, joint_names=names[::-1])
    with pytest.raises(ModelArtifactError, match="model joints .* differ from robot 'theo'"):
        load_model_folder(copy, kin)
    edit_manifest(copy, joint_names=names, schema_version=7)
    with pytest.raises(ModelArtifactError, match="model schema version 7, this lwl2_ros reads version 1"):
        load_model_folder(copy)
    (copy / "manifest.json").write_text("{truncated")
    with pytest.raises(ModelArtifactError, match="unreadable manifest"):
        load_model_folder(copy)


def test_stored_bank_poses_are_float32_values_within_the_limits(folder):
    """Export rounds inwards where float32 rounding would put a pose on a limit outside it."""
    kin = RobotKinematics("theo")
    with np.load(folder / "pose_bank.npz") as bank:
        q = bank["q"]
    assert q.dtype == np.float32
    assert np.all(q.astype(float) >= kin.lower) and np.all(q.astype(float) <= kin.upper)


def _flip_byte(path: Path, at: float = 0.5) -> None:
    data = bytearray(path.read_bytes())
    data[int(len(data) * at)] ^= 0x40
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", ["truncated", "bit_flipped"])
def test_a_damaged_bank_or_graph_is_a_clear_error_naming_the_file(copy, damage):
    """A truncated or bit-flipped pose bank or pose graph fails its checksum; with the checksum forged to match, the
    file itself is refused as corrupt: a ModelArtifactError (PoseGraphError for the graph) naming it, no traceback."""
    from lwl2_ros.core.retarget.pose_graph import PoseGraph, PoseGraphError
    from lwl2_ros.io.model_verify import sign_graph
    from lwl2_ros.nodes.robot_models import RobotModels

    models = RobotModels.load("theo")
    art = load_model_folder(copy, models.kin)
    step = models.kin.velocity_limit * models.kin.spec.control_period_s
    PoseGraph(art.bank_q[:40], np.zeros((0, 2)), np.zeros(0), step).save(copy / "pose_graph.npz")  # feasible nodes
    sign_graph(copy / "pose_graph.npz", models.checker, "test")
    assert load_model_folder(copy, models.kin).manifest["files"]["pose_graph"]["file"] == "pose_graph.npz"
    assert PoseGraph.load(copy / "pose_graph.npz", models.checker).n_nodes >= 2
    for key, name in (("pose_bank", "pose_bank.npz"), ("pose_graph", "pose_graph.npz")):
        path = copy / name
        good = path.read_bytes()
        if damage == "truncated":
            path.write_bytes(good[: len(good) // 2])
        else:
            _flip_byte(path, 0.3 if key == "pose_bank" else 0.6)
        with pytest.raises(ModelArtifactError, match=f"{name}: sha256 .* does not match"):
            load_model_folder(copy, models.kin)
        if key == "pose_graph":
            with pytest.raises(PoseGraphError, match=f"{name}: sha256 .* does not match"):
                PoseGraph.load(path, models.checker)
        rehash(copy, key)  # the checksum forged to match the damaged file: the reader itself must refuse it
        if key == "pose_bank":
            with pytest.raises(ModelArtifactError, match=f"{name}: (corrupt pose bank|q .* do not fit)"):
                load_model_folder(copy, models.kin)
        else:
            with pytest.raises(PoseGraphError, match=f"{name}: (not a readable pose graph|nodes|non-finite)"):
                PoseGraph.load(path, models.checker)
        path.write_bytes(good)
        rehash(copy, key)
    load_model_folder(copy, models.kin)  # intact again


def test_an_unlisted_pose_graph_and_a_foreign_safety_model_are_refused(copy):
    kin = RobotKinematics("theo")
    (copy / "pose_graph.npz").write_bytes(b"anything")
    with pytest.raises(ModelArtifactError, match="pose_graph.npz is not in .*checksums"):
        load_model_folder(copy, kin)
    (copy / "pose_graph.npz").unlink()
    doc = json.loads((copy / "manifest.json").read_text())
    recorded = doc["safety_model"]
    doc["safety_model"] = {**recorded, "digest": "0" * 64, "parts": {**recorded["parts"], "capsules": "0" * 64}}
    (copy / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(ModelArtifactError, match=r"another safety model .*the capsule file.*lwl2 model verify"):
        load_model_folder(copy, kin)
    del doc["safety_model"]
    (copy / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(ModelArtifactError, match="records no safety-model digest.*lwl2 model verify"):
        load_model_folder(copy, kin)
    load_model_folder(copy)  # no robot given: the files alone (for tools that inspect a folder)
