"""`lwl2 retarget`: a clip in, a JointState bag and CSV out, every command feasible; clear errors."""

from __future__ import annotations

import json

import numpy as np

from lwl2_ros.cli.main import main
from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.io.bags import read_joint_state_bag


def test_retarget_clip_to_bag_and_csv(tiny_model, tmp_path, capsys):
    models = tiny_model("theo").parent
    out = tmp_path / "walk_cmds"
    assert main(["retarget", "walk", "--robot", "theo", "-o", str(out), "--models", str(models), "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert data["collision_commands"] == 0 and data["commands"] > data["frames"] > 10
    names, _, q, v = read_joint_state_bag(out)
    kin = RobotKinematics("theo")
    caps = CapsuleModel(kin)
    checker = FeasibilityChecker(kin, caps, CoalExactChecker(kin, caps.urdf))
    assert q.shape == (data["commands"], kin.n) and list(names) == list(kin.joint_names)
    assert all(checker.is_feasible(row) for row in q[::5])
    csv = np.loadtxt(data["csv"], delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv[:, 1:], q, atol=1e-6)
    step = np.abs(np.diff(q, axis=0)).max(axis=0)
    assert np.all(step <= kin.velocity_limit * kin.spec.control_period_s + 1e-9)
    # the velocities are the limiter's own: each command's step over the period, the first one's too
    period = kin.spec.control_period_s
    np.testing.assert_allclose(v[1:], np.diff(q, axis=0) / period, atol=1e-9)
    assert np.abs(v).max(axis=0).max() > 0 and np.all(np.abs(v) <= kin.velocity_limit + 1e-9)


def test_retarget_refuses_to_overwrite_and_unknown_clip(tiny_model, tmp_path, capsys):
    out = tmp_path / "x"
    out.mkdir()
    assert main(["retarget", "walk", "-o", str(out), "--models", str(tiny_model("theo").parent)]) == 1
    assert "pass --force" in capsys.readouterr().err
    assert main(["retarget", "no_such_clip", "-o", str(tmp_path / "y"),
                 "--models", str(tiny_model("theo").parent)]) == 1
    assert "no_such_clip" in capsys.readouterr().err


def test_a_bag_with_nan_frames_holds_through_them_and_keeps_its_timing(tiny_model, tmp_path, capsys):
    """A recorded bag whose frames 5–9 lost a joint (NaN, an occlusion): the commands hold the last good
    frame's target through them, so the output is as long as the clean clip's, and every command is safe."""
    from dataclasses import replace

    from lwl2_ros.io.bags import write_skeleton_bag
    from lwl2_ros.io.mocap import load_clip

    skel = load_clip("walk")  # (39 frames)
    clean = write_skeleton_bag(skel, tmp_path / "clean")
    holes = skel.positions.copy()
    holes[5:10, skel.names.index(skel.keypoints["r_hand"])] = np.nan
    holey = write_skeleton_bag(replace(skel, positions=holes), tmp_path / "holey", allow_nan=True)
    models = str(tiny_model("theo").parent)
    rows = {}
    for name, bag in (("clean", clean), ("holey", holey)):
        assert main(["retarget", str(bag), "--robot", "theo", "-o", str(tmp_path / f"{name}_cmds"), "--models",
                     models, "--json"]) == 0
        rows[name] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rows["holey"]["held_frames"] == 5 and rows["clean"]["held_frames"] == 0
    assert rows["holey"]["frames"] == rows["clean"]["frames"] == len(skel.positions)
    assert rows["holey"]["commands"] == rows["clean"]["commands"]  # the timeline is kept
    assert rows["holey"]["collision_commands"] == 0
    _, _, q, _ = read_joint_state_bag(tmp_path / "holey_cmds")
    kin = RobotKinematics("theo")
    step = np.abs(np.diff(q, axis=0)).max(axis=0)
    assert np.all(step <= kin.velocity_limit * kin.spec.control_period_s + 1e-9)


def test_held_frames_take_the_last_good_one():
    from lwl2_ros.cli.retarget import held_frames

    good = np.array([False, True, True, False, False, True, False])
    assert held_frames(good).tolist() == [1, 1, 2, 2, 2, 5, 5]


def test_implausible_frames_are_held_through_like_lost_ones(tiny_model, tmp_path, capsys):
    """Frames 10–14 of a bag moved 1e6 m away and frames 20–22 shrunk to a hundredth: held through (the last good
    frame's pose), counted, and the commands stay safe and within reach."""
    from dataclasses import replace

    from lwl2_ros.io.bags import write_skeleton_bag
    from lwl2_ros.io.mocap import load_clip

    skel = load_clip("walk")
    pts = skel.positions.copy()
    pts[10:15] += [1e6, 0.0, 0.0]
    centre = pts[20:23, :1]
    pts[20:23] = (pts[20:23] - centre) * 0.01 + centre
    bag = write_skeleton_bag(replace(skel, positions=pts), tmp_path / "odd")
    assert main(["retarget", str(bag), "--robot", "theo", "-o", str(tmp_path / "cmds"), "--models",
                 str(tiny_model("theo").parent), "--json"]) == 0
    out = capsys.readouterr().out
    row = json.loads(out.strip().splitlines()[-1])
    assert row["implausible_frames"] == 8 and row["held_frames"] == 8 and row["collision_commands"] == 0
    assert "8 implausible frames held through" in out
