"""Commands that run a trained model folder (a tiny one trained in the session): `lwl2 graph build`,
`lwl2 evaluate` with the learned methods, `lwl2 bench retarget`. Contract fields and safety, not timings."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from lwl2_ros.cli.main import main
from lwl2_ros.core.retarget.pose_graph import PoseGraph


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


def _wider_theo(tmp_path, margin_m: float):
    """A copy of Theo's robot folder with another clearance margin (a changed safety model)."""
    import yaml

    from lwl2_ros.core.robot.robot_spec import load_robot

    robot = tmp_path / "theo_margin"
    shutil.copytree(load_robot("theo").folder, robot, ignore=shutil.ignore_patterns("lwl2", "ale"))
    cfg = yaml.safe_load((robot / "robot.yaml").read_text())
    cfg["collision"]["clearance_margin_m"] = margin_m
    (robot / "robot.yaml").write_text(yaml.safe_dump(cfg))
    return robot


def test_model_verify_signs_refuses_and_drops(tiny_model, tmp_path, capsys):
    """`lwl2 model verify`: a folder for the current safety model passes (and stays signed); for a robot with a 20 mm
    margin the bank's closer poses fail: exit 1 with the counts and nothing changed, the folder still refused there;
    `--drop-infeasible` removes them and signs, after which the folder loads for that robot and not for the old one."""
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.io.model_artifacts import ModelArtifactError, load_model_folder

    folder = tmp_path / "lwl2"
    shutil.copytree(tiny_model("theo"), folder)
    assert main(["graph", "build", "--robot", "theo", "--model", str(folder), "--nodes", "60",
                 "--neighbours", "4"]) == 0
    capsys.readouterr()
    assert main(["model", "verify", "--robot", "theo", "--model", str(folder), "--json"]) == 0
    ok = last_json(capsys)
    assert ok["ok"] and ok["signed"] and ok["was_current"] and ok["graph_nodes"] == 60 and ok["bank_poses"] > 300

    robot = _wider_theo(tmp_path, 0.02)
    with pytest.raises(ModelArtifactError, match="another safety model .*collision section.*lwl2 model verify"):
        load_model_folder(folder, RobotKinematics(str(robot)))
    before = (folder / "manifest.json").read_text()
    assert main(["model", "verify", "--robot", str(robot), "--model", str(folder), "--json"]) == 1
    out = capsys.readouterr().out
    failed = json.loads(out.strip().splitlines()[-1])
    assert failed["infeasible_bank_poses"] > 0 and not failed["signed"] and "--drop-infeasible" in out
    assert (folder / "manifest.json").read_text() == before  # nothing signed

    assert main(["model", "verify", "--robot", str(robot), "--model", str(folder), "--drop-infeasible", "--json"]) == 0
    dropped = last_json(capsys)
    assert dropped["signed"] and dropped["dropped"]["bank_poses"] == failed["infeasible_bank_poses"]
    art = load_model_folder(folder, RobotKinematics(str(robot)))
    assert len(art.bank_q) == failed["bank_poses"] - failed["infeasible_bank_poses"]
    checker = _checker(robot)
    assert all(checker.is_feasible(q) for q in art.bank_q)  # k = 1, a bank pose, is feasible again
    assert PoseGraph.load(folder / "pose_graph.npz", checker).n_nodes == 60 - failed["infeasible_graph_nodes"]
    with pytest.raises(ModelArtifactError, match="another safety model"):
        load_model_folder(folder, RobotKinematics("theo"))


def _checker(robot):
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker

    return FeasibilityChecker(RobotKinematics(str(robot)))


def test_model_verify_never_signs_a_changed_file(tiny_model, tmp_path, capsys):
    folder = tmp_path / "lwl2"
    shutil.copytree(tiny_model("theo"), folder)
    with open(folder / "pose_bank.npz", "ab") as fh:
        fh.write(b"\0")
    assert main(["model", "verify", "--robot", "theo", "--model", str(folder)]) == 1
    assert "pose_bank.npz: sha256" in capsys.readouterr().err
