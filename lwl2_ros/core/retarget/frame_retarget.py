"""One skeleton frame → one LWL² target: the 15-D pose features, the mocap encoder, the look-up (largest
feasible k) and, with a refiner, its refinement towards the frame's joint-of-interest targets within reach of
the previous target (kept only when feasible).

The streaming retargeter (`streaming.py`) and the retargeter node both run this chain, so what the evaluation
scores is what the node publishes.

The Python code of this module is the reference the tests compare the native extension with (`native.py`);
production runs the native path, and `LWL2_NATIVE=0` selects this one explicitly (reported as `verdict_path`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from lwl2_ros.core import native as native_ext
from lwl2_ros.core.errors import ConfigError, Lwl2Error
from lwl2_ros.core.retarget.features import frame_features, pose_features
from lwl2_ros.core.retarget.joi_refine import JoiRefiner
from lwl2_ros.core.robot.targets import TargetBuilder

from .lwl2_lookup import LookupResult, Lwl2Lookup

if TYPE_CHECKING:
    from lwl2_ros.core import _native

Encoder = Callable[[np.ndarray], np.ndarray]  # (B, 15) raw features → (B, z) latent codes


class FrameError(Lwl2Error):
    """A skeleton frame that gives no target: NaN or missing joints, the wrong size, a zero-length bone, or
    an encoder that returned non-finite values."""


class FrameRetargeter:
    """features → encoder → `Lwl2Lookup.query`, refined by `refiner` when given. Without a look-up and an encoder
    (a stream that plans from given targets, e.g. the transition planner's) it retargets no frames."""

    def __init__(self, lookup: Lwl2Lookup | None, encode: Encoder | None, refiner: JoiRefiner | None = None):
        self.lookup, self.encode, self.refiner = lookup, encode, refiner
        # the frame's features and targets in one native call where the look-up runs natively (the same floats);
        # no look-up: no frames either
        self._frames: _native.Frames | None = None
        if lookup is not None and lookup.native:
            builder = refiner.targets if refiner is not None else TargetBuilder(lookup.checker.kin)
            self._frames = native_ext.native_frames(builder)

    def __call__(self, keypoints: np.ndarray, hip_line: np.ndarray | None = None, near: np.ndarray | None = None,
                 dt: float | None = None) -> LookupResult:
        """The target of one frame ((7, 3) keypoints, optional (2, 3) hips). `near` (n,), the previous target,
        and `dt`, the seconds since its frame, keep the refined target within reach of it (`JoiRefiner`);
        None for the first frame of a stream. Raises `FrameError` for a frame that gives no target, `ConfigError`
        without a look-up and an encoder."""
        if self.lookup is None or self.encode is None:
            raise ConfigError("this retargeter has no look-up and encoder: it plans from given targets only")
        kp = np.asarray(keypoints, dtype=float)
        if kp.shape != (7, 3) or not np.isfinite(kp).all() or (
                hip_line is not None and (np.shape(hip_line) != (2, 3) or not np.isfinite(hip_line).all())):
            raise FrameError("skeleton frame has NaN/missing joints or the wrong size")
        hips = None if hip_line is None else np.asarray(hip_line, dtype=float)
        goal = None  # (18,) the refinement's targets, when the native call made them
        if self._frames is not None:
            feats, goal = self._frames.prepare(kp, hips)
        else:
            feats = frame_features(kp, hips)  # (15,) fast path; degenerate headings go through pose_features
        if feats is None:
            feats = pose_features(kp[None], None if hips is None else hips[None], allow_nan=True)[0]
        if not np.isfinite(feats).all():
            raise FrameError("skeleton frame has a zero-length bone")
        z = np.asarray(self.encode(feats[None]), dtype=float).reshape(-1)  # (z,)
        if not np.isfinite(z).all():
            raise FrameError("encoder returned non-finite values")
        refine = None if self.refiner is None else self.refiner.for_frame(
            kp, hips, near, dt, None if goal is None else goal.reshape(6, 3))
        return self.lookup.query(z, refine)
