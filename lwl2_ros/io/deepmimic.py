"""DeepMimic clips (the humanoid3d_*.txt files in pybullet_data) → `Skeleton`, by a numpy FK of humanoid.urdf.

Each key frame is 44 floats: duration to the next key frame, root position (Y up, metres), root and
joint quaternions (w, x, y, z) and knee/elbow angles (layout in ../shared/mocap/DEEPMIMIC_FORMAT.md).
Quaternions are normalised (several shipped clips hold non-unit ones). Key frames are placed at the
cumulative sum of their durations; frames are resampled at a uniform rate by slerp of quaternions and
linear interpolation of the root position and the knee/elbow angles, as pybullet's
`HumanoidPoseInterpolator`. Positions are the URDF link frames of the character (loaded with
`globalScaling=0.25`), turned from DeepMimic's axes (Y up, facing +x, +z right) into x forward, y left,
z up: (x, y, z)_DM → (x, −z, y).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lwl2_ros.core.robot.skeleton import Skeleton, SkeletonError

LICENSE = "zlib (pybullet_data) / DeepMimic clips"
FRAME_SIZE = 44

JOINTS = ("root", "chest", "neck", "head",
          "r_hip", "r_knee", "r_ankle", "r_shoulder", "r_elbow", "r_wrist",
          "l_hip", "l_knee", "l_ankle", "l_shoulder", "l_elbow", "l_wrist")
"""Joints of the returned Skeleton: the URDF link frames plus `head`, the centre of the neck link's sphere."""

KEYPOINT_MAP = {"hips": "root", "r_shoulder": "r_shoulder", "r_elbow": "r_elbow", "r_hand": "r_wrist",
                "l_shoulder": "l_shoulder", "l_elbow": "l_elbow", "l_hand": "l_wrist"}

_S = 0.25  # globalScaling of humanoid.urdf
# joint → (parent, offset in the parent's frame [m] (DeepMimic axes), rotation: quaternion start index in a
# frame, or ("z", index) for a revolute joint about local z, or None for a fixed frame)
_TREE: dict[str, tuple[str | None, tuple[float, float, float], int | tuple[str, int] | None]] = {
    "root": (None, (0.0, 0.0, 0.0), 4),
    "chest": ("root", (0.0, 0.944604 * _S, 0.0), 8),
    "neck": ("chest", (0.0, 0.895576 * _S, 0.0), 12),
    "head": ("neck", (0.0, 0.7 * _S, 0.0), None),
    "r_hip": ("root", (0.0, 0.0, 0.339548 * _S), 16),
    "r_knee": ("r_hip", (0.0, -1.686184 * _S, 0.0), ("z", 20)),
    "r_ankle": ("r_knee", (0.0, -1.63948 * _S, 0.0), 21),
    "r_shoulder": ("chest", (-0.0962 * _S, 0.974 * _S, 0.73244 * _S), 25),
    "r_elbow": ("r_shoulder", (0.0, -1.099152 * _S, 0.0), ("z", 29)),
    "r_wrist": ("r_elbow", (0.0, -1.035788 * _S, 0.0), None),
    "l_hip": ("root", (0.0, 0.0, -0.339548 * _S), 30),
    "l_knee": ("l_hip", (0.0, -1.686184 * _S, 0.0), ("z", 34)),
    "l_ankle": ("l_knee", (0.0, -1.63948 * _S, 0.0), 35),
    "l_shoulder": ("chest", (-0.0962 * _S, 0.974 * _S, -0.73244 * _S), 39),
    "l_elbow": ("l_shoulder", (0.0, -1.099152 * _S, 0.0), ("z", 43)),
    "l_wrist": ("l_elbow", (0.0, -1.035788 * _S, 0.0), None),
}
_QUAT_STARTS = (4, 8, 12, 16, 21, 25, 30, 35, 39)
_QUAT_NAMES = dict(zip(_QUAT_STARTS, ("root", "chest", "neck", "r_hip", "r_ankle", "r_shoulder", "l_hip",
                                      "l_ankle", "l_shoulder")))
