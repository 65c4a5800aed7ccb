"""BVH reader: generated files of each naming family checked against an independent scipy FK, errors, real files."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lwl2_ros.core.robot.skeleton import KEYPOINTS, SkeletonError
from lwl2_ros.io.bvh import FAMILIES, UNITS, BvhError, detect_family, parse_bvh, read_bvh
from lwl2_ros.io.mocap import load_clip

REAL = Path(__file__).resolve().parents[2].parent / "shared" / "mocap" / "bvh"
needs_real = pytest.mark.skipif(not REAL.exists(), reason=f"real BVH clips not present at {REAL}")

# ----------------------------------------------------------------------------- a generic humanoid, metres
# role → (parent role, rest offset [m], y up, facing +z, left = +x as in the CMU files)
ROLES: dict[str, tuple[str | None, tuple[float, float, float]]] = {
    "hips": (None, (0.0, 0.0, 0.0)),
    "spine": ("hips", (0.0, 0.12, -0.01)),
    "chest": ("spine", (0.0, 0.14, 0.0)),
    "neck": ("chest", (0.0, 0.2, 0.01)),
    "head": ("neck", (0.0, 0.1, 0.0)),
    "l_clav": ("chest", (0.03, 0.17, 0.0)), "l_sh": ("l_clav", (0.15, 0.0, 0.0)),
    "l_el": ("l_sh", (0.3, 0.0, 0.0)), "l_hand": ("l_el", (0.26, 0.0, 0.0)),
    "r_clav": ("chest", (-0.03, 0.17, 0.0)), "r_sh": ("r_clav", (-0.15, 0.0, 0.0)),
    "r_el": ("r_sh", (-0.3, 0.0, 0.0)), "r_hand": ("r_el", (-0.26, 0.0, 0.0)),
    "l_hip": ("hips", (0.1, -0.06, 0.0)), "l_knee": ("l_hip", (0.0, -0.43, 0.0)),
    "l_ankle": ("l_knee", (0.0, -0.42, 0.0)),
    "r_hip": ("hips", (-0.1, -0.06, 0.0)), "r_knee": ("r_hip", (0.0, -0.43, 0.0)),
    "r_ankle": ("r_knee", (0.0, -0.42, 0.0)),
}
END_SITES = {"head": (0.0, 0.12, 0.0), "l_hand": (0.08, 0.0, 0.0), "r_hand": (-0.08, 0.0, 0.0),
             "l_ankle": (0.0, -0.07, 0.12), "r_ankle": (0.0, -0.07, 0.12)}
HIP_HEIGHT = 0.98  # hips above the ankles' end sites: 0.06 + 0.43 + 0.42 + 0.07
HEIGHT = HIP_HEIGHT + 0.12 + 0.14 + 0.2 + 0.1 + 0.12  # toes (end site) to the head end site: 1.66 m

KP_ROLE = {"hips": "hips", "r_shoulder": "r_sh", "r_elbow": "r_el", "r_hand": "r_hand",
           "l_shoulder": "l_sh", "l_elbow": "l_el", "l_hand": "l_hand"}

NAMES = {
    "cmu_motionbuilder": {
        "hips": "Hips", "spine": "Spine", "chest": "Spine1", "neck": "Neck", "head": "Head",
        "l_clav": "LeftShoulder", "l_sh": "LeftArm", "l_el": "LeftForeArm", "l_hand": "LeftHand",
        "r_clav": "RightShoulder", "r_sh": "RightArm", "r_el": "RightForeArm", "r_hand": "RightHand",
        "l_hip": "LeftUpLeg", "l_knee": "LeftLeg", "l_ankle": "LeftFoot",
        "r_hip": "RightUpLeg", "r_knee": "RightLeg", "r_ankle": "RightFoot"},
    "cmu_3dsmax": {
        "hips": "Hips", "spine": "Chest", "chest": "Chest2", "neck": "Neck", "head": "Head",
        "l_clav": "LeftCollar", "l_sh": "LeftShoulder", "l_el": "LeftElbow", "l_hand": "LeftWrist",
        "r_clav": "RightCollar", "r_sh": "RightShoulder", "r_el": "RightElbow", "r_hand": "RightWrist",
        "l_hip": "LeftHip", "l_knee": "LeftKnee", "l_ankle": "LeftAnkle",
        "r_hip": "RightHip", "r_knee": "RightKnee", "r_ankle": "RightAnkle"},
    "bandai_namco": {
        "hips": "Hips", "spine": "Spine", "chest": "Chest", "neck": "Neck", "head": "Head",
        "l_clav": "Shoulder_L", "l_sh": "UpperArm_L", "l_el": "LowerArm_L", "l_hand": "Hand_L",
        "r_clav": "Shoulder_R", "r_sh": "UpperArm_R", "r_el": "LowerArm_R", "r_hand": "Hand_R",
        "l_hip": "UpperLeg_L", "l_knee": "LowerLeg_L", "l_ankle": "Foot_L",
        "r_hip": "UpperLeg_R", "r_knee": "LowerLeg_R", "r_ankle": "Foot_R"},
    "character_creator": {
        "hips": "CC_Base_Hip", "spine": "CC_Base_Waist", "chest": "CC_Base_Spine02", "neck": "CC_Base_NeckTwist01",
        "head": "CC_Base_Head",
        "l_clav": "CC_Base_L_Clavicle", "l_sh": "CC_Base_L_Upperarm", "l_el": "CC_Base_L_Forearm",
        "l_hand": "CC_Base_L_Hand",
        "r_clav": "CC_Base_R_Clavicle", "r_sh": "CC_Base_R_Upperarm", "r_el": "CC_Base_R_Forearm",
        "r_hand": "CC_Base_R_Hand",
        "l_hip": "CC_Base_L_Thigh", "l_knee": "CC_Base_L_Calf", "l_ankle": "CC_Base_L_Foot",
        "r_hip": "CC_Base_R_Thigh", "r_knee": "CC_Base_R_Calf", "r_ankle": "CC_Base_R_Foot"},
}
UNIT_OF = {"cmu_motionbuilder": "cmu", "cmu_3dsmax": "cmu", "bandai_namco": "cm", "character_creator": "cm"}
ROOT_CH = ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")


def channels_for(family: str, role: str, rng: np.random.Generator | None = None) -> tuple[str, ...]:
    if family == "random":  # any order, position channels in odd places on the root
        rot = tuple(rng.permutation(["Xrotation", "Yrotation", "Zrotation"]))
        return tuple(rng.permutation(list(rot) + ["Xposition", "Yposition", "Zposition"])) if role == "hips" else rot
    if family == "bandai_namco":
        return ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    if role == "hips":
        return ROOT_CH
    if family == "cmu_3dsmax" and role[2:] in ("sh", "el", "hand"):
        return ("Zrotation", "Xrotation", "Yrotation")
    if family == "character_creator":
        return ("Xrotation", "Zrotation", "Yrotation")
    return ("Zrotation", "Yrotation", "Xrotation")


class Clip:
    """A generated BVH clip with its own FK (scipy, per frame) in file units and y up."""

    def __init__(self, family: str, names: dict[str, str], unit: float, frames: int = 5, seed: int = 0,
                 fps: float = 120.0, extra_root: bool = False):
        rng = np.random.default_rng(seed)
        self.family, self.names, self.unit, self.fps = family, names, unit, fps
        self.roles = list(ROLES)
        self.channels = {r: channels_for(family, r, rng) for r in self.roles}
        self.extra_root = extra_root  # Bandai: a joint_Root on the floor above Hips
        T = frames
        self.values: dict[str, dict[str, np.ndarray]] = {}
        for r in self.roles:
            vals = {}
            for ch in self.channels[r]:
                if ch.endswith("rotation"):
                    vals[ch] = rng.uniform(-40, 40, T)
                else:
                    vals[ch] = np.zeros(T)
            if any(c.endswith("position") for c in self.channels[r]):
                off = np.array(ROLES[r][1]) / unit
                base = off + (np.array([0.0, HIP_HEIGHT, 0.0]) / unit if r == "hips" else 0.0)
                for i, axis in enumerate("XYZ"):
                    if f"{axis}position" in vals:
                        wobble = rng.uniform(-0.2, 0.2, T) / unit if r == "hips" else np.zeros(T)
                        vals[f"{axis}position"] = base[i] + wobble
            self.values[r] = vals
        self.T = T

    # --------------------------------------------------------------- writing
    def text(self) -> str:
        out = ["HIERARCHY"]
        order: list[str] = []  # channel order of the MOTION lines

        def emit(role: str, depth: int, root: bool) -> None:
            ind = "\t" * depth
            out.append(f"{ind}{'ROOT' if root else 'JOINT'} {self.names[role]}")
            out.append(f"{ind}{{")
            off = np.array(ROLES[role][1]) / self.unit
            out.append(f"{ind}\tOFFSET {off[0]:.6f} {off[1]:.6f} {off[2]:.6f}")
            chans = self.channels[role]
            out.append(f"{ind}\tCHANNELS {len(chans)} {' '.join(chans)}")
            order.extend((role, c) for c in chans)
            for child, (parent, _) in ROLES.items():
                if parent == role:
                    emit(child, depth + 1, False)
            if role in END_SITES:
                e = np.array(END_SITES[role]) / self.unit
                out.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {e[0]:.6f} {e[1]:.6f} {e[2]:.6f}",
                            f"{ind}\t}}"])
            out.append(f"{ind}}}")

        if self.extra_root:
            out += ["ROOT joint_Root", "{", "\tOFFSET 0 0 0",
                    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
            order.extend(("joint_Root", c) for c in ("Xposition", "Yposition", "Zposition")
                         + ("Zrotation", "Xrotation", "Yrotation"))
            body_start = len(out)
            emit("hips", 1, True)
            out[body_start] = out[body_start].replace("ROOT", "JOINT")
            out.append("}")
        else:
            emit("hips", 0, True)
        out += ["MOTION", f"Frames: {self.T}", f"Frame Time: {1.0 / self.fps:.7f}"]
        for t in range(self.T):
            row = [0.0 if role == "joint_Root" else self.values[role][c][t] for role, c in order]
            out.append(" ".join(f"{v:.6f}" for v in row))
        return "\n".join(out) + "\n"

    def write(self, path: Path) -> Path:
        path.write_text(self.text())
        return path

    # --------------------------------------------------------------- independent FK (file units, y up)
    def fk(self) -> dict[str, np.ndarray]:
        """role (and role + '_End') → (T, 3) world positions."""
        out = {k: np.zeros((self.T, 3)) for k in self.roles + [f"{r}_End" for r in END_SITES]}
        for t in range(self.T):
            world: dict[str, tuple[Rotation, np.ndarray]] = {}
            for r in self.roles:  # parents come first in ROLES
                parent, off = ROLES[r]
                vals = self.values[r]
                trans = np.round(np.array(off) / self.unit, 6)
                for i, axis in enumerate("XYZ"):
                    key = f"{axis}position"
                    if key in vals:
                        trans[i] = round(vals[key][t], 6)
                rot_ch = [c for c in self.channels[r] if c.endswith("rotation")]
                local = Rotation.from_euler("".join(c[0] for c in rot_ch),
                                            [round(vals[c][t], 6) for c in rot_ch], degrees=True)
                if parent is None:
                    world[r] = (local, trans)
                else:
                    pr, pp = world[parent]
                    world[r] = (pr * local, pp + pr.apply(trans))
                out[r][t] = world[r][1]
            for r, e in END_SITES.items():
                rr, pp = world[r]
                out[f"{r}_End"][t] = pp + rr.apply(np.round(np.array(e) / self.unit, 6))
        return out


def to_zup(p: np.ndarray) -> np.ndarray:
    return p[..., [2, 0, 1]]


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_generated_family_matches_independent_fk(tmp_path, family):
    names = NAMES[family]
    unit = UNITS[UNIT_OF[family]]
    clip = Clip(family, names, unit, seed=sorted(FAMILIES).index(family), extra_root=family == "bandai_namco")
    path = clip.write(tmp_path / f"{family}.bvh")
    sk = read_bvh(path, face_x=False)
    assert sk.meta["family"] == family
    assert sk.meta["unit"] == UNIT_OF[family]
    assert sk.fps == pytest.approx(120.0, rel=1e-5)
    assert sk.n_frames == clip.T
    assert sk.keypoints == {k: names[KP_ROLE[k]] for k in KEYPOINTS}
    assert sk.meta["hip_keypoints"] == {"r_hip": names["r_hip"], "l_hip": names["l_hip"]}
    ref = clip.fk()
    for role in clip.roles:
        got = sk.positions[:, sk.names.index(names[role])]
        np.testing.assert_allclose(got, to_zup(ref[role]) * unit, atol=1e-9, err_msg=role)
    for role in END_SITES:
        got = sk.positions[:, sk.names.index(f"{names[role]}_End")]
        np.testing.assert_allclose(got, to_zup(ref[f"{role}_End"]) * unit, atol=1e-9)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_any_channel_order(tmp_path, seed):
    names = NAMES["cmu_motionbuilder"]
    clip = Clip("random", names, 0.01, seed=seed)
    assert any(ch[0] != "Z" for ch in clip.channels.values())
    sk = read_bvh(clip.write(tmp_path / "random.bvh"), scale=0.01, face_x=False)
    ref = clip.fk()
    for role in clip.roles:
        np.testing.assert_allclose(sk.positions[:, sk.names.index(names[role])], to_zup(ref[role]) * 0.01,
                                   atol=1e-9, err_msg=f"{role} {clip.channels[role]}")


def test_xzy_rotation_order_differs_from_zyx(tmp_path):
    """A joint with Xrotation Zrotation Yrotation gets Rx·Rz·Ry, not any other product."""
    text = ("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
            "Xrotation Zrotation Yrotation\n End Site\n {\n  OFFSET 1 0 0\n }\n}\n"
            "MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0 30 40 50\n")
    p = tmp_path / "one.bvh"
    p.write_text(text)
    from lwl2_ros.io.bvh import bvh_forward_kinematics

    m = parse_bvh(p)
    pos = bvh_forward_kinematics(m.joints, m.frames)  # (1, 2, 3)
    expected = Rotation.from_euler("XZY", [30, 40, 50], degrees=True).apply([1.0, 0, 0])
    other = Rotation.from_euler("ZYX", [40, 50, 30], degrees=True).apply([1.0, 0, 0])
    np.testing.assert_allclose(pos[0, 1], expected, atol=1e-12)
    assert np.linalg.norm(pos[0, 1] - other) > 0.1


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_bone_lengths_constant_and_height(tmp_path, family):
    unit = UNITS[UNIT_OF[family]]
    clip = Clip(family, NAMES[family], unit, frames=20, seed=7, extra_root=family == "bandai_namco")
    sk = read_bvh(clip.write(tmp_path / "c.bvh"))
    hips = sk.names.index(sk.keypoints["hips"])
    parents = sk.meta["parents"]
    for j, p in enumerate(parents):
        if p < 0 or j <= hips:  # the root-motion bone (joint_Root → Hips) changes by design
            continue
        lengths = np.linalg.norm(sk.positions[:, j] - sk.positions[:, p], axis=-1)
        assert lengths.std() < 1e-9 * max(1.0, lengths.mean()), sk.names[j]
    # the arm bones are as generated, in metres
    kp = sk.keypoint_positions()
    np.testing.assert_allclose(np.linalg.norm(kp[:, 2] - kp[:, 1], axis=-1), 0.3, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(kp[:, 3] - kp[:, 2], axis=-1), 0.26, atol=1e-6)


@pytest.mark.parametrize("unit", ["m", "cm", "cmu", "inch", "mm"])
def test_unit_inferred_from_skeleton_size(tmp_path, unit):
    clip = Clip("cmu_motionbuilder", NAMES["cmu_motionbuilder"], UNITS[unit], frames=2)
    sk = read_bvh(clip.write(tmp_path / "u.bvh"))
    assert sk.meta["unit"] == unit
    assert sk.meta["scale"] == UNITS[unit]
    # a rest (zero-rotation) frame is as tall as generated
    clip.values = {r: {c: (v * 0 if c.endswith("rotation") else v) for c, v in vals.items()}
                   for r, vals in clip.values.items()}
    sk = read_bvh(clip.write(tmp_path / "rest.bvh"))
    z = sk.positions[0, :, 2]
    assert z.max() - z.min() == pytest.approx(HEIGHT, abs=1e-4)
    assert sk.meta["height_m"] == pytest.approx(HEIGHT, rel=0.25)


def test_explicit_scale_and_skip_frames(tmp_path):
    clip = Clip("cmu_motionbuilder", NAMES["cmu_motionbuilder"], 0.01, frames=6, fps=60.0)
    path = clip.write(tmp_path / "s.bvh")
    full = read_bvh(path, scale=0.02, face_x=False)
    assert full.meta["unit"] == "given" and full.fps == pytest.approx(60.0, rel=1e-6)
    ref = clip.fk()
    np.testing.assert_allclose(full.positions[:, full.names.index("LeftHand")], to_zup(ref["l_hand"]) * 0.02,
                               atol=1e-9)
    cut = read_bvh(path, scale=0.02, face_x=False, skip_frames=2)
    assert cut.n_frames == 4
    np.testing.assert_allclose(cut.positions, full.positions[2:])
    with pytest.raises(BvhError, match=r"skip_frames=6 must be in \[0, 6\)"):
        read_bvh(path, skip_frames=6)
    with pytest.raises(BvhError, match="scale must be a positive"):
        read_bvh(path, scale=-1.0)
    no_end = read_bvh(path, include_end_sites=False)
    assert not any(n.endswith("_End") for n in no_end.names)
    assert len(no_end.meta["parents"]) == len(no_end.names)


def test_faces_x_at_first_frame(tmp_path):
    clip = Clip("cmu_3dsmax", NAMES["cmu_3dsmax"], UNITS["cmu"], frames=4, seed=11)
    sk = read_bvh(clip.write(tmp_path / "f.bvh"), skip_frames=1)
    hips = sk.meta["hip_keypoints"]
    lr = sk.positions[0, sk.names.index(hips["l_hip"])] - sk.positions[0, sk.names.index(hips["r_hip"])]
    assert abs(lr[0]) < 1e-9 and lr[1] > 0  # left hip straight to the left (+y) of the right hip
    plain = read_bvh(clip.write(tmp_path / "f.bvh"), skip_frames=1, face_x=False)
    yaw = sk.meta["heading_yaw"]
    c, s = np.cos(yaw), np.sin(yaw)
    np.testing.assert_allclose(sk.positions, plain.positions @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T,
                               atol=1e-12)


def test_detect_family_tells_the_cmu_conventions_apart():
    mb = list(NAMES["cmu_motionbuilder"].values())
    mx = list(NAMES["cmu_3dsmax"].values())
    assert detect_family(mb) == "cmu_motionbuilder"
    assert detect_family(mx) == "cmu_3dsmax"
    assert detect_family(list(NAMES["bandai_namco"].values())) == "bandai_namco"
    assert detect_family(list(NAMES["character_creator"].values())) == "character_creator"
    assert detect_family(["mixamorig:" + n for n in mb]) == "cmu_motionbuilder"
    # 3ds Max exports with LeftUpArm / LeftLowArm
    old = [n.replace("Shoulder", "UpArm").replace("Elbow", "LowArm").replace("Wrist", "Hand") for n in mx]
    assert detect_family(old) == "cmu_3dsmax"
    with pytest.raises(BvhError, match="known families") as err:
        detect_family(["root", "a", "b"])
    assert "'root'" in str(err.value) and "bandai_namco" in str(err.value)


def test_left_shoulder_is_clavicle_in_motionbuilder_and_shoulder_in_3dsmax(tmp_path):
    mb = read_bvh(Clip("cmu_motionbuilder", NAMES["cmu_motionbuilder"], 0.01).write(tmp_path / "a.bvh"))
    mx = read_bvh(Clip("cmu_3dsmax", NAMES["cmu_3dsmax"], 0.01).write(tmp_path / "b.bvh"))
    assert mb.keypoints["l_shoulder"] == "LeftArm" and mx.keypoints["l_shoulder"] == "LeftShoulder"
    assert mb.names[mb.meta["parents"][mb.names.index("LeftArm")]] == "LeftShoulder"


def test_unknown_naming_and_override(tmp_path):
    names = {r: f"J{i}" for i, r in enumerate(ROLES)}
    path = Clip("cmu_motionbuilder", names, 0.01).write(tmp_path / "odd.bvh")
    with pytest.raises(BvhError, match="unknown joint naming") as err:
        read_bvh(path)
    assert "J0" in str(err.value) and "cmu_3dsmax" in str(err.value)
    override = {k: names[KP_ROLE[k]] for k in KEYPOINTS}
    sk = read_bvh(path, keypoints=override)
    assert sk.meta["family"] == "custom" and sk.keypoints == override
    with pytest.raises(BvhError, match="unknown keys"):
        read_bvh(path, keypoints={**override, "nose": "J0"})
    with pytest.raises(BvhError, match="not in the file"):
        read_bvh(path, keypoints={**override, "hips": "Pelvis"})
    with pytest.raises(BvhError, match="not an ancestor"):
        read_bvh(path, keypoints={**override, "r_hand": names["l_hand"]})
    with pytest.raises(BvhError, match="unknown family 'vicon'"):
        read_bvh(path, family="vicon")


# ----------------------------------------------------------------------------- malformed files
@pytest.fixture
def good_text() -> str:
    return Clip("cmu_motionbuilder", NAMES["cmu_motionbuilder"], 0.01, frames=4).text()


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.bvh"
    p.write_text(text)
    return p


def test_truncated_file(tmp_path, good_text):
    lines = good_text.splitlines()
    p = _write(tmp_path, "\n".join(lines[:-2]) + "\n")
    with pytest.raises(BvhError, match=r"truncated: 'Frames:' says 4 but there are 2 frame lines") as err:
        read_bvh(p)
    assert str(p) in str(err.value)


def test_missing_motion(tmp_path, good_text):
    p = _write(tmp_path, good_text[:good_text.index("MOTION")])
    with pytest.raises(BvhError, match="no MOTION section") as err:
        read_bvh(p)
    assert str(p) in str(err.value)


def test_wrong_value_count_names_line_and_frame(tmp_path, good_text):
    lines = good_text.splitlines()
    n_header = lines.index("MOTION") + 3
    n = len(lines[n_header + 2].split())
    lines[n_header + 2] = " ".join(lines[n_header + 2].split()[:-1])
    with pytest.raises(BvhError, match=rf"line {n_header + 3} \(frame 2\): {n - 1} values, the hierarchy has {n}"):
        read_bvh(_write(tmp_path, "\n".join(lines)))


def test_nan_frame_named(tmp_path, good_text):
    lines = good_text.splitlines()
    n_header = lines.index("MOTION") + 3
    vals = lines[n_header + 1].split()
    vals[10] = "nan"
    lines[n_header + 1] = " ".join(vals)
    with pytest.raises(BvhError, match=r"NaN or infinite values in frame\(s\) \[1\]"):
        read_bvh(_write(tmp_path, "\n".join(lines)))
    vals[10] = "1.#QNAN"
    lines[n_header + 1] = " ".join(vals)
    with pytest.raises(BvhError, match=rf"line {n_header + 2} \(frame 1\): not a number: '1.#QNAN'"):
        read_bvh(_write(tmp_path, "\n".join(lines)))


def test_other_malformed_headers(tmp_path, good_text):
    with pytest.raises(BvhError, match="does not start with HIERARCHY"):
        read_bvh(_write(tmp_path, good_text.replace("HIERARCHY", "HIER")))
    with pytest.raises(BvhError, match="bad channels"):
        read_bvh(_write(tmp_path, good_text.replace("Zrotation", "Wrotation", 1)))
    with pytest.raises(BvhError, match="'Frame Time:' must be > 0"):
        read_bvh(_write(tmp_path, good_text.replace("Frame Time: 0.0083333", "Frame Time: 0")))
    with pytest.raises(BvhError, match="4 frame lines but 'Frames:' says 3"):
        read_bvh(_write(tmp_path, good_text.replace("Frames: 4", "Frames: 3")))
    with pytest.raises(BvhError, match="cannot read BVH file"):
        read_bvh(tmp_path / "missing.bvh")
    assert issubclass(BvhError, SkeletonError)


def test_load_clip_dispatches_bvh(tmp_path, good_text):
    sk = load_clip(_write(tmp_path, good_text), license="mine")
    assert sk.meta["format"] == "bvh" and sk.license == "mine"


# ----------------------------------------------------------------------------- the real clips
REAL_CLIPS = {  # file → (family, fps, license)
    "01_01.bvh": ("cmu_motionbuilder", 120.0, "CMU Graphics Lab Motion Capture Database: free for all uses"),
    "131_01.bvh": ("cmu_3dsmax", 120.0, "CMU Graphics Lab Motion Capture Database: free for all uses"),
    "dataset-2_raise-up-both-hands_normal_001.bvh": ("bandai_namco", 30.0, "CC BY-NC 4.0"),
    "dataset-2_wave-left-hand_normal_001.bvh": ("bandai_namco", 30.0, "CC BY-NC 4.0"),
}


@needs_real
@pytest.mark.parametrize("name", sorted(REAL_CLIPS))
def test_real_clip(name):
    family, fps, lic = REAL_CLIPS[name]
    sk = read_bvh(REAL / name, license=lic)
    assert sk.meta["family"] == family and sk.license == lic
    assert sk.fps == pytest.approx(fps, rel=1e-4)
    assert set(sk.keypoints) == set(KEYPOINTS) and np.isfinite(sk.positions).all()
    hips = sk.names.index(sk.keypoints["hips"])
    for j, p in enumerate(sk.meta["parents"]):
        if p < 0 or j <= hips:
            continue
        lengths = np.linalg.norm(sk.positions[:, j] - sk.positions[:, p], axis=-1)
        if lengths.mean() > 1e-6:
            assert lengths.std() / lengths.mean() < 1e-6, sk.names[j]
    z = sk.positions[0, :, 2]
    assert 1.3 < z.max() - z.min() < 2.0  # first frame, toes to head
    assert 1.35 < sk.meta["height_m"] < 1.95
    kp = sk.keypoint_positions()
    assert 0.8 < kp[0, 0, 2] - z.min() < 1.15  # hips above the lowest point
    upper = np.linalg.norm(kp[:, 2] - kp[:, 1], axis=-1).mean()
    assert 0.2 < upper < 0.35
    # facing +x at frame 0: the left side is +y
    assert kp[0, 4, 1] > kp[0, 1, 1]


@needs_real
def test_real_left_is_left():
    sk = read_bvh(REAL / "dataset-2_wave-left-hand_normal_001.bvh")
    kp = sk.keypoint_positions()
    assert kp[:, 6, 2].max() > kp[:, 4, 2].max() + 0.2  # the left hand waves above the left shoulder
    assert kp[:, 3, 2].max() < kp[:, 1, 2].max()  # the right hand stays below the right shoulder
    both = read_bvh(REAL / "dataset-2_raise-up-both-hands_normal_001.bvh").keypoint_positions()
    assert (both[:, 3, 2] > both[:, 1, 2] + 0.2).any() and (both[:, 6, 2] > both[:, 4, 2] + 0.2).any()


@needs_real
def test_real_cmu_conventions_and_speed():
    t = time.perf_counter()
    mb = read_bvh(REAL / "01_01.bvh")
    elapsed = time.perf_counter() - t
    assert mb.n_frames == 2752 and elapsed < 1.5
    mx = read_bvh(REAL / "131_01.bvh")
    assert mb.keypoints["l_shoulder"] == "LeftArm"
    assert mx.keypoints["l_shoulder"] == "LeftShoulder"  # 131_01's LeftCollar is the clavicle
    assert detect_family(mx.names) == "cmu_3dsmax"
