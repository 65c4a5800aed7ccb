"""DeepMimic reader: every shipped clip, bone lengths, agreement with PyBullet's FK of humanoid.urdf, resampling."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.io.deepmimic import (
    JOINTS,
    LICENSE,
    DeepMimicError,
    deepmimic_clips,
    forward_kinematics,
    read_deepmimic,
    read_frames,
    resample,
)
from lwl2_ros.io.mocap import MocapError, builtin_clip, load_clip

CLIPS = deepmimic_clips()
UPPER_ARM, FOREARM = 0.27479, 0.25895
LINKS = ("root", "chest", "neck", "r_hip", "r_knee", "r_ankle", "r_shoulder", "r_elbow", "r_wrist",
         "l_hip", "l_knee", "l_ankle", "l_shoulder", "l_elbow", "l_wrist")  # pybullet link indices 0..14
SPHERICAL = {1: 8, 2: 12, 3: 16, 5: 21, 6: 25, 9: 30, 11: 35, 12: 39}  # link → quaternion start in a frame
REVOLUTE = {4: 20, 7: 29, 10: 34, 13: 43}
DM_TO_ZUP = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])


def test_all_shipped_clips_are_found():
    assert len(CLIPS) == 15
    assert {p.stem for p in CLIPS} >= {"humanoid3d_punch", "humanoid3d_dance_a", "humanoid3d_walk"}


@pytest.mark.parametrize("path", CLIPS, ids=[p.stem for p in CLIPS])
def test_every_clip_loads_with_rigid_arms(path):
    sk = read_deepmimic(path)
    raw = json.loads(path.read_text())
    assert sk.names == JOINTS and sk.license == LICENSE
    assert set(KEYPOINTS) <= set(sk.keypoints)
    assert np.isfinite(sk.positions).all()
    assert sk.fps in (16.0, 24.0, 30.0, 60.0)
    duration = sum(f[0] for f in raw["Frames"][:-1])
    assert sk.n_frames == pytest.approx(duration * sk.fps + 1, abs=1.01)
    kp = sk.keypoint_positions()
    for s in (1, 4):
        np.testing.assert_allclose(np.linalg.norm(kp[:, s + 1] - kp[:, s], axis=-1), UPPER_ARM, atol=1e-5)
        np.testing.assert_allclose(np.linalg.norm(kp[:, s + 2] - kp[:, s + 1], axis=-1), FOREARM, atol=1e-5)
    # z up: the head is above the hips in most frames of any clip (crawl, roll and getups included)
    head, root = sk.positions[:, JOINTS.index("head")], sk.positions[:, JOINTS.index("root")]
    assert np.mean(head[:, 2] > root[:, 2]) > 0.5


def test_uneven_key_frames_are_resampled():
    roll = next(p for p in CLIPS if p.stem == "humanoid3d_roll")
    keys, _, _ = read_frames(roll)
    sk = read_deepmimic(roll)
    assert sk.fps == 60.0
    assert sk.n_frames == int(np.floor(keys[:-1, 0].sum() * sk.fps + 1e-6)) + 1
    gap = int(np.flatnonzero(keys[:-1, 0] > 0.03)[0])  # the one 0.032666 s gap
    on_keys = forward_kinematics(keys) @ DM_TO_ZUP.T  # (N, J, 3)
    np.testing.assert_allclose(sk.positions[:gap + 1], on_keys[:gap + 1], atol=1e-4)  # k / 60 ≈ k × 0.016666
    t_key = np.concatenate([[0.0], np.cumsum(keys[:-1, 0])])
    a = ((gap + 1) / 60.0 - t_key[gap]) / keys[gap, 0]  # sample gap + 1 falls inside the gap
    assert 0.4 < a < 0.6
    inside = resample(keys[gap:gap + 2], 1.0 / (a * keys[gap, 0]))  # times 0 and a × gap
    halfway = forward_kinematics(inside[1:2])[0] @ DM_TO_ZUP.T
    np.testing.assert_allclose(sk.positions[gap + 1], halfway, atol=1e-9)
    assert np.abs(sk.positions[gap + 1] - on_keys[gap + 1]).max() > 1e-3


@pytest.fixture(scope="module")
def bullet():
    cid = pb.connect(pb.DIRECT)
    body = pb.loadURDF(str(Path(pybullet_data.getDataPath()) / "humanoid" / "humanoid.urdf"),
                       globalScaling=0.25, flags=pb.URDF_MAINTAIN_LINK_ORDER, physicsClientId=cid)
    yield cid, body
    pb.disconnect(cid)


def _xyzw(q) -> list[float]:
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    return [q[1], q[2], q[3], q[0]]


def bullet_positions(bullet, frame: np.ndarray) -> np.ndarray:
    """PyBullet FK of one 44-value frame: (15, 3) link frame positions, turned to x forward, y left, z up."""
    cid, body = bullet
    pb.resetBasePositionAndOrientation(body, list(frame[1:4]), _xyzw(frame[4:8]), physicsClientId=cid)
    for link, s in SPHERICAL.items():
        pb.resetJointStateMultiDof(body, link, _xyzw(frame[s:s + 4]), physicsClientId=cid)
    for link, s in REVOLUTE.items():
        pb.resetJointStateMultiDof(body, link, [float(frame[s])], physicsClientId=cid)
    pos = [pb.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=cid)[4] for j in range(15)]
    return np.array(pos) @ DM_TO_ZUP.T


@pytest.mark.parametrize("stem", ["humanoid3d_punch", "humanoid3d_kick", "humanoid3d_dance_a",
                                  "humanoid3d_backflip"])
def test_positions_match_pybullet(bullet, stem):
    path = next(p for p in CLIPS if p.stem == stem)
    raw = np.array(json.loads(path.read_text())["Frames"])  # (N, 44), quaternions as stored (some non-unit)
    sk = read_deepmimic(path)  # evenly spaced: the key frames themselves
    assert sk.n_frames == len(raw)
    idx = [JOINTS.index(n) for n in LINKS]
    for f in (0, len(raw) // 3, len(raw) - 1):
        np.testing.assert_allclose(sk.positions[f, idx], bullet_positions(bullet, raw[f]), atol=1e-4)


def test_resampling_matches_pybullet_slerp(bullet):
    """Midway between key frames: quaternions slerped (pybullet's getQuaternionSlerp), the rest lerped."""
    path = next(p for p in CLIPS if p.stem == "humanoid3d_spinkick")
    keys, _, _ = read_frames(path)
    fps = 2.0 / keys[0, 0]  # a sample on every key frame and one halfway between
    sk = read_deepmimic(path, fps=fps)
    assert sk.fps == fps
    idx = [JOINTS.index(n) for n in LINKS]
    for k in (3, 40):
        a, b = keys[k], keys[k + 1]
        mid = a + 0.5 * (b - a)
        for s in (4, *SPHERICAL.values()):
            q = pb.getQuaternionSlerp(_xyzw(a[s:s + 4]), _xyzw(b[s:s + 4]), 0.5)
            mid[s:s + 4] = [q[3], q[0], q[1], q[2]]
        np.testing.assert_allclose(sk.positions[2 * k + 1, idx], bullet_positions(bullet, mid), atol=1e-4)
        np.testing.assert_allclose(sk.positions[2 * k, idx], bullet_positions(bullet, a), atol=1e-4)


def _clip(tmp_path: Path, frames: list[list[float]], name: str = "c.txt") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps({"Loop": "none", "Frames": frames}))
    return p


