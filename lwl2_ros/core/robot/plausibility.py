"""Is a skeleton frame a plausible human? Bone lengths, overall scale, left/right symmetry, distance from the frame
origin and the frame it is expressed in.

A frame is refused (with the reason) when any of these is outside its bounds:
- upper arm (shoulder → elbow) and forearm (elbow → hand) of each side, shoulder width (shoulder → shoulder),
  hip → neck (neck = the shoulder midpoint) and, when the hip joints are given, hip width;
- body scale: the sum of the six bones above (2 upper arms, 2 forearms, shoulder width, hip → neck), which does
  not depend on the pose;
- left/right ratio of the upper arms and of the forearms (a tracked person's bones have one length);
- distance of every keypoint from the frame origin (a 1e6 m offset is no person in a capture volume);
- header frame_id not in the allowed list (a skeleton in `camera_optical_frame` has its z axis forward, not up).

The defaults (`DEFAULT_BOUNDS`, `DEFAULT_FRAME_IDS`) leave wide headroom around what the shipped and the dev clips
show (15 DeepMimic clips, 4 BVH clips: upper arm 0.240–0.296 m, forearm 0.185–0.259 m, shoulder width
0.197–0.367 m, hip → neck 0.300–0.481 m, hip width 0.129–0.170 m, body scale 1.50–1.92 m, left/right ratio
1.00–1.05, keypoints at most 3.27 m from the origin), wide enough for adults and children of most ages; a capture
volume larger than 20 m, or another frame, needs the bounds set (the retargeter's read-only parameters).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from lwl2_ros.core.errors import ConfigError

Range = tuple[float, float]

DEFAULT_FRAME_IDS: tuple[str, ...] = ("world", "map", "mocap", "odom")
"""Frames a skeleton may be expressed in (z up): what the player, the bags and `lwl2 bag from-mocap` write
(`world`) and the usual fixed frames of a capture system or a mobile base."""


@dataclass(frozen=True)
class PlausibilityBounds:
    """Bounds of a plausible human skeleton; lengths [m], each range inclusive."""

    upper_arm_m: Range = (0.15, 0.50)
    forearm_m: Range = (0.12, 0.45)
    shoulder_width_m: Range = (0.12, 0.60)
    hip_neck_m: Range = (0.20, 0.80)
    hip_width_m: Range = (0.05, 0.50)
    body_scale_m: Range = (0.80, 3.00)
    left_right_ratio: float = 1.5  # longer / shorter of the two upper arms, and of the two forearms
    max_distance_m: float = 20.0  # of every keypoint from the frame origin

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                lo, hi = (float(v) for v in value)
                if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
                    raise ConfigError(f"plausibility bound {f.name} must be [low, high] with 0 <= low < high, got "
                                      f"{list(value)}")
                object.__setattr__(self, f.name, (lo, hi))
        if not (math.isfinite(self.left_right_ratio) and self.left_right_ratio >= 1):
            raise ConfigError(f"plausibility bound left_right_ratio must be >= 1, got {self.left_right_ratio}")
        if not (math.isfinite(self.max_distance_m) and self.max_distance_m > 0):
            raise ConfigError(f"plausibility bound max_distance_m must be > 0, got {self.max_distance_m}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


DEFAULT_BOUNDS = PlausibilityBounds()


def _outside(value: float, rng: Range) -> bool:
    return not rng[0] <= value <= rng[1]  # (NaN is outside)


_ORIGIN = (0.0, 0.0, 0.0)


def why_implausible(kp: np.ndarray, hips: np.ndarray | None = None,
                    bounds: PlausibilityBounds = DEFAULT_BOUNDS) -> str | None:
    """Why one frame is not a plausible human (None: it is): (7, 3) keypoints in KEYPOINTS order, optional (2, 3)
    right and left hip joints. Plain floats (`math.dist`): one frame of a live stream costs a few microseconds."""
    points = kp.tolist() if isinstance(kp, np.ndarray) else [list(p) for p in kp]
    h, rs, re, rh, ls, le, lh = points
    b = bounds
    dist = math.dist
    far = max(dist(p, _ORIGIN) for p in points)
    if not far <= b.max_distance_m:
        return f"a keypoint is {far:.4g} m from the frame origin (at most {b.max_distance_m:g} m)"
    neck = ((rs[0] + ls[0]) * 0.5, (rs[1] + ls[1]) * 0.5, (rs[2] + ls[2]) * 0.5)
    r_upper, l_upper, r_fore, l_fore = dist(rs, re), dist(ls, le), dist(re, rh), dist(le, lh)
    shoulders, torso = dist(rs, ls), dist(h, neck)
    scale = r_upper + l_upper + r_fore + l_fore + shoulders + torso
    if _outside(scale, b.body_scale_m):
        return (f"body scale {scale:.4g} m (the six bones together) is outside [{b.body_scale_m[0]:g}, "
                f"{b.body_scale_m[1]:g}] m")
    for name, length, rng in (("right upper arm", r_upper, b.upper_arm_m), ("left upper arm", l_upper, b.upper_arm_m),
                              ("right forearm", r_fore, b.forearm_m), ("left forearm", l_fore, b.forearm_m),
                              ("shoulder width", shoulders, b.shoulder_width_m), ("hip to neck", torso, b.hip_neck_m)):
        if _outside(length, rng):
            return f"{name} {length:.4g} m is outside [{rng[0]:g}, {rng[1]:g}] m"
    for name, right, left in (("upper arms", r_upper, l_upper), ("forearms", r_fore, l_fore)):
        ratio = max(right, left) / min(right, left)
        if not ratio <= b.left_right_ratio:
            return f"the {name} differ by a factor {ratio:.3g} (at most {b.left_right_ratio:g})"
    if hips is not None:
        r_hip, l_hip = hips.tolist() if isinstance(hips, np.ndarray) else [list(p) for p in hips]
        width = dist(r_hip, l_hip)
        if _outside(width, b.hip_width_m):
            return f"hip width {width:.4g} m is outside [{b.hip_width_m[0]:g}, {b.hip_width_m[1]:g}] m"
        far = max(dist(r_hip, _ORIGIN), dist(l_hip, _ORIGIN))
        if not far <= b.max_distance_m:
            return f"a hip joint is {far:.4g} m from the frame origin (at most {b.max_distance_m:g} m)"
    return None


def frame_id_problem(frame_id: str, allowed: tuple[str, ...] | list[str] = DEFAULT_FRAME_IDS) -> str | None:
    """Why a skeleton's header frame_id is refused (None: it is one of `allowed`)."""
    if frame_id in allowed:
        return None
    return f"frame_id {frame_id!r} is not one of the allowed skeleton frames {list(allowed)}"


