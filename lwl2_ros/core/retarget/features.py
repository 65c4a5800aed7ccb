"""The 15-D human pose feature of LWL² (paper §V; DESIGN §1) and its z-scoring.

Five unit vectors, hip→neck, R shoulder→elbow, R elbow→hand, L shoulder→elbow, L elbow→hand (neck = the
shoulder midpoint), each expressed in a heading frame: z = world up, x = the horizontal facing direction,
y = z × x. The feature is therefore invariant to yaw about z while torso lean stays in hip→neck.

Facing direction: the horizontal normal (left − right) × z of the hip line when hip joints are given
(`hip_line`), else of the shoulder line. Where that line is within ~6° of vertical (its horizontal part
< 0.1 of its length), the torso's forward (left − right) × (neck − hips), made horizontal, is used; where
that is degenerate too (lying flat), the previous frame's heading (+x for a first frame).

The robot uses the same definition with its root at the origin: `robot_features(heading="base")` takes
+x of the base, which matches human features computed with a hip line (the base is the robot's pelvis);
`heading="shoulders"` matches human features computed from the shoulder line.

In a live stream the native extension computes `frame_features` (`native.py`, `Frames`); this Python code is the
reference the tests compare it with (`LWL2_NATIVE=0` selects it explicitly, reported as `verdict_path`), and what
the training data and offline tools use."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton, SkeletonError

FEATURE_NAMES = tuple(f"{v}_{a}" for v in ("hip_neck", "r_upper_arm", "r_forearm", "l_upper_arm", "l_forearm")
                      for a in "xyz")
"""Names of the 15 feature components, in order."""

ROBOT_HEADINGS = ("base", "shoulders")

_HIPS, _RS, _RE, _RH, _LS, _LE, _LH = range(7)  # KEYPOINTS order
_Z = np.array([0.0, 0.0, 1.0])


class FeatureError(SkeletonError):
    """Keypoints or features of the wrong shape, NaN input, degenerate bones, or bad statistics."""


def _check_points(kp: np.ndarray, n: int, what: str, allow_nan: bool) -> np.ndarray:
    kp = np.asarray(kp, dtype=float)
    if kp.ndim == 2:
        kp = kp[None]
    if kp.ndim != 3 or kp.shape[1:] != (n, 3):
        raise FeatureError(f"{what}: expected shape (T, {n}, 3), got {kp.shape}")
    if not allow_nan:
        bad = np.flatnonzero(~np.isfinite(kp).all(axis=(1, 2)))
        if bad.size:
            raise FeatureError(f"{what}: NaN or infinite positions in frame(s) {bad[:10].tolist()}"
                               f"{' ...' if bad.size > 10 else ''} ({bad.size} of {kp.shape[0]}); "
                               "drop or fill those frames, or pass allow_nan=True to get NaN rows")
    return kp


def _unit(v: np.ndarray, what: str, allow_nan: bool) -> np.ndarray:
    """Rows of v (T, 3) normalised; zero-length rows are an error (or NaN with allow_nan)."""
    n = np.linalg.norm(v, axis=-1)  # (T,)
    zero = np.flatnonzero(n < 1e-9)
    if zero.size and not allow_nan:
        raise FeatureError(f"{what} has zero length in frame(s) {zero[:10].tolist()} (coincident keypoints)")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n[:, None] < 1e-9, np.nan, v / n[:, None])


def _horizontal(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v with z zeroed (T, 3), its norm (T,))."""
    h = v.copy()
    h[:, 2] = 0.0
    return h, np.linalg.norm(h, axis=-1)


