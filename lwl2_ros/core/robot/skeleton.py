"""The one skeleton type every mocap source becomes: named 3-D joint positions over time.

Positions are in metres in a right-handed world frame with z up (x forward and y left where the
source defines a facing direction). Readers map their joint names to the keypoints below.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lwl2_ros.core.errors import Lwl2Error

KEYPOINTS = ("hips", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand")
"""The human keypoints LWL² uses, in this order."""


class SkeletonError(Lwl2Error):
    """A skeleton with missing keypoints, NaN frames or inconsistent shapes."""


@dataclass
class Skeleton:
    """Joint positions over time.

    Attributes:
        names: joint names, (J,).
        positions: (T, J, 3) positions [m], z up.
        fps: frames per second.
        keypoints: keypoint name (KEYPOINTS) → joint name in `names`.
        source: where the frames came from (file path, bag topic, ...).
        license: the license of the source data.
    """

    names: tuple[str, ...]
    positions: np.ndarray
    fps: float
    keypoints: dict[str, str]
    source: str = ""
    license: str = "unknown"
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.names = tuple(self.names)
        self.positions = np.asarray(self.positions, dtype=float)
        if self.positions.ndim != 3 or self.positions.shape[1:] != (len(self.names), 3):
            raise SkeletonError(f"{self.source or 'skeleton'}: positions have shape {self.positions.shape}, "
                                f"expected (T, {len(self.names)}, 3)")
        if not (self.fps > 0 and np.isfinite(self.fps)):
            raise SkeletonError(f"{self.source or 'skeleton'}: frame rate must be > 0, got {self.fps}")
        missing = [k for k in KEYPOINTS if k not in self.keypoints]
        if missing:
            raise SkeletonError(f"{self.source or 'skeleton'}: keypoints {missing} are not mapped; "
                                f"joints: {list(self.names)}")
        unknown = {k: v for k, v in self.keypoints.items() if v not in self.names}
        if unknown:
            raise SkeletonError(f"{self.source or 'skeleton'}: keypoints map to unknown joints {unknown}; "
                                f"joints: {list(self.names)}")

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    def keypoint_positions(self) -> np.ndarray:
        """(T, 7, 3) positions of KEYPOINTS in order."""
        idx = [self.names.index(self.keypoints[k]) for k in KEYPOINTS]
        return self.positions[:, idx]

    def nan_frames(self) -> np.ndarray:
        """Indices of frames with a NaN or infinite keypoint coordinate."""
        kp = self.keypoint_positions()
        return np.flatnonzero(~np.all(np.isfinite(kp), axis=(1, 2)))
