"""The safety-model digest: stable, and changed by every part that decides feasibility (capsules, margin, limits,
URDF and the meshes it names), with the changed part named."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.safety_model import SafetyModelError, changed_parts, check_recorded, mesh_files, safety_model


@pytest.fixture
def robot_copy(tmp_path) -> Path:
    """A copy of Theo's robot folder (without its models) to change."""
    src = RobotKinematics("theo").spec.folder
    dst = tmp_path / "theo"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("lwl2", "ale"))
    return dst


def test_digest_is_stable_and_each_part_changes_it(robot_copy):
    base = safety_model(RobotKinematics(str(robot_copy)))
    assert base == safety_model(RobotKinematics(str(robot_copy)))
    assert base["digest"] == safety_model(RobotKinematics("theo"))["digest"]  # the folder's place does not matter
    manifest = {"safety_model": base}
    check_recorded(manifest, RobotKinematics(str(robot_copy)), "m", robot_copy)

    caps = yaml.safe_load((robot_copy / "capsules.yaml").read_text())
    caps["capsules"][0]["radius"] += 0.01
    (robot_copy / "capsules.yaml").write_text(yaml.safe_dump(caps))
    grown = safety_model(RobotKinematics(str(robot_copy)))
    assert grown["digest"] != base["digest"] and changed_parts(base, grown) == ["the capsule file"]
    with pytest.raises(SafetyModelError, match=r"another safety model .*capsule file.*lwl2 model verify --robot theo"):
        check_recorded(manifest, RobotKinematics(str(robot_copy)), "m", robot_copy)

    cfg = yaml.safe_load((robot_copy / "robot.yaml").read_text())
    cfg["collision"]["clearance_margin_m"] = 0.02
    (robot_copy / "robot.yaml").write_text(yaml.safe_dump(cfg))
    margin = safety_model(RobotKinematics(str(robot_copy)))
    assert "robot.yaml's collision section (pair filter, margin)" in changed_parts(grown, margin)

    urdf = (robot_copy / "theo.urdf").read_text()
    (robot_copy / "theo.urdf").write_text(urdf.replace('velocity="6.5"', 'velocity="5.0"', 1))
    slower = safety_model(RobotKinematics(str(robot_copy)))
    assert set(changed_parts(margin, slower)) == {"the URDF", "the joint limits"}
    with pytest.raises(SafetyModelError, match="records no safety-model digest"):
        check_recorded({}, RobotKinematics(str(robot_copy)), "m", robot_copy)

    (robot_copy / "README.md").write_text("notes")  # documentation and model folders do not count
    (robot_copy / "lwl2").mkdir()
    (robot_copy / "lwl2" / "manifest.json").write_text("{}")
    assert safety_model(RobotKinematics(str(robot_copy)))["digest"] == slower["digest"]
    (robot_copy / "extra").mkdir()
    (robot_copy / "extra" / "hand.stl").write_bytes(b"solid hand")  # any other file of the folder does
    with_mesh = safety_model(RobotKinematics(str(robot_copy)))
    assert changed_parts(slower, with_mesh) == ["other files of the robot folder (extra/hand.stl)"]


def test_every_mesh_the_urdf_names_is_found_and_hashed(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.stl").write_bytes(b"solid a")
    (tmp_path / "pkg" / "meshes").mkdir(parents=True)
    (tmp_path / "pkg" / "meshes" / "b.stl").write_bytes(b"solid b")
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="r"><link name="a"><collision><geometry><mesh filename="meshes/a.stl"/></geometry>'
                    '</collision><visual><geometry><mesh filename="package://pkg/meshes/b.stl" scale="0.001 0.001 '
                    '0.001"/></geometry></visual></link></robot>')
    found = mesh_files(urdf, tmp_path)
    assert found == {"meshes/a.stl": tmp_path / "meshes" / "a.stl",
                     "package://pkg/meshes/b.stl": tmp_path / "pkg" / "meshes" / "b.stl"}
    (tmp_path / "meshes" / "a.stl").unlink()
    with pytest.raises(SafetyModelError, match="names the mesh 'meshes/a.stl', which is not found"):
        mesh_files(urdf, tmp_path)