def heading_frames(kp: np.ndarray, hip_line: np.ndarray | None = None, *, allow_nan: bool = False) -> np.ndarray:
    """Heading frames (T, 3, 3) of keypoints (T, 7, 3) in KEYPOINTS order; columns = x, y, z in world axes.

    Args:
        kp: keypoint positions, z up.
        hip_line: optional (T, 2, 3) right and left hip joint positions; the facing comes from them when given.
        allow_nan: NaN frames give NaN frames instead of an error.
    """
    kp = _check_points(kp, len(KEYPOINTS), "keypoints", allow_nan)
    T = kp.shape[0]
    if hip_line is not None:
        hip_line = _check_points(hip_line, 2, "hip_line", allow_nan)
        if hip_line.shape[0] != T:
            raise FeatureError(f"hip_line has {hip_line.shape[0]} frames, keypoints have {T}")
        lr = hip_line[:, 1] - hip_line[:, 0]  # (T, 3) right → left
    else:
        lr = kp[:, _LS] - kp[:, _RS]
    fwd = np.cross(lr, _Z)  # (T, 3), horizontal
    norm = np.linalg.norm(fwd, axis=-1)
    weak = ~(norm >= 0.1 * np.linalg.norm(lr, axis=-1))  # also True for NaN
    if weak.any():
        neck = 0.5 * (kp[:, _RS] + kp[:, _LS])
        torso_fwd, tnorm = _horizontal(np.cross(lr, neck - kp[:, _HIPS]))
        use = weak & (tnorm > 1e-3 * np.maximum(np.linalg.norm(lr, axis=-1), 1e-12))
        fwd[use], norm[use] = torso_fwd[use], tnorm[use]
        weak &= ~use
    x = np.divide(fwd, norm[:, None], out=np.zeros_like(fwd), where=norm[:, None] > 0)
    finite = np.isfinite(kp).all(axis=(1, 2))  # (T,)
    if hip_line is not None:
        finite &= np.isfinite(hip_line).all(axis=(1, 2))
    fill = weak & finite
    if fill.any():  # carry the last good heading forward (+x before the first)
        good = finite & ~weak
        last = np.maximum.accumulate(np.where(good, np.arange(T), -1))  # (T,)
        x[fill] = np.where((last[fill] >= 0)[:, None], x[np.maximum(last[fill], 0)], [1.0, 0.0, 0.0])
    x[~finite] = np.nan
    z = np.broadcast_to(_Z, (T, 3))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)  # (T, 3, 3)


def _features_from(points: np.ndarray, frames: np.ndarray, allow_nan: bool) -> np.ndarray:
    """points (T, 7, 3) in KEYPOINTS order, heading frames (T, 3, 3) → (T, 15)."""
    neck = 0.5 * (points[:, _RS] + points[:, _LS])
    pairs = (("hip→neck", points[:, _HIPS], neck), ("R shoulder→elbow", points[:, _RS], points[:, _RE]),
             ("R elbow→hand", points[:, _RE], points[:, _RH]), ("L shoulder→elbow", points[:, _LS], points[:, _LE]),
             ("L elbow→hand", points[:, _LE], points[:, _LH]))
    vecs = np.stack([_unit(b - a, what, allow_nan) for what, a, b in pairs], axis=1)  # (T, 5, 3) world
    local = np.einsum("tij,tvi->tvj", frames, vecs).reshape(len(points), 15)  # (T, 15): frames^T @ v
    bad = ~(np.isfinite(points).all(axis=(1, 2)) & np.isfinite(frames).all(axis=(1, 2)) & np.isfinite(local).all(1))
    local[bad] = np.nan  # whole rows: NaN input or, with allow_nan, a zero-length bone
    return local


def pose_features(kp: np.ndarray, hip_line: np.ndarray | None = None, *, allow_nan: bool = False) -> np.ndarray:
    """15-D features (T, 15) of human keypoints (T, 7, 3) in KEYPOINTS order (z up).

    `hip_line` (T, 2, 3), the right and left hip joints, sets the facing direction when given (see the module
    docstring). NaN input raises FeatureError naming the frames; with `allow_nan=True` those rows are NaN.
    """
    kp = _check_points(kp, len(KEYPOINTS), "keypoints", allow_nan)
    return _features_from(kp, heading_frames(kp, hip_line, allow_nan=allow_nan), allow_nan)


