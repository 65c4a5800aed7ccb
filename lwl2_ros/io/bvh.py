"""BVH motion files → `Skeleton`: a small parser with a vectorised forward kinematics over all frames.

Conventions handled:
- any rotation channel order (the rotation of a joint is the product of its channels' elementary
  rotations in the order listed, e.g. `Zrotation Xrotation Yrotation` → Rz·Rx·Ry), angles in degrees;
- position channels on any joint: a joint's translation from its parent is its OFFSET with the
  components named by its position channels replaced by the channel values (the root of CMU files,
  every joint of the Bandai-Namco files, whose position channels repeat the offsets);
- End Sites, kept as joints named `<parent>_End` (`include_end_sites=False` drops them).

World frame: BVH files are y up. Positions are rotated to z up, (x, y, z)_BVH → (z, x, y), and then
about z so that the character faces +x (left = +y) at the first returned frame, the facing being the
horizontal normal of the hip line (or the shoulder line when no hip joints are named). The yaw applied
is in `meta["heading_yaw"]`.

Units (`scale=None`): the unit is inferred from the skeleton's size, the sum of the two arm chains'
rest lengths (shoulder→elbow→hand, both sides, from the OFFSETs; about 0.62 × body height for the
files at hand). Candidates are metres (1), centimetres (0.01), CMU units (0.0254 / 0.45 m: the CMU ASF
length unit, inches / 0.45), inches (0.0254) and millimetres (0.001); the one whose implied height
(arm sum / 0.62) is closest to 1.7 m in log scale wins; `meta["height_m"]` is that height. The shipped
real clips give CMU units for both CMU conventions (1.56 m and 1.40 m) and cm for Bandai-Namco (1.50 m).

Frame rate: 1 / `Frame Time`, snapped to the nearest integer when within 0.01 % (`.0083333` → 120).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton, SkeletonError

HIP_KEYPOINTS = ("r_hip", "l_hip")
"""Optional extra keypoints (the hip joints), used for the facing direction; stored in `meta["hip_keypoints"]`."""

# keypoint → alternative joint names (matched case-insensitively, after dropping a `namespace:` prefix)
FAMILIES: dict[str, dict[str, tuple[str, ...]]] = {
    # CMU converted with MotionBuilder (also HumanIK / Mixamo names): LeftShoulder is the clavicle.
    "cmu_motionbuilder": {
        "hips": ("Hips",),
        "r_shoulder": ("RightArm",), "r_elbow": ("RightForeArm",), "r_hand": ("RightHand",),
        "l_shoulder": ("LeftArm",), "l_elbow": ("LeftForeArm",), "l_hand": ("LeftHand",),
        "r_hip": ("RightUpLeg",), "l_hip": ("LeftUpLeg",),
    },
    # CMU converted for 3ds Max: LeftCollar is the clavicle, LeftShoulder/LeftElbow/LeftWrist the arm
    # (older exports: LeftUpArm/LeftLowArm/LeftHand).
    "cmu_3dsmax": {
        "hips": ("Hips", "Hip"),
        "r_shoulder": ("RightShoulder", "RightUpArm"), "r_elbow": ("RightElbow", "RightLowArm"),
        "r_hand": ("RightWrist", "RightHand"),
        "l_shoulder": ("LeftShoulder", "LeftUpArm"), "l_elbow": ("LeftElbow", "LeftLowArm"),
        "l_hand": ("LeftWrist", "LeftHand"),
        "r_hip": ("RightHip", "RightUpLeg"), "l_hip": ("LeftHip", "LeftUpLeg"),
    },
    # Bandai-Namco Research Motion dataset: Shoulder_L is the clavicle; 6 channels on every joint.
    "bandai_namco": {
        "hips": ("Hips",),
        "r_shoulder": ("UpperArm_R",), "r_elbow": ("LowerArm_R",), "r_hand": ("Hand_R",),
        "l_shoulder": ("UpperArm_L",), "l_elbow": ("LowerArm_L",), "l_hand": ("Hand_L",),
        "r_hip": ("UpperLeg_R",), "l_hip": ("UpperLeg_L",),
    },
    # Reallusion Character Creator / iClone.
    "character_creator": {
        "hips": ("CC_Base_Hip",),
        "r_shoulder": ("CC_Base_R_Upperarm",), "r_elbow": ("CC_Base_R_Forearm",), "r_hand": ("CC_Base_R_Hand",),
        "l_shoulder": ("CC_Base_L_Upperarm",), "l_elbow": ("CC_Base_L_Forearm",), "l_hand": ("CC_Base_L_Hand",),
        "r_hip": ("CC_Base_R_Thigh",), "l_hip": ("CC_Base_L_Thigh",),
    },
}

UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "cmu": 0.0254 / 0.45, "inch": 0.0254, "mm": 0.001}
"""Candidate length units [m per file unit] for `scale=None`."""

ARMS_PER_HEIGHT = 0.62
"""Sum of both arms' shoulder→elbow→hand lengths / standing height, for the unit inference."""

