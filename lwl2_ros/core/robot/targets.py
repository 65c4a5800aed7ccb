"""Robot joint-of-interest targets from human keypoints (DESIGN §4), used by the IK retargeter, the
paired data and the tracking-error metric.

Per frame, in the human heading frame: target shoulders = the robot's nominal shoulder offsets from
its root, rotated by the human torso orientation (hip→neck and the shoulder line); target elbow =
target shoulder + robot upper-arm length × human upper-arm direction; target hand = target elbow +
robot forearm length × human forearm direction.
"""

from __future__ import annotations

import math

import numpy as np

from lwl2_ros.core.retarget.features import heading_axis, heading_frames, skeleton_hip_line
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.skeleton import Skeleton, SkeletonError


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _unit3(x: float, y: float, z: float) -> tuple[float, float, float] | None:
    """(x, y, z) normalised; None when shorter than 1e-12 (or not finite)."""
    n = math.sqrt(x * x + y * y + z * z)
    return (x / n, y / n, z / n) if n >= 1e-12 and math.isfinite(n) else None


def torso_frames(hips: np.ndarray, r_shoulder: np.ndarray, l_shoulder: np.ndarray) -> np.ndarray:
    """(T, 3, 3) torso orientations, columns x (forward), y (left), z (hips → shoulder midpoint)."""
    z = _unit((r_shoulder + l_shoulder) / 2.0 - hips)
    across = l_shoulder - r_shoulder
    y = _unit(across - np.sum(across * z, axis=-1, keepdims=True) * z)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)


class TargetBuilder:
    """Scales human keypoints to one robot's proportions (DESIGN §4)."""

    def __init__(self, kin: RobotKinematics):
        self.kin = kin
        zero = kin.joi_positions(kin.neutral())  # (6, 3): r_sh, r_el, r_hand, l_sh, l_el, l_hand
        root = np.zeros(3)
        self.robot_torso0 = torso_frames(root[None], zero[None, 0], zero[None, 3])[0]  # (3, 3)
        self.shoulders0 = zero[[0, 3]]  # (2, 3) from the root
        self.upper_arm = np.linalg.norm(zero[[1, 4]] - zero[[0, 3]], axis=1)  # (2,) right, left
        self.forearm = np.linalg.norm(zero[[2, 5]] - zero[[1, 4]], axis=1)  # (2,)
        # the nominal shoulders in the robot torso's own axes: shoulder = torso frame @ this (frame_targets)
        self._shoulders_in_torso = (self.shoulders0 @ self.robot_torso0).tolist()  # (2, 3)
        self._lengths = list(zip(self.upper_arm.tolist(), self.forearm.tolist()))  # (2, 2)

    def targets(self, keypoints: np.ndarray, hip_line: np.ndarray | None = None) -> np.ndarray:
        """(T, 6, 3) targets in the robot base frame from (T, 7, 3) keypoints in KEYPOINTS order.

        `hip_line` (T, 2, 3), the right and left hips, sets the heading (the robot's base is its pelvis),
        so torso twist against the hips drives the robot's waist/torso yaw; without it the shoulder
        line sets the heading.
        """
        kp = np.asarray(keypoints, dtype=float)
        if kp.ndim != 3 or kp.shape[1:] != (7, 3):
            raise SkeletonError(f"keypoints have shape {kp.shape}, expected (T, 7, 3)")
        bad = np.flatnonzero(~np.all(np.isfinite(kp), axis=(1, 2)))
        if bad.size:
            raise SkeletonError(f"keypoints have NaN or infinite values in frames {bad[:10].tolist()}"
                                + (" ..." if bad.size > 10 else ""))
        heading = heading_frames(kp, hip_line)  # (T, 3, 3) columns in world coordinates
        local = np.einsum("tji,tkj->tki", heading, kp - kp[:, :1])  # (T, 7, 3) in the heading frame
        hips, r_sh, r_el, r_ha, l_sh, l_el, l_ha = (local[:, i] for i in range(7))
        rot = torso_frames(hips, r_sh, l_sh) @ self.robot_torso0.T  # (T, 3, 3)
        out = np.empty((len(kp), 6, 3))
        for side, (sh, el, ha) in enumerate(((r_sh, r_el, r_ha), (l_sh, l_el, l_ha))):
            shoulder = rot @ self.shoulders0[side]  # (T, 3)
            elbow = shoulder + self.upper_arm[side] * _unit(el - sh)
            hand = elbow + self.forearm[side] * _unit(ha - el)
            out[:, 3 * side: 3 * side + 3] = np.stack([shoulder, elbow, hand], axis=1)
        return out

    def frame_targets(self, keypoints: np.ndarray, hip_line: np.ndarray | None = None) -> np.ndarray | None:
        """Fast single-frame `targets` for streaming: (7, 3) keypoints (+ optional (2, 3) hips) → (6, 3).

        Plain float arithmetic (as `frame_features`): on one frame the batch version's numpy calls cost
        tens of times more (16 µs against ~0.7 ms, README). Returns None when the frame is not finite or its
        heading, torso or a bone is degenerate; `targets` handles those cases (a degenerate heading) or gives
        NaN (a zero-length bone).
        """
        (hx, hy, hz), rs, re, rh, ls, le, lh = keypoints.tolist()
        heading = heading_axis(rs, ls, None if hip_line is None else hip_line.tolist())
        if heading is None:
            return None
        cx, cy = heading  # heading x axis; y axis = (-cy, cx, 0)
        local = [((x - hx) * cx + (y - hy) * cy, (y - hy) * cx - (x - hx) * cy, z - hz)  # in the heading frame
                 for x, y, z in (rs, re, rh, ls, le, lh)]
        (rsx, rsy, rsz), _, _, (lsx, lsy, lsz), _, _ = local
        z = _unit3((rsx + lsx) * 0.5, (rsy + lsy) * 0.5, (rsz + lsz) * 0.5)  # hips → shoulder midpoint
        if z is None:
            return None
        ax, ay, az = lsx - rsx, lsy - rsy, lsz - rsz
        along = ax * z[0] + ay * z[1] + az * z[2]
        y = _unit3(ax - along * z[0], ay - along * z[1], az - along * z[2])
        if y is None:
            return None
        x = (y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0])
        out: list[tuple[float, float, float]] = []
        for side in (0, 1):
            (s0, s1, s2), (upper, fore) = self._shoulders_in_torso[side], self._lengths[side]
            sh = (x[0] * s0 + y[0] * s1 + z[0] * s2, x[1] * s0 + y[1] * s1 + z[1] * s2,
                  x[2] * s0 + y[2] * s1 + z[2] * s2)
            p_sh, p_el, p_ha = local[3 * side: 3 * side + 3]
            arm = _unit3(p_el[0] - p_sh[0], p_el[1] - p_sh[1], p_el[2] - p_sh[2])
            fore_dir = _unit3(p_ha[0] - p_el[0], p_ha[1] - p_el[1], p_ha[2] - p_el[2])
            if arm is None or fore_dir is None:
                return None
            el = (sh[0] + upper * arm[0], sh[1] + upper * arm[1], sh[2] + upper * arm[2])
            out += (sh, el, (el[0] + fore * fore_dir[0], el[1] + fore * fore_dir[1], el[2] + fore * fore_dir[2]))
        return np.array(out)

    def skeleton_targets(self, skeleton: Skeleton) -> np.ndarray:
        """(T, 6, 3) targets of a whole skeleton, with its hip line when it has one."""
        return self.targets(skeleton.keypoint_positions(), skeleton_hip_line(skeleton))