def skeleton_hip_line(skeleton: Skeleton) -> np.ndarray | None:
    """(T, 2, 3) right and left hip joint positions when `meta["hip_keypoints"]` names both, else None."""
    hips = skeleton.meta.get("hip_keypoints") or {}
    if "r_hip" in hips and "l_hip" in hips and hips["r_hip"] in skeleton.names and hips["l_hip"] in skeleton.names:
        idx = [skeleton.names.index(hips["r_hip"]), skeleton.names.index(hips["l_hip"])]
        return skeleton.positions[:, idx]
    return None


def skeleton_features(skeleton: Skeleton, *, allow_nan: bool = False) -> np.ndarray:
    """pose_features of a Skeleton (T, 15), with its hip line when `meta["hip_keypoints"]` names both hips."""
    hip_line = skeleton_hip_line(skeleton)
    try:
        return pose_features(skeleton.keypoint_positions(), hip_line, allow_nan=allow_nan)
    except FeatureError as err:
        raise FeatureError(f"{skeleton.source or 'skeleton'}: {err}") from None


def robot_features(joi: np.ndarray, heading: str = "base", *, allow_nan: bool = False) -> np.ndarray:
    """15-D features (T, 15) of robot joints of interest (T, 6, 3), in JOI order r_shoulder, r_elbow, r_hand,
    l_shoulder, l_elbow, l_hand, in the robot base frame (root at the origin, z up).

    heading: "base" (x = the base's +x; pairs with human features computed with a hip line) or
    "shoulders" (facing from the shoulder line, as human features without a hip line).
    """
    if heading not in ROBOT_HEADINGS:
        raise FeatureError(f"unknown robot heading {heading!r}; choices: {list(ROBOT_HEADINGS)}")
    joi = _check_points(joi, 6, "robot joints of interest", allow_nan)
    T = joi.shape[0]
    points = np.concatenate([np.zeros((T, 1, 3)), joi], axis=1)  # (T, 7, 3), hips = root origin
    if heading == "base":
        frames = np.broadcast_to(np.eye(3), (T, 3, 3))
    else:
        frames = heading_frames(points, allow_nan=allow_nan)
    return _features_from(points, frames, allow_nan)