def _rest(duration: float, root=(0.0, 0.9, 0.0)) -> list[float]:
    f = [0.0] * 44
    f[0], f[1:4] = duration, list(root)
    for s in (4, 8, 12, 16, 21, 25, 30, 35, 39):
        f[s] = 1.0
    return f


def test_rest_pose_geometry_and_axes(tmp_path):
    sk = read_deepmimic(_clip(tmp_path, [_rest(0.1), _rest(0.0)]))
    p = dict(zip(sk.names, sk.positions[0]))
    np.testing.assert_allclose(p["root"], [0.0, 0.0, 0.9])  # DeepMimic y up → z up
    np.testing.assert_allclose(p["r_shoulder"], [-0.02405, -0.18311, 0.9 + 0.236151 + 0.2435], atol=1e-5)
    np.testing.assert_allclose(p["l_shoulder"][1], 0.18311, atol=1e-5)  # left is +y
    np.testing.assert_allclose(p["r_wrist"] - p["r_shoulder"], [0.0, 0.0, -(0.274788 + 0.258947)], atol=1e-6)
    np.testing.assert_allclose(p["r_ankle"] - p["r_hip"], [0.0, 0.0, -(0.421546 + 0.40987)], atol=1e-6)
    assert sk.fps == pytest.approx(10.0) and sk.n_frames == 2