def implausible_frames(kp: np.ndarray, hips: np.ndarray | None = None,
                       bounds: PlausibilityBounds = DEFAULT_BOUNDS) -> list[tuple[int, str]]:
    """(frame index, reason) of every implausible frame of (T, 7, 3) keypoints (and (T, 2, 3) hips); frames with
    NaN keypoints are the caller's (they are skipped here)."""
    kp = np.asarray(kp, dtype=float)
    out = []
    for t in range(len(kp)):
        frame_hips = None if hips is None else hips[t]
        if not np.isfinite(kp[t]).all() or (frame_hips is not None and not np.isfinite(frame_hips).all()):
            continue
        why = why_implausible(kp[t], frame_hips, bounds)
        if why is not None:
            out.append((t, why))
    return out


def measure(kp: np.ndarray, hips: np.ndarray | None = None) -> dict[str, tuple[float, float]]:
    """(min, max) over the finite frames of (T, 7, 3) keypoints of each measured quantity (for choosing bounds)."""
    kp = np.asarray(kp, dtype=float)
    good = np.isfinite(kp).all(axis=(1, 2))
    kp = kp[good]
    h, rs, re, rh, ls, le, lh = (kp[:, i] for i in range(7))

    def d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.linalg.norm(a - b, axis=-1)

    ua, fa = np.stack([d(rs, re), d(ls, le)], 1), np.stack([d(re, rh), d(le, lh)], 1)  # (T, 2) each
    sw, hn = d(rs, ls), d(h, 0.5 * (rs + ls))
    values = {"upper_arm_m": ua, "forearm_m": fa, "shoulder_width_m": sw, "hip_neck_m": hn,
              "body_scale_m": ua.sum(1) + fa.sum(1) + sw + hn,
              "left_right_ratio": np.concatenate([ua.max(1) / ua.min(1), fa.max(1) / fa.min(1)]),
              "max_distance_m": np.linalg.norm(kp, axis=-1).max(1)}
    if hips is not None:
        hp = np.asarray(hips, dtype=float)[good]
        values["hip_width_m"] = d(hp[:, 0], hp[:, 1])
    return {k: (float(np.min(v)), float(np.max(v))) for k, v in values.items()}
