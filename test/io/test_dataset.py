"""`lwl2 dataset build` on tiny sizes: three stages, manifest, restart, bad stores."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwl2_ros.cli.main import main
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.io.dataset_store import DatasetError, DatasetStore


def test_build_tiny_dataset_and_restart(tmp_path, models):
    logs: list[str] = []
    settings = BuildSettings(robot="theo", clips=["punch", "walk"], n_robot=300, n_human_model=200, seed=1)
    manifest = build_dataset(settings, tmp_path, log=logs.append)
    stages = manifest["stages"]
    assert set(stages) == {"paired", "model_pairs", "robot_domain", "mocap_domain"}
    assert stages["model_pairs"]["counts"]["robot_q"] == 0  # off by default in the library (the CLI asks for them)
    assert stages["robot_domain"]["counts"]["robot_q"] == 300
    assert stages["paired"]["licenses"] == ["zlib (pybullet_data) / DeepMimic clips"]
    assert {c["source"].split("/")[-1] for c in stages["paired"]["clips"]} == {"humanoid3d_punch.txt",
                                                                               "humanoid3d_walk.txt"}
    store = DatasetStore(tmp_path, "theo")
    paired = store.load_stage("paired")
    kin, caps, exact = models("theo")
    assert paired["human_features"].shape[1] == 15 and paired["robot_q"].shape[1] == 13
    assert np.all(paired["ik_error"] <= settings.max_pair_error_m)
    assert all(caps.min_distance(q)[0] >= 0 and not exact.in_collision(q) for q in paired["robot_q"])
    robot = store.load_stage("robot_domain")
    assert all(kin.within_limits(q) and caps.min_distance(q)[0] >= 0 for q in robot["robot_q"][:100])
    mocap = store.load_stage("mocap_domain")
    assert (mocap["origin"] == 1).sum() == 200
    stats = manifest["statistics"]["human_features"]
    assert len(stats["mean"]) == 15 and min(stats["std"]) > 0
    logs.clear()
    build_dataset(settings, tmp_path, log=logs.append)
    assert sum("skipped" in line for line in logs) == 4


def test_model_pairs_join_the_glue_set(tmp_path, models):
    """IK-retargeted human arm model samples: feasible, within the error bound, in the training glue set
    (never held out) and drawn at the configured share of each glue batch."""
    from lwl2_ros.learning.config import TrainConfig
    from lwl2_ros.learning.data import MixedBatches, TrainData, make_splits

    settings = BuildSettings(robot="theo", clips=["punch"], n_robot=200, n_human_model=100, n_model_pairs=60, seed=2)
    manifest = build_dataset(settings, tmp_path, log=lambda line: None)
    n_model = manifest["stages"]["model_pairs"]["counts"]["robot_q"]
    assert 30 <= n_model <= 60
    store = DatasetStore(tmp_path, "theo")
    pairs = store.load_stage("model_pairs")
    kin, caps, exact = models("theo")
    assert np.all(pairs["ik_error"] <= settings.max_pair_error_m)
    assert all(kin.within_limits(q) and caps.min_distance(q)[0] >= caps.margin and not exact.in_collision(q)
               for q in pairs["robot_q"])
    data = TrainData.from_store(store)
    n_clip = manifest["stages"]["paired"]["counts"]["robot_q"]
    assert len(data.paired_robot) == n_clip + n_model and data.paired_generated.sum() == n_model
    splits = make_splits(data, TrainConfig(holdout_fraction=0.3))
    assert len(splits.paired_val) > 0 and not data.paired_generated[splits.paired_val].any()
    generated = data.paired_generated[splits.paired_train]
    batches = MixedBatches(splits.paired_train[~generated], splits.paired_train[generated], 16, 0.25)
    rows = batches.batch(np.random.default_rng(0))
    assert len(rows) == 16 and data.paired_generated[rows].sum() == 4


def test_cli_and_bad_store(tmp_path, capsys):
    assert main(["dataset", "build", "--robot", "coman", "walk", "--store", str(tmp_path), "--robot-poses", "50",
                 "--human-poses", "20", "--model-pairs", "8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert data["robot_domain"] == 50 and data["paired"] > 0 and 0 < data["model_pairs"] <= 8
    (tmp_path / "coman" / "manifest.json").write_text("{not json")
    with pytest.raises(DatasetError, match="unreadable manifest"):
        DatasetStore(tmp_path, "coman").manifest()
    with pytest.raises(DatasetError, match="no stage 'paired'"):
        DatasetStore(tmp_path / "empty", "theo").load_stage("paired")
    assert main(["dataset", "build", "--robot", "theo", "no_such_clip", "--store", str(tmp_path)]) == 1
    assert "no DeepMimic clip named 'no_such_clip'" in capsys.readouterr().err
