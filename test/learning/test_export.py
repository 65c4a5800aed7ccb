"""Export to a model folder: ONNX matches torch, the checkpoint round-trips, the ALE baseline exports too."""

from __future__ import annotations

import json

import numpy as np
import onnxruntime as ort
import pytest
import torch

from lwl2_ros.core.retarget.features import FeatureStats
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.io.dataset_store import DatasetStore
from lwl2_ros.io.model_artifacts import load_model_folder
from lwl2_ros.learning.checkpoint import (
    CheckpointError,
    CheckpointMismatchError,
    load_checkpoint,
    save_checkpoint,
)
from lwl2_ros.learning.config import AleConfig, TrainConfig, WaeConfig
from lwl2_ros.learning.export import FILES, run_time_modules, sha256_file
from lwl2_ros.learning.pipeline import train_and_export

TRAIN = TrainConfig(steps=30, batch_size=32, paired_batch_size=16, eval_every=10, patience=0, threads=1)


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> DatasetStore:
    root = tmp_path_factory.mktemp("store")
    build_dataset(BuildSettings(n_robot=300, n_human_model=200, clips=["walk"]), root, log=lambda s: None)
    return DatasetStore(root, "theo")


@pytest.fixture(scope="module")
def wae_run(store, tmp_path_factory):
    cfg = WaeConfig(latent_dim=3, width=32, blocks=1, discriminator_width=16)
    return train_and_export(store, cfg, TRAIN, tmp_path_factory.mktemp("model") / "lwl2")


def test_onnx_matches_torch_and_manifest(wae_run, store):
    out, manifest = wae_run.out_dir, wae_run.manifest
    assert manifest["method"] == "lwl2" and manifest["robot"] == "theo" and manifest["latent_dim"] == 3
    assert len(manifest["joint_names"]) == 13 and manifest["data"]["licenses"]
    for key, name in FILES.items():
        assert manifest["files"][key]["file"] == name
        assert manifest["files"][key]["sha256"] == sha256_file(out / name)
    assert json.loads((out / "manifest.json").read_text())["metrics"]["steps"] == 30
    stats = {k: FeatureStats.from_dict(v) for k, v in manifest["statistics"].items()}
    modules = run_time_modules(wae_run.result.model, stats)
    rng = np.random.default_rng(3)
    inputs = {"encoder_human": store.load_stage("mocap_domain")["human_features"][:64].astype(np.float32),
              "encoder_robot": store.load_stage("robot_domain")["robot_q"][:64].astype(np.float32),
              "decoder_robot": rng.standard_normal((17, 3)).astype(np.float32)}
    for key, x in inputs.items():
        sess = ort.InferenceSession(str(out / FILES[key]), providers=["CPUExecutionProvider"])
        got = sess.run(None, {sess.get_inputs()[0].name: x})[0]
        with torch.no_grad():
            want = modules[key](torch.from_numpy(x)).numpy()
        assert got.shape == want.shape and np.abs(got - want).max() <= 1e-5
    # the graphs take raw inputs: the z-scoring is inside
    with torch.no_grad():
        z = wae_run.result.model.encode("robot", torch.from_numpy(stats["robot_q"].apply(inputs["encoder_robot"])
                                                                  .astype(np.float32))).numpy()
    bank = np.load(out / FILES["pose_bank"])
    assert bank["q"].dtype == np.float32 and bank["q"].shape == (len(store.load_stage("robot_domain")["robot_q"]), 13)
    assert np.abs(bank["z"][:64] - z).max() <= 1e-5


def test_checkpoint_round_trip_and_errors(wae_run, tmp_path):
    path = wae_run.out_dir / "checkpoint.pt"
    ckpt = load_checkpoint(path, robot="theo", joint_names=wae_run.manifest["joint_names"])
    assert ckpt.step == 30 and ckpt.config() == wae_run.result.model.config
    assert ckpt.training_config() == TRAIN and "cross_hand_mm" in ckpt.metrics
    model = ckpt.build_model()
    x = torch.randn(5, 15)
    with torch.no_grad():
        assert torch.equal(model.encode("human", x), wae_run.result.model.encode("human", x))
    with pytest.raises(CheckpointMismatchError, match="not 'coman'"):
        load_checkpoint(path, robot="coman")
    with pytest.raises(CheckpointMismatchError, match="joints"):
        load_checkpoint(path, joint_names=["a"])
    data = path.read_bytes()
    (tmp_path / "cut.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_checkpoint(tmp_path / "cut.pt")
    ckpt.schema_version = 99
    save_checkpoint(ckpt, tmp_path / "v99.pt")
    with pytest.raises(CheckpointMismatchError, match="schema version 99"):
        load_checkpoint(tmp_path / "v99.pt")
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(tmp_path / "none.pt")


def test_ale_exports_its_own_folder(store, tmp_path):
    run = train_and_export(store, AleConfig(latent_dim=2, width=32, blocks=1), TRAIN, tmp_path / "ale")
    assert run.manifest["method"] == "ale" and run.result.model.method == "ale"
    assert run.result.checkpoint.method == "ale"
    art = load_model_folder(tmp_path / "ale", "theo")
    assert art.method == "ale" and art.latent_dim == 2
    feats = store.load_stage("paired")["human_features"][:8]
    z = art.encode_human(feats)
    stats = FeatureStats.from_dict(run.manifest["statistics"]["human_features"])
    with torch.no_grad():  # the exported encoder gives the posterior mean
        mean = run.result.model.encode("human", torch.from_numpy(stats.apply(feats).astype(np.float32))).numpy()
    assert np.abs(z - mean).max() <= 1e-5
    assert load_checkpoint(tmp_path / "ale" / "checkpoint.pt").config() == AleConfig(latent_dim=2, width=32, blocks=1)
