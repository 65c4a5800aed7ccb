"""`lwl2 experiment synthetic` and `lwl2 experiment latent-map` end to end at tiny sizes: PNGs, JSON fields,
and clear errors for bad arguments."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from lwl2_ros.cli.experiment_latent_map import map_statistics
from lwl2_ros.cli.main import main
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.learning.synthetic import SyntheticConfig

torch.set_num_threads(1)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def _is_float(value) -> bool:
    return isinstance(value, float) and math.isfinite(value)


@pytest.fixture
def tiny_quick(monkeypatch):
    """`--quick` at test size (the real quick run takes tens of seconds)."""
    tiny = {"n_domain": 400, "n_test": 300, "steps": 20, "fig2_steps": 20, "glue_steps": 20, "batch_size": 32,
            "width": 16, "blocks": 1, "discriminator_width": 16, "ladpp_bank": 4}
    monkeypatch.setattr(SyntheticConfig, "quick", classmethod(lambda cls: cls(**tiny)))


def test_synthetic_quick_writes_figures_and_json(tmp_path, capsys, tiny_quick):
    out = tmp_path / "syn"
    assert main(["experiment", "synthetic", "--quick", "--out", str(out), "--seed", "2", "--seeds", "2",
                 "--steps", "10", "--jobs", "1", "--json"]) == 0
    text = capsys.readouterr().out
    data = _last_json(text)
    for key in ("glue_only_err", "balanced_err", "imbalanced_err", "imbalanced_ladpp_err", "seconds"):
        assert _is_float(data[key]) and data[key] > 0, key
    assert data["seeds"] == [2, 3] and data["quick"] is True and data["jobs"] == 1
    assert data["config"]["steps"] == 10 and data["config"]["fig2_steps"] == 20  # --steps: the shared-latent runs
    assert [s["seed"] for s in data["per_seed"]] == [2, 3]
    mean = (data["per_seed"][0]["imbalanced"] + data["per_seed"][1]["imbalanced"]) / 2
    assert data["imbalanced_err"] == pytest.approx(mean)
    assert set(data["fig2"]) == {"uniform", "imbalanced"}
    assert set(data["fig2"]["imbalanced"]) == {"uniform_batches", "ladpp"}
    assert set(data["fig2"]["imbalanced"]["ladpp"]) == {"rec_err", "rec_err_sparse", "square_share_latent",
                                                        "decoded_outside", "latent_coverage"}
    assert set(data["ordering"]) == {"balanced_beats_glue_only", "ladpp_beats_imbalanced"}
    for key in ("figure", "fig2_figure"):
        with open(data[key], "rb") as f:
            assert f.read(8) == PNG_MAGIC, key
    assert data["figure"] == str(out / "fig3_shared_latent.png")
    assert data["fig2_figure"] == str(out / "fig2_wae_ladpp.png")
    assert "Fig. 3: X → Y transfer error" in text and "Fig. 2: WAE with a uniform prior" in text


@pytest.mark.parametrize(("argv", "message"), [
    (["--seeds", "0"], "--seeds must be an integer in [1, 100], got 0"),
    (["--steps", "0"], "--steps must be an integer >= 1, got 0"),
    (["--seed", "-1"], "--seed must be an integer >= 0, got -1"),
    (["--jobs", "0"], "--jobs must be an integer in [1, 64], got 0"),
])
def test_synthetic_bad_arguments(tmp_path, capsys, argv, message):
    assert main(["experiment", "synthetic", "--out", str(tmp_path), *argv]) == 1
    err = capsys.readouterr().err
    assert err.startswith("lwl2: error: ") and message in err


@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    root = tmp_path_factory.mktemp("latent_map_store")
    build_dataset(BuildSettings(n_robot=300, n_human_model=200, clips=["walk"]), root, log=lambda s: None)
    return root


def test_latent_map_writes_figure_and_json(tmp_path, capsys, tiny_store):
    assert main(["experiment", "latent-map", "--robot", "theo", "--store", str(tiny_store), "--steps", "10",
                 "--points", "200", "--jobs", "1", "--out", str(tmp_path), "--json"]) == 0
    text = capsys.readouterr().out
    data = _last_json(text)
    for key in ("with_ladpp", "without_ladpp"):
        assert _is_float(data[key]) and 0 < data[key] <= 1, key
        stats = data["statistics"][key]
        assert stats["coverage"] == data[key] and stats["steps"] == 10
        assert 0 <= stats["category_knn_accuracy"] <= 1 and len(stats["code_std"]) == 2
    assert _is_float(data["seconds"]) and data["robot"] == "theo" and data["points"] == 200 and data["jobs"] == 1
    assert sum(data["categories"].values()) == 200
    with open(data["figure"], "rb") as f:
        assert f.read(8) == PNG_MAGIC
    assert data["figure"].endswith("fig5_latent_map_theo.png")


def test_map_statistics():
    c = (np.arange(40) + 0.5) / 10 - 2.0  # the 40 cell centres along an axis of [-2, 2]
    codes = np.stack(np.meshgrid(c, c, indexing="ij"), axis=-1).reshape(-1, 2)  # (1600, 2): one code per cell
    category = (codes[:, 0] > 1.0).astype(int) + (codes[:, 1] > 1.0).astype(int)  # (1600,)
    s = map_statistics(np.concatenate([codes, [[5.0, 5.0]]]), np.append(category, 2))
    assert s["coverage"] == 1.0 and s["inside_square"] == pytest.approx(1600 / 1601)
    assert s["category_area"]["both hands up"] == pytest.approx(0.0625)  # the 10 × 10 cells above 1 in both
    assert sum(s["category_area"].values()) == pytest.approx(1.0)
    assert s["category_knn_accuracy"] > 0.9
    half = map_statistics(codes[codes[:, 0] < 0], category[codes[:, 0] < 0])
    assert half["coverage"] == 0.5


def test_latent_map_errors(tmp_path, capsys, tiny_store):
    assert main(["experiment", "latent-map", "--robot", "coman", "--store", str(tmp_path), "--steps", "5"]) == 1
    err = capsys.readouterr().err
    assert "no dataset for robot 'coman'" in err and "lwl2 dataset build --robot coman" in err
    assert main(["experiment", "latent-map", "--store", str(tiny_store), "--steps", "0"]) == 1
    assert "--steps must be an integer >= 1, got 0" in capsys.readouterr().err
    assert main(["experiment", "latent-map", "--store", str(tiny_store), "--points", "1"]) == 1
    assert "--points must be an integer >= 2, got 1" in capsys.readouterr().err
    assert main(["experiment", "latent-map", "--store", str(tiny_store), "--jobs", "0"]) == 1
    assert "--jobs must be an integer in [1, 64], got 0" in capsys.readouterr().err
    assert main(["experiment", "latent-map", "--robot", "nobody", "--store", str(tiny_store)]) == 1
    assert "lwl2: error:" in capsys.readouterr().err