_BVH_TO_ZUP = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # (x, y, z) → (z, x, y)
_AXES = {"X": 0, "Y": 1, "Z": 2}
_MOTION = re.compile(r"^[ \t]*MOTION[ \t]*\r?$", re.MULTILINE | re.IGNORECASE)


class BvhError(SkeletonError):
    """A BVH file that does not parse, is truncated, has NaN frames or unknown joint naming."""


@dataclass(frozen=True)
class BvhJoint:
    """One joint (or End Site) of a BVH hierarchy."""

    name: str
    parent: int  # index into the joint list, -1 for the root
    offset: tuple[float, float, float]
    channels: tuple[str, ...]  # e.g. ("Xposition", ..., "Zrotation"); empty for End Sites
    end_site: bool = False


@dataclass
class BvhMotion:
    """A parsed BVH file in its own units and axes."""

    path: str
    joints: list[BvhJoint]
    frame_time: float
    frames: np.ndarray  # (T, C) channel values, in the file's channel order


# ----------------------------------------------------------------------------------------- parsing
def _tokens(text: str) -> list[tuple[str, int]]:
    """Whitespace tokens of the hierarchy with their 1-based line numbers."""
    out: list[tuple[str, int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        out.extend((tok, lineno) for tok in line.split())
    return out


def _parse_hierarchy(path: str, text: str) -> list[BvhJoint]:
    toks = _tokens(text)
    joints: list[BvhJoint] = []
    i = 0

    def fail(msg: str, at: int) -> BvhError:
        line = toks[min(at, len(toks) - 1)][1] if toks else 1
        return BvhError(f"{path}: line {line}: {msg}")

    def take_floats(at: int, n: int) -> list[float]:
        vals = toks[at:at + n]
        if len(vals) < n:
            raise fail(f"expected {n} numbers, the file ends", at)
        try:
            return [float(t) for t, _ in vals]
        except ValueError:
            raise fail(f"expected {n} numbers, got {[t for t, _ in vals]}", at) from None

    if not toks or toks[0][0].upper() != "HIERARCHY":
        raise BvhError(f"{path}: not a BVH file (it does not start with HIERARCHY)")
    i = 1
    stack: list[int] = []  # open joints
    pending: tuple[str, int, bool] | None = None  # (name, parent, end site) waiting for its '{'
    while i < len(toks):
        tok, _ = toks[i]
        key = tok.upper()
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and (stack or joints):
                raise fail("only one ROOT is supported", i)
            if key == "JOINT" and not stack:
                raise fail("JOINT outside of a ROOT", i)
            if key == "JOINT" and joints[stack[-1]].end_site:
                raise fail(f"JOINT inside the End Site of {joints[joints[stack[-1]].parent].name!r}", i)
            if i + 1 >= len(toks):
                raise fail(f"{tok} without a name", i)
            pending = (toks[i + 1][0], stack[-1] if stack else -1, False)
            i += 2
        elif key == "END":
            if not stack:
                raise fail("End Site outside of a joint", i)
            enclosing = joints[stack[-1]]
            pending = (f"{enclosing.name}_End", stack[-1], True)
            i += 2 if i + 1 < len(toks) and toks[i + 1][0].upper() == "SITE" else 1
        elif tok == "{":
            if pending is None:
                raise fail("'{' without a ROOT, JOINT or End Site before it", i)
            name, parent, end_site = pending
            joints.append(BvhJoint(name, parent, (0.0, 0.0, 0.0), (), end_site))  # filled by OFFSET, CHANNELS
            stack.append(len(joints) - 1)
            pending = None
            i += 1
        elif tok == "}":
            if not stack:
                raise fail("unbalanced '}'", i)
            stack.pop()
            i += 1
            if not stack:
                break
        elif key == "OFFSET":
            if not stack:
                raise fail("OFFSET outside of a joint", i)
            j = stack[-1]
            off = take_floats(i + 1, 3)
            joints[j] = replace(joints[j], offset=(off[0], off[1], off[2]))
            i += 4
        elif key == "CHANNELS":
            if not stack:
                raise fail("CHANNELS outside of a joint", i)
            j = stack[-1]
            try:
                n = int(toks[i + 1][0])
            except (IndexError, ValueError):
                raise fail("CHANNELS must be followed by a count", i) from None
            chans = tuple(t for t, _ in toks[i + 2:i + 2 + n])
            valid = {f"{a}{k}" for a in "XYZ" for k in ("position", "rotation")}
            bad = [c for c in chans if c.capitalize() not in valid]
            if len(chans) < n or bad:
                raise fail(f"joint {joints[j].name!r}: bad channels {list(chans)}; valid: {sorted(valid)}", i)
            joints[j] = replace(joints[j], channels=tuple(c.capitalize() for c in chans))
            i += 2 + n
        elif key == "MOTION":
            break
        else:
            raise fail(f"unexpected token {tok!r}", i)
    if stack:
        raise BvhError(f"{path}: the HIERARCHY ends inside joint {joints[stack[-1]].name!r} (missing '}}')")
    if pending is not None:
        raise BvhError(f"{path}: the HIERARCHY ends after {pending[0]!r} (missing '{{')")
    if not joints:
        raise BvhError(f"{path}: the HIERARCHY has no ROOT joint")
    names = [j.name for j in joints]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise BvhError(f"{path}: duplicate joint names {dup}")
    return joints


def _parse_motion(path: str, text: str, n_channels: int, first_line: int) -> tuple[float, np.ndarray]:
    """Frames: / Frame Time: / frame lines → (frame time, (T, C) values)."""
    lines = text.splitlines()
    k = 0

    def header(label: str) -> str:
        nonlocal k
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines):
            raise BvhError(f"{path}: the MOTION section ends before {label!r}")
        line = lines[k]
        head, _, value = line.partition(":")
        if head.strip().lower() != label.lower():
            raise BvhError(f"{path}: line {first_line + k}: expected {label!r}, got {line.strip()[:60]!r}")
        k += 1
        return value.strip()

    raw = header("Frames")
    try:
        n_frames = int(raw)
    except ValueError:
        raise BvhError(f"{path}: line {first_line + k - 1}: 'Frames:' must be an integer, got {raw!r}") from None
    raw = header("Frame Time")
    try:
        frame_time = float(raw)
    except ValueError:
        raise BvhError(f"{path}: line {first_line + k - 1}: 'Frame Time:' must be a number, got {raw!r}") from None
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise BvhError(f"{path}: line {first_line + k - 1}: 'Frame Time:' must be > 0, got {frame_time}")
    if n_frames < 1:
        raise BvhError(f"{path}: 'Frames:' is {n_frames}; a clip needs at least one frame")
    body = lines[k:]
    rows = [(first_line + k + r, line.split()) for r, line in enumerate(body) if line.strip()]
    if len(rows) < n_frames:
        raise BvhError(f"{path}: truncated: 'Frames:' says {n_frames} but there are {len(rows)} frame lines")
    if len(rows) > n_frames:
        raise BvhError(f"{path}: line {rows[n_frames][0]}: {len(rows)} frame lines but 'Frames:' says {n_frames}")
    for f, (lineno, vals) in enumerate(rows):
        if len(vals) != n_channels:
            raise BvhError(f"{path}: line {lineno} (frame {f}): {len(vals)} values, the hierarchy has "
                           f"{n_channels} channels")
    try:
        frames = np.array([v for _, vals in rows for v in vals], dtype=float).reshape(n_frames, n_channels)
    except ValueError:
        for f, (lineno, vals) in enumerate(rows):
            try:
                [float(v) for v in vals]
            except ValueError:
                bad = next(v for v in vals if not _is_float(v))
                raise BvhError(f"{path}: line {lineno} (frame {f}): not a number: {bad!r}") from None
        raise
    finite = np.isfinite(frames).all(axis=1)  # (T,)
    if not finite.all():
        bad_frames = np.flatnonzero(~finite)
        raise BvhError(f"{path}: NaN or infinite values in frame(s) {bad_frames[:10].tolist()}"
                       f"{' ...' if bad_frames.size > 10 else ''} (line {rows[bad_frames[0]][0]} is the first), "
                       f"{bad_frames.size} of {n_frames} frames")
    return frame_time, frames


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def parse_bvh(path: str | Path) -> BvhMotion:
    """Read a BVH file's hierarchy and frames, without any unit or axis change."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except OSError as err:
        raise BvhError(f"{p}: cannot read BVH file: {err.strerror or err}") from None
    found = _MOTION.search(text)
    if found is None:
        raise BvhError(f"{p}: no MOTION section (the file may be truncated)")
    head, motion_body = text[:found.start()], text[found.end() + 1:]  # the lines after MOTION
    joints = _parse_hierarchy(str(p), head)
    n_channels = sum(len(j.channels) for j in joints)
    frame_time, frames = _parse_motion(str(p), motion_body, n_channels, text[:found.end()].count("\n") + 2)
    return BvhMotion(str(p), joints, frame_time, frames)


# ----------------------------------------------------------------------------------------- FK
def _axis_rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Elementary rotations about x/y/z: axis (n,) in {0,1,2}, angle (T, n) [rad] → (T, n, 3, 3)."""
    T, n = angle.shape
    c, s = np.cos(angle), np.sin(angle)  # (T, n)
    R = np.zeros((T, n, 3, 3))
    for a in range(3):
        cols = np.flatnonzero(axis == a)
        if cols.size == 0:
            continue
        b, d = (a + 1) % 3, (a + 2) % 3
        R[:, cols, a, a] = 1.0
        R[:, cols, b, b] = c[:, cols]
        R[:, cols, d, d] = c[:, cols]
        R[:, cols, b, d] = -s[:, cols]
        R[:, cols, d, b] = s[:, cols]
    return R


def bvh_forward_kinematics(joints: list[BvhJoint], frames: np.ndarray) -> np.ndarray:
    """World positions of every joint in the file's units and axes: (T, C) → (T, J, 3)."""
    T, J = frames.shape[0], len(joints)
    trans = np.broadcast_to(np.array([j.offset for j in joints], dtype=float), (T, J, 3)).copy()  # (T, J, 3)
    local = np.broadcast_to(np.eye(3), (T, J, 3, 3)).copy()  # (T, J, 3, 3)
    slots: list[list[tuple[int, int, int]]] = []  # slot k → [(joint, axis, column)]
    col = 0
    for ji, j in enumerate(joints):
        k = 0
        for ch in j.channels:
            axis = _AXES[ch[0]]
            if ch.endswith("position"):
                trans[:, ji, axis] = frames[:, col]
            else:
                if len(slots) <= k:
                    slots.append([])
                slots[k].append((ji, axis, col))
                k += 1
            col += 1
    for slot in slots:
        idx = np.array([s[0] for s in slot])
        rot = _axis_rotations(np.array([s[1] for s in slot]), np.radians(frames[:, [s[2] for s in slot]]))
        local[:, idx] = local[:, idx] @ rot
    world_R = np.empty((T, J, 3, 3))
    world_p = np.empty((T, J, 3))
    depth = np.zeros(J, dtype=int)
    for ji, j in enumerate(joints):  # parents come before their children
        depth[ji] = 0 if j.parent < 0 else depth[j.parent] + 1
    parents = np.array([j.parent for j in joints])
    roots = np.flatnonzero(depth == 0)
    world_R[:, roots], world_p[:, roots] = local[:, roots], trans[:, roots]
    for d in range(1, int(depth.max()) + 1):  # one level of the tree at a time
        idx = np.flatnonzero(depth == d)
        pr = world_R[:, parents[idx]]  # (T, n, 3, 3)
        world_R[:, idx] = pr @ local[:, idx]
        world_p[:, idx] = world_p[:, parents[idx]] + (pr @ trans[:, idx, :, None])[..., 0]
    return world_p


# ----------------------------------------------------------------------------------------- naming
def _norm(name: str) -> str:
    return name.rsplit(":", 1)[-1].lower()


def _resolve(table: dict[str, tuple[str, ...]], names: list[str]) -> dict[str, str]:
    """keypoint → actual joint name for the keypoints of `table` found in `names`."""
    lookup: dict[str, str] = {}  # normalised name → the first joint name with it
    for n in names:
        lookup.setdefault(_norm(n), n)
    out: dict[str, str] = {}
    for kp, alts in table.items():
        for alt in alts:
            if alt.lower() in lookup:
                out[kp] = lookup[alt.lower()]
                break
    return out


def detect_family(joint_names: list[str] | tuple[str, ...]) -> str:
    """Which naming family (a key of FAMILIES) names all seven keypoints; BvhError when none or several."""
    names = list(joint_names)
    found = [f for f, table in FAMILIES.items() if all(k in _resolve(table, names) for k in KEYPOINTS)]
    if len(found) == 1:
        return found[0]
    if not found:
        raise BvhError(f"unknown joint naming: no known family names all of {list(KEYPOINTS)}; joints: {names}; "
                       f"known families: {sorted(FAMILIES)} (pass keypoints={{keypoint: joint}} to map them)")
    raise BvhError(f"ambiguous joint naming: families {found} all match; pass family= one of them; joints: {names}")


def keypoint_map(joint_names: list[str] | tuple[str, ...], family: str | None = None,
                 keypoints: dict[str, str] | None = None) -> tuple[str, dict[str, str], dict[str, str]]:
    """(family, keypoint → joint for KEYPOINTS, hip keypoint → joint for the hips found).

    `keypoints` overrides entries of the family table; when it names all seven keypoints no family is
    needed and the family is "custom".
    """
    names = list(joint_names)
    override = dict(keypoints or {})
    valid = KEYPOINTS + HIP_KEYPOINTS
    bad_keys = [k for k in override if k not in valid]
    if bad_keys:
        raise BvhError(f"keypoints override has unknown keys {bad_keys}; valid: {list(valid)}")
    bad_joints = {k: v for k, v in override.items() if v not in names}
    if bad_joints:
        raise BvhError(f"keypoints override names joints not in the file {bad_joints}; joints: {names}")
    if family is not None:
        if family not in FAMILIES:
            raise BvhError(f"unknown family {family!r}; known families: {sorted(FAMILIES)}")
        fam = family
    elif all(k in override for k in KEYPOINTS):
        fam = "custom"
    else:
        fam = detect_family(names)
    mapping = _resolve(FAMILIES[fam], names) if fam in FAMILIES else {}
    mapping.update(override)
    missing = [k for k in KEYPOINTS if k not in mapping]
    if missing:
        raise BvhError(f"family {fam!r}: keypoints {missing} not found; joints: {names}; "
                       f"expected names: { {k: FAMILIES[fam][k] for k in missing} }")
    return fam, {k: mapping[k] for k in KEYPOINTS}, {k: mapping[k] for k in HIP_KEYPOINTS if k in mapping}


def _check_chains(path: str, joints: list[BvhJoint], kp: dict[str, str]) -> None:
    """hips → shoulder → elbow → hand must follow the hierarchy (each an ancestor of the next)."""
    index = {j.name: i for i, j in enumerate(joints)}

    def ancestors(i: int) -> set[int]:
        out = set()
        while joints[i].parent >= 0:
            i = joints[i].parent
            out.add(i)
        return out

    for side in ("r", "l"):
        chain = ["hips", f"{side}_shoulder", f"{side}_elbow", f"{side}_hand"]
        for a, b in zip(chain, chain[1:]):
            if index[kp[a]] not in ancestors(index[kp[b]]):
                raise BvhError(f"{path}: keypoint {a} = joint {kp[a]!r} is not an ancestor of {b} = joint "
                               f"{kp[b]!r}; check the keypoint mapping {kp}")


# ----------------------------------------------------------------------------------------- units, axes
def infer_scale(joints: list[BvhJoint], kp: dict[str, str]) -> tuple[float, str, float]:
    """(metres per unit, unit name, height estimate in file units) from the arms' rest lengths."""
    index = {j.name: i for i, j in enumerate(joints)}

    def chain_length(top: str, bottom: str) -> float:
        i, total = index[bottom], 0.0
        while i != index[top] and i >= 0:
            total += float(np.linalg.norm(joints[i].offset))
            i = joints[i].parent
        return total

    arms = sum(chain_length(kp[f"{s}_shoulder"], kp[f"{s}_hand"]) for s in ("r", "l"))
    height = arms / ARMS_PER_HEIGHT
    if not height > 0:
        raise BvhError(f"cannot infer the unit: the arms {kp} have zero rest length; pass scale=")
    unit = min(UNITS, key=lambda u: abs(math.log(height * UNITS[u] / 1.7)))
    return UNITS[unit], unit, height


def facing_yaw(positions: np.ndarray, names: tuple[str, ...], pairs: list[tuple[str, str]]) -> float | None:
    """Yaw [rad] of the character's facing at frame 0 (z-up positions (T, J, 3)), from the first usable
    (right, left) joint pair: facing = (left − right) × z. None when no pair is horizontal enough."""
    for r, l in pairs:
        lr = positions[0, names.index(l)] - positions[0, names.index(r)]  # (3,)
        fwd = np.cross(lr, [0.0, 0.0, 1.0])
        if np.linalg.norm(fwd) > 0.2 * np.linalg.norm(lr) > 0:
            return float(math.atan2(fwd[1], fwd[0]))
    return None


# ----------------------------------------------------------------------------------------- reader
def frame_rate(frame_time: float) -> float:
    """1 / frame_time, snapped to the nearest integer when within 0.01 % of it (files round the frame time:
    `.0083333` is 120 fps); 29.97 stays 29.97."""
    fps = 1.0 / frame_time
    return float(round(fps)) if round(fps) > 0 and abs(fps - round(fps)) <= 1e-4 * fps else fps


def read_bvh(path: str | Path, *, scale: float | None = None, family: str | None = None,
             keypoints: dict[str, str] | None = None, skip_frames: int = 0, license: str = "unknown",
             include_end_sites: bool = True, face_x: bool = True) -> Skeleton:
    """Read a BVH file into a Skeleton: every joint's world position [m], z up, facing +x at frame 0.

    Args:
        path: the .bvh file.
        scale: metres per file unit; None infers it (module docstring).
        family: a key of FAMILIES; None detects it from the joint names.
        keypoints: keypoint → joint name entries that override the family table.
        skip_frames: frames to drop at the start (e.g. a T-pose calibration frame).
        license: the license of the clip (CMU: "CMU Graphics Lab Motion Capture Database: free for all
            uses"; Bandai-Namco: "CC BY-NC 4.0").
        include_end_sites: keep End Sites as joints `<parent>_End`.
        face_x: rotate about z so the character faces +x at the first returned frame.
    """
    t0 = time.perf_counter()
    motion = parse_bvh(path)
    src = motion.path
    all_names = [j.name for j in motion.joints]
    fam, kp, hips = keypoint_map([j.name for j in motion.joints if not j.end_site], family, keypoints)
    _check_chains(src, motion.joints, kp)
    inferred, unit, height = infer_scale(motion.joints, kp)
    if scale is None:
        scale = inferred
    else:
        if not (scale > 0 and math.isfinite(scale)):
            raise BvhError(f"{src}: scale must be a positive number of metres per unit, got {scale}")
        unit = "given"
    if not 0 <= skip_frames < motion.frames.shape[0]:
        raise BvhError(f"{src}: skip_frames={skip_frames} must be in [0, {motion.frames.shape[0]}) "
                       f"(the file has {motion.frames.shape[0]} frames)")
    pos = bvh_forward_kinematics(motion.joints, motion.frames[skip_frames:])  # (T, J, 3) file units, y up
    pos = (pos @ _BVH_TO_ZUP.T) * scale  # (T, J, 3) m, z up
    names = tuple(all_names)
    yaw = 0.0
    if face_x:
        pairs = [(hips["r_hip"], hips["l_hip"])] if len(hips) == 2 else []
        pairs.append((kp["r_shoulder"], kp["l_shoulder"]))
        found = facing_yaw(pos, names, pairs)
        if found is not None:
            yaw = -found
            c, s = math.cos(yaw), math.sin(yaw)
            pos = pos @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    parents = tuple(j.parent for j in motion.joints)
    keep = np.array([i for i, j in enumerate(motion.joints) if include_end_sites or not j.end_site])
    if not include_end_sites:
        remap = {old: new for new, old in enumerate(keep.tolist())}
        parents = tuple(remap.get(parents[i], -1) for i in keep.tolist())
        names = tuple(names[i] for i in keep.tolist())
        pos = pos[:, keep]
    meta = {
        "format": "bvh", "family": fam, "scale": scale, "unit": unit, "height_m": height * scale,
        "frame_time": motion.frame_time,
        "parents": parents, "hip_keypoints": hips, "heading_yaw": yaw, "skipped_frames": skip_frames,
        "end_sites": tuple(j.name for j in motion.joints if j.end_site and include_end_sites),
        "parse_s": time.perf_counter() - t0,
    }
    return Skeleton(names=names, positions=pos, fps=frame_rate(motion.frame_time), keypoints=kp, source=src,
                    license=license, meta=meta)