_ANGLES = (20, 29, 34, 43)
DM_TO_ZUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""(x, y, z)_DM → (x, −z, y): x forward, y left, z up."""


class DeepMimicError(SkeletonError):
    """A DeepMimic clip that does not parse or holds invalid frames."""


def deepmimic_clips() -> list[Path]:
    """The humanoid clips shipped in pybullet_data, sorted by name."""
    import pybullet_data

    return sorted((Path(pybullet_data.getDataPath()) / "data" / "motions").glob("humanoid3d_*.txt"))


def read_frames(path: str | Path) -> tuple[np.ndarray, str, dict]:
    """(key frames (N, 44) with unit quaternions, Loop value, the other JSON keys) of a clip file."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as err:
        raise DeepMimicError(f"{p}: cannot read DeepMimic clip: {err.strerror or err}") from None
    except json.JSONDecodeError as err:
        raise DeepMimicError(f"{p}: not a DeepMimic clip (JSON error at line {err.lineno}: {err.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("Frames"), list) or not data["Frames"]:
        raise DeepMimicError(f"{p}: not a DeepMimic clip: expected a JSON object with a non-empty 'Frames' list")
    for i, f in enumerate(data["Frames"]):
        if not isinstance(f, list) or len(f) != FRAME_SIZE:
            n = len(f) if isinstance(f, list) else type(f).__name__
            raise DeepMimicError(f"{p}: frame {i} has {n} values, expected {FRAME_SIZE}")
    try:
        frames = np.array(data["Frames"], dtype=float)  # (N, 44)
    except (TypeError, ValueError):
        raise DeepMimicError(f"{p}: 'Frames' holds non-numeric values") from None
    bad = np.flatnonzero(~np.isfinite(frames).all(axis=1))
    if bad.size:
        raise DeepMimicError(f"{p}: NaN or infinite values in key frame(s) {bad[:10].tolist()}")
    neg = np.flatnonzero(frames[:, 0] < 0)
    if neg.size:
        raise DeepMimicError(f"{p}: negative key-frame duration in frame(s) {neg[:10].tolist()}")
    for s in _QUAT_STARTS:
        q = frames[:, s:s + 4]  # (N, 4)
        norm = np.linalg.norm(q, axis=1)
        zero = np.flatnonzero(norm < 1e-6)
        if zero.size:
            raise DeepMimicError(f"{p}: zero quaternion for joint {_QUAT_NAMES[s]!r} in frame(s) "
                                 f"{zero[:10].tolist()}")
        frames[:, s:s + 4] = q / norm[:, None]
    loop = str(data.get("Loop", "none"))
    return frames, loop, {k: v for k, v in data.items() if k not in ("Frames", "Loop")}


def _slerp(q0: np.ndarray, q1: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Shortest-path slerp of unit quaternions (T, 4), (T, 4) at fractions a (T,) → (T, 4)."""
    dot = np.sum(q0 * q1, axis=1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.abs(dot).clip(max=1.0)
    theta = np.arccos(dot)
    small = theta < 1e-6
    sin = np.where(small, 1.0, np.sin(theta))
    w0 = np.where(small, 1.0 - a, np.sin((1.0 - a) * theta) / sin)
    w1 = np.where(small, a, np.sin(a * theta) / sin)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def key_times(frames: np.ndarray) -> np.ndarray:
    """(N,) time of each key frame [s]: the cumulative durations of the frames before it."""
    return np.concatenate([[0.0], np.cumsum(frames[:-1, 0])])


def resample(frames: np.ndarray, fps: float) -> np.ndarray:
    """Key frames (N, 44) → frames (T, 44) at times k / fps over the clip's length (duration column dropped
    to the sampling period)."""
    t_key = key_times(frames)  # (N,)
    n_out = int(math.floor(t_key[-1] * fps + 1e-6)) + 1
    t = np.arange(n_out) / fps  # (T,)
    i = np.clip(np.searchsorted(t_key, t, side="right") - 1, 0, max(len(frames) - 2, 0))
    j = np.minimum(i + 1, len(frames) - 1)
    d = t_key[j] - t_key[i]
    a = np.where(d > 0, (t - t_key[i]) / np.where(d > 0, d, 1.0), 0.0).clip(0.0, 1.0)  # (T,)
    out = frames[i] + a[:, None] * (frames[j] - frames[i])  # lerp: root position and angles
    for s in _QUAT_STARTS:
        out[:, s:s + 4] = _slerp(frames[i, s:s + 4], frames[j, s:s + 4], a)
    out[:, 0] = 1.0 / fps
    return out


def _quat_matrices(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (T, 4) as (w, x, y, z) → rotation matrices (T, 3, 3)."""
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def forward_kinematics(frames: np.ndarray) -> np.ndarray:
    """Frames (T, 44) with unit quaternions → (T, len(JOINTS), 3) link positions in DeepMimic axes [m]."""
    T = frames.shape[0]
    R: dict[str, np.ndarray] = {}
    P: dict[str, np.ndarray] = {}
    for name in JOINTS:
        parent, offset, rot = _TREE[name]
        if parent is None:
            P[name] = frames[:, 1:4].copy()
            base = np.broadcast_to(np.eye(3), (T, 3, 3))
        else:
            P[name] = P[parent] + R[parent] @ np.asarray(offset)
            base = R[parent]
        if rot is None:
            R[name] = base
        elif isinstance(rot, tuple):
            ang = frames[:, rot[1]]
            c, s, zero, one = np.cos(ang), np.sin(ang), np.zeros(T), np.ones(T)
            rz = np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1),
                           np.stack([zero, zero, one], -1)], -2)  # (T, 3, 3)
            R[name] = base @ rz
        else:
            R[name] = base @ _quat_matrices(frames[:, rot:rot + 4])
    return np.stack([P[n] for n in JOINTS], axis=1)