@dataclass
class FeatureStats:
    """Per-component z-scoring of features: z = (x − mean) / std, std floored at `min_std`."""

    mean: np.ndarray  # (15,)
    std: np.ndarray  # (15,), already floored
    min_std: float = 1e-3

    def __post_init__(self) -> None:
        self.mean = np.asarray(self.mean, dtype=float)
        self.std = np.asarray(self.std, dtype=float)
        if self.mean.ndim != 1 or self.std.shape != self.mean.shape:
            raise FeatureError(f"FeatureStats: mean {self.mean.shape} and std {self.std.shape} must be equal 1-D")
        if not (np.isfinite(self.mean).all() and np.isfinite(self.std).all()):
            raise FeatureError("FeatureStats: mean and std must be finite")
        if not self.min_std > 0:
            raise FeatureError(f"FeatureStats: min_std must be > 0, got {self.min_std}")
        self.std = np.maximum(self.std, self.min_std)

    @classmethod
    def fit(cls, X: np.ndarray, min_std: float = 1e-3) -> FeatureStats:
        """Statistics of features X (N, D), ignoring NaN rows."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            raise FeatureError(f"FeatureStats.fit: expected (N, D) features, got shape {X.shape}")
        X = X[np.isfinite(X).all(axis=1)]
        if len(X) == 0:
            raise FeatureError("FeatureStats.fit: no finite rows to fit")
        return cls(X.mean(axis=0), X.std(axis=0), min_std)

    def _check(self, X: np.ndarray, what: str) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.shape[-1:] != self.mean.shape:
            raise FeatureError(f"FeatureStats.{what}: last axis must be {self.mean.shape[0]}, got shape {X.shape}")
        return X

    def apply(self, X: np.ndarray) -> np.ndarray:
        """Z-score features (..., D)."""
        return (self._check(X, "apply") - self.mean) / self.std

    def invert(self, Z: np.ndarray) -> np.ndarray:
        """Undo apply: (..., D) z-scores → features."""
        return self._check(Z, "invert") * self.std + self.mean

    def to_dict(self) -> dict:
        """Plain lists and floats (YAML/JSON ready)."""
        return {"mean": self.mean.tolist(), "std": self.std.tolist(), "min_std": float(self.min_std)}

    @classmethod
    def from_dict(cls, d: dict) -> FeatureStats:
        missing = [k for k in ("mean", "std") if k not in d]
        if missing:
            raise FeatureError(f"FeatureStats.from_dict: missing keys {missing}; expected mean, std, min_std")
        return cls(np.asarray(d["mean"], dtype=float), np.asarray(d["std"], dtype=float),
                   float(d.get("min_std", 1e-3)))


def heading_axis(r_shoulder: list[float], l_shoulder: list[float],
                 hips: list[list[float]] | None = None) -> tuple[float, float] | None:
    """The heading frame's x axis (cx, cy, 0) of one frame in plain floats (`frame_features`, `TargetBuilder
    .frame_targets`): perpendicular to the hip line (right → left hip, `hips` as two 3-lists) or else the
    shoulder line, horizontal; its y axis is z × x = (−cy, cx, 0). None when that line is within ~6° of
    vertical or not finite (the batch `heading_frames` handles those frames)."""
    if hips is not None:
        (ax, ay, az), (bx, by, bz) = hips  # right hip, left hip
        fx, fy, fz = bx - ax, by - ay, bz - az
    else:
        fx, fy, fz = l_shoulder[0] - r_shoulder[0], l_shoulder[1] - r_shoulder[1], l_shoulder[2] - r_shoulder[2]
    norm = math.sqrt(fx * fx + fy * fy)  # |(lr × z)|, horizontal
    if not norm >= 0.1 * math.sqrt(fx * fx + fy * fy + fz * fz) or norm == 0.0:  # (also for NaN)
        return None
    return fy / norm, -fx / norm


def frame_features(kp: np.ndarray, hip_line: np.ndarray | None = None) -> np.ndarray | None:
    """Fast single-frame `pose_features` for streaming: (7, 3) keypoints (+ optional (2, 3) hips) → (15,).

    Returns None when the frame is not finite or its heading or a bone is degenerate, so the caller can
    fall back to `pose_features` (which handles those cases) or reject the frame.

    Plain float arithmetic on the 21 (+ 6) coordinates: on one frame a dozen small numpy calls cost more
    than the arithmetic itself (44 → 16 µs per frame, 270 → 90 µs when the CPU comes back from idle, as
    it does for every message of a live stream).
    """
    (hx, hy, hz), rs, re, rh, ls, le, lh = kp.tolist()
    coords = [hx, hy, hz, *rs, *re, *rh, *ls, *le, *lh]
    hips = None if hip_line is None else hip_line.tolist()
    if hips is not None:
        coords += (*hips[0], *hips[1])
    if not all(map(math.isfinite, coords)):
        return None
    heading = heading_axis(rs, ls, hips)
    if heading is None:
        return None
    cx, cy = heading
    bones = (((rs[0] + ls[0]) * 0.5 - hx, (rs[1] + ls[1]) * 0.5 - hy, (rs[2] + ls[2]) * 0.5 - hz),  # neck − hips
             (re[0] - rs[0], re[1] - rs[1], re[2] - rs[2]), (rh[0] - re[0], rh[1] - re[1], rh[2] - re[2]),
             (le[0] - ls[0], le[1] - ls[1], le[2] - ls[2]), (lh[0] - le[0], lh[1] - le[1], lh[2] - le[2]))
    out: list[float] = []
    for x, y, z in bones:
        length = math.sqrt(x * x + y * y + z * z)
        if not length >= 1e-9:
            return None
        x, y, z = x / length, y / length, z / length
        out += (x * cx + y * cy, y * cx - x * cy, z)  # in the heading frame
    return np.array(out)
