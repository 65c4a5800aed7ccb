"""Robot joint-of-interest targets from human keypoints (DESIGN §4), used by the IK retargeter, the
paired data and the tracking-error metric.

Per frame, in the human heading frame: target shoulders = the robot's nominal shoulder offsets from
its root, rotated by the human torso orientation (hip→neck and the shoulder line); target elbow =
target shoulder + robot upper-arm length × human upper-arm direction; target hand = target elbow +
robot forearm length × human forearm direction.
"""

from __future__ import annotations

import numpy as np

from .features import heading_frames, skeleton_hip_line
from .kinematics import RobotKinematics
from .skeleton import Skeleton, SkeletonError


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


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

    def skeleton_targets(self, skeleton: Skeleton) -> np.ndarray:
        """(T, 6, 3) targets of a whole skeleton, with its hip line when it has one."""
        return self.targets(skeleton.keypoint_positions(), skeleton_hip_line(skeleton))