def _snap(fps: float) -> float:
    """The nearest integer rate when within 0.01 % (durations are stored rounded: 0.016666 s is 60 fps)."""
    return float(round(fps)) if round(fps) > 0 and abs(fps - round(fps)) <= 1e-4 * fps else fps


def read_deepmimic(path: str | Path, *, fps: float | None = None, license: str = LICENSE) -> Skeleton:
    """Read a DeepMimic clip into a Skeleton (x forward, y left, z up, metres).

    Args:
        path: a humanoid3d_*.txt clip.
        fps: output frame rate; None keeps the key frames when they are evenly spaced (fps = 1 / duration,
            snapped to the nearest integer when within 0.01 %: 0.016666 s → 60) and otherwise resamples at
            the most common key-frame rate (snapped the same way).
        license: recorded in the Skeleton.
    """
    p = Path(path)
    keys, loop, extra = read_frames(p)
    d = keys[:-1, 0]  # (N-1,) durations between key frames
    positive = d[d > 0]
    if fps is not None and not (fps > 0 and math.isfinite(fps)):
        raise DeepMimicError(f"{p}: fps must be a positive number, got {fps}")
    if len(keys) == 1 or positive.size == 0:
        if fps is None and keys[0, 0] <= 0:
            raise DeepMimicError(f"{p}: a single key frame with no duration; pass fps=")
        frames, rate = keys, fps or 1.0 / keys[0, 0]
    elif fps is None and positive.size == d.size and np.ptp(d) <= 1e-6 * d.max():
        frames, rate = keys, _snap(1.0 / float(d.mean()))
    else:
        if fps is None:
            values, counts = np.unique(np.round(positive, 6), return_counts=True)
            fps = _snap(1.0 / float(values[np.argmax(counts)]))
        frames, rate = resample(keys, fps), fps
    pos = forward_kinematics(frames) @ DM_TO_ZUP.T  # (T, J, 3)
    meta = {"format": "deepmimic", "loop": loop, "key_frames": len(keys), "duration_s": float(d.sum()),
            "parents": tuple(-1 if _TREE[n][0] is None else JOINTS.index(_TREE[n][0]) for n in JOINTS),
            "hip_keypoints": {"r_hip": "r_hip", "l_hip": "l_hip"}, **extra}
    return Skeleton(names=JOINTS, positions=pos, fps=rate, keypoints=dict(KEYPOINT_MAP), source=str(p),
                    license=license, meta=meta)
