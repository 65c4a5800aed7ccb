"""Commands that run a trained model folder (a tiny one trained in the session): `lwl2 graph build`,
`lwl2 evaluate` with the learned methods, `lwl2 bench retarget`. Contract fields and safety, not timings."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from lwl2_ros.cli.main import main
from lwl2_ros.core.pose_graph import PoseGraph


@pytest.fixture(scope="module")
def models(tiny_model, tmp_path_factory):
    """A models folder holding lwl2/ (tiny model + a pose graph) and ale/ (the same folder, for the table)."""
    root = tmp_path_factory.mktemp("models")
    shutil.copytree(tiny_model("theo"), root / "lwl2")
    return root


def last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_graph_build_then_evaluate_and_bench(models, tmp_path, capsys):
    assert main(["graph", "build", "--robot", "theo", "--model", str(models / "lwl2"), "--nodes", "120",
                 "--neighbours", "6", "--json"]) == 0
    built = last_json(capsys)
    graph = PoseGraph.load(models / "lwl2" / "pose_graph.npz")
    assert graph.nodes.shape == (120, 13) and built["components"] == 1

    assert main(["evaluate", "--robot", "theo", "--methods", "lwl2,decoder,ik", "--clips", "walk", "--models",
                 str(models), "--out", str(tmp_path / "eval"), "--no-sim", "--json"]) == 0
    data = last_json(capsys)
    lwl2 = data["methods"]["lwl2"]
    assert lwl2["collision_rate"] == 0.0 and lwl2["frames"] > 100
    assert np.isfinite(lwl2["tracking_mm"]) and np.isfinite(data["methods"]["decoder"]["tracking_mm"])
    assert "| lwl2 |" in (tmp_path / "eval" / "table.md").read_text()

    assert main(["bench", "retarget", "--robot", "theo", "--models", str(models), "--clips", "walk",
                 "--repeat", "1", "--json"]) == 0
    bench = last_json(capsys)
    assert bench["frames"] > 30
    assert bench["p50_us"] <= bench["p99_us"] <= bench["max_us"] and bench["ik_p50_us"] > 0

    # the look-up's K and k-NN approximation from the command line: K = 1 is the plain table look-up
    assert main(["bench", "retarget", "--robot", "theo", "--models", str(models), "--clips", "walk",
                 "--repeat", "1", "--k-max", "1", "--knn-eps", "0", "--fit", "average", "--json"]) == 0
    assert last_json(capsys)["k_share"] == {"1": 1.0}
    # the linear fit over 8 neighbours first, the averages (here only k = 1) when it is infeasible
    assert main(["bench", "retarget", "--robot", "theo", "--models", str(models), "--clips", "walk",
                 "--repeat", "1", "--k-max", "1", "--fit", "linear", "--k-fit", "8", "--json"]) == 0
    share = last_json(capsys)["k_share"]
    assert set(share) == {"1", "8"} and sum(share.values()) == pytest.approx(1.0)
    assert main(["evaluate", "--robot", "theo", "--methods", "lwl2", "--clips", "walk", "--models", str(models),
                 "--out", str(tmp_path / "eval"), "--no-sim", "--k-max", "0"]) == 1
    assert "k_max must be in [1," in capsys.readouterr().err
    assert main(["evaluate", "--robot", "theo", "--methods", "lwl2", "--clips", "walk", "--models", str(models),
                 "--out", str(tmp_path / "eval"), "--no-sim", "--knn-eps", "-1"]) == 1
    assert "knn_eps must be a finite value >= 0" in capsys.readouterr().err


def test_model_for_another_robot_is_refused(models, tmp_path, capsys):
    assert main(["evaluate", "--robot", "coman", "--methods", "lwl2", "--clips", "walk", "--models", str(models),
                 "--out", str(tmp_path), "--no-sim"]) == 1
    err = capsys.readouterr().err
    assert "theo" in err and "coman" in err
