"""`lwl2 train` end to end on a tiny store: JSON fields, the model folder, and the missing-store message."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.io.model_artifacts import load_model_folder


def test_train_json_and_model_folder(tmp_path, capsys):
    build_dataset(BuildSettings(n_robot=300, n_human_model=200, clips=["walk"]), tmp_path / "store",
                  log=lambda s: None)
    out = tmp_path / "model"
    assert main(["train", "--robot", "theo", "--store", str(tmp_path / "store"), "--steps", "30", "--out", str(out),
                 "--latent-dim", "3", "--threads", "1", "--json"]) == 0
    text = capsys.readouterr().out
    data = json.loads(text.strip().splitlines()[-1])
    assert {"robot", "method", "out", "seconds", "latent_dim", "steps", "best_step", "stopped_by", "ladpp", "metrics",
            "files"} <= data.keys()
    assert data["robot"] == "theo" and data["method"] == "lwl2" and data["steps"] == 30 and data["latent_dim"] == 3
    assert data["ladpp"] is True
    m = data["metrics"]
    for key in ("rec_robot_rad", "rec_human_deg", "cross_rad", "cross_hand_mm", "knn1_hand_mm", "consensus"):
        assert isinstance(m[key], float) and m[key] >= 0, key
    assert "mocap → robot (decoder), hands (FK)" in text
    art = load_model_folder(data["out"], "theo")
    assert art.latent_dim == 3 and sorted(data["files"]) == sorted(art.manifest["files"])


def test_missing_store_says_how_to_build(tmp_path, capsys):
    assert main(["train", "--robot", "coman", "--store", str(tmp_path / "empty"), "--steps", "5"]) == 1
    err = capsys.readouterr().err
    assert "no dataset for robot 'coman'" in err and "lwl2 dataset build --robot coman" in err
    assert main(["train", "--robot", "theo", "--store", str(tmp_path), "--latent-dim", "0"]) == 1
    assert "WaeConfig.latent_dim must be an integer in [1, 64]" in capsys.readouterr().err
