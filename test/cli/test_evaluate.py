"""`lwl2 evaluate` with the model-free `ik` method: contract fields, tables, plots, bad methods."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main


def test_evaluate_ik(tmp_path, capsys):
    assert main(["evaluate", "--robot", "coman", "--methods", "ik", "--clips", "walk", "--out", str(tmp_path),
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    row = data["methods"]["ik"]
    for key in ("tracking_mm", "bone_deg", "collision_rate", "frames"):
        assert isinstance(row[key], int | float)
    assert row["frames"] > 100 and 0 < row["tracking_mm"] < 300
    assert data["clips"] == ["humanoid3d_walk.txt"]
    assert "| ik |" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "table.csv").read_text().count("\n") == 3
    assert (tmp_path / "humanoid3d_walk.png").stat().st_size > 1000


def test_evaluate_rejects_unknown_method(capsys):
    assert main(["evaluate", "--robot", "theo", "--methods", "magic"]) == 1
    assert "unknown methods ['magic']" in capsys.readouterr().err