def test_uneven_synthetic_clip_interpolates(tmp_path):
    a, b, c = _rest(0.1, (0, 0.9, 0)), _rest(0.3, (1.0, 0.9, 0)), _rest(0.0, (2.0, 0.9, 0))
    b[29] = 1.0  # right elbow bends 1 rad, then back
    ang = np.pi / 2  # chest turns 90° about y between b and c
    c[8:12] = [np.cos(ang / 2), 0.0, np.sin(ang / 2), 0.0]
    sk = read_deepmimic(_clip(tmp_path, [a, b, c]))  # durations 0.1, 0.3: resampled at 10 fps
    assert sk.fps == pytest.approx(10.0) and sk.n_frames == 5
    root = sk.positions[:, JOINTS.index("root")]
    np.testing.assert_allclose(root[:, 0], [0, 1, 1 + 1 / 3, 1 + 2 / 3, 2], atol=1e-12)
    keys = read_frames(_clip(tmp_path, [a, b, c]))[0]
    mid = resample(keys, 20.0)  # t = 0.25 is halfway from b to c
    np.testing.assert_allclose(mid[5, 8:12], [np.cos(ang / 4), 0, np.sin(ang / 4), 0], atol=1e-12)
    np.testing.assert_allclose(mid[5, 29], 0.5, atol=1e-12)
    np.testing.assert_allclose(mid[1, 29], 0.5, atol=1e-12)  # t = 0.05 between a and b


def test_non_unit_quaternions_are_normalised(tmp_path):
    f = _rest(0.1)
    f[25:29] = [2.0, 0.0, 0.0, 2.0]  # 90° about z, stored with norm 2.83
    sk = read_deepmimic(_clip(tmp_path, [f, _rest(0.0)]))
    p = dict(zip(sk.names, sk.positions[0]))
    assert np.linalg.norm(p["r_elbow"] - p["r_shoulder"]) == pytest.approx(0.274788, abs=1e-9)


def test_errors(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("{not json")
    with pytest.raises(DeepMimicError, match="JSON error at line 1"):
        read_deepmimic(bad)
    with pytest.raises(DeepMimicError, match="frame 1 has 43 values, expected 44"):
        read_deepmimic(_clip(tmp_path, [_rest(0.1), _rest(0.0)[:-1]]))
    nan = _rest(0.1)
    nan[30] = float("nan")
    with pytest.raises(DeepMimicError, match=r"NaN or infinite values in key frame\(s\) \[0\]"):
        read_deepmimic(_clip(tmp_path, [nan, _rest(0.0)]))
    zero = _rest(0.0)
    zero[25] = 0.0
    with pytest.raises(DeepMimicError, match=r"zero quaternion for joint 'r_shoulder' in frame\(s\) \[1\]"):
        read_deepmimic(_clip(tmp_path, [_rest(0.1), zero]))
    with pytest.raises(DeepMimicError, match="expected a JSON object"):
        bad.write_text("[1, 2]")
        read_deepmimic(bad)
    with pytest.raises(DeepMimicError, match="fps must be a positive"):
        read_deepmimic(CLIPS[0], fps=0.0)


def test_load_clip_by_name_and_builtin(tmp_path):
    a = load_clip("punch")
    b = load_clip("humanoid3d_punch")
    c = load_clip(next(p for p in CLIPS if p.stem == "humanoid3d_punch"))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.positions, c.positions)
    as_json = tmp_path / "punch.json"
    as_json.write_text(Path(c.source).read_text())
    np.testing.assert_array_equal(load_clip(as_json).positions, a.positions)
    np.testing.assert_array_equal(load_clip("punch.txt").positions, a.positions)
    d = builtin_clip()
    assert Path(d.source).stem == "humanoid3d_dance_a" and d.n_frames == 98
    assert builtin_clip("walk", fps=15.0).fps == 15.0
    with pytest.raises(MocapError, match="no DeepMimic clip named 'moonwalk'.*'punch'"):
        load_clip("moonwalk")
    with pytest.raises(MocapError, match="no such file"):
        load_clip("/nonexistent/clip.bvh")
