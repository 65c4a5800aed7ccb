"""Skeleton plausibility: every shipped and dev clip passes the defaults; offsets, wrong scales, random points and
a camera frame are refused with a reason."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.features import skeleton_hip_line
from lwl2_ros.core.robot.plausibility import (
    DEFAULT_BOUNDS,
    DEFAULT_FRAME_IDS,
    PlausibilityBounds,
    frame_id_problem,
    implausible_frames,
    measure,
    why_implausible,
)
from lwl2_ros.io.deepmimic import deepmimic_clips
from lwl2_ros.io.mocap import load_clip

# the dev clips beside the checkout (as test/io/test_bvh.py finds them); LWL2_SHARED names another shared/ folder
SHARED = Path(os.environ.get("LWL2_SHARED", Path(__file__).resolve().parents[2].parent / "shared"))
SHARED_BVH = SHARED / "mocap" / "bvh"
BVH = sorted(SHARED_BVH.glob("*.bvh")) if SHARED_BVH.is_dir() else []


def _frames(source) -> tuple[np.ndarray, np.ndarray | None]:
    skel = load_clip(source)
    return skel.keypoint_positions(), skeleton_hip_line(skel)


@pytest.fixture(scope="module")
def walk() -> tuple[np.ndarray, np.ndarray]:
    kp, hips = _frames("walk")
    return kp[5], hips[5]


def test_the_fifteen_deepmimic_clips_pass_with_headroom():
    clips = deepmimic_clips()
    assert len(clips) == 15
    for path in clips:
        kp, hips = _frames(path)
        assert implausible_frames(kp, hips) == [], path.name
        seen = measure(kp, hips)
        for name, (lo, hi) in seen.items():  # every measured value well inside its default bounds
            bound = getattr(DEFAULT_BOUNDS, name)
            if isinstance(bound, tuple):
                assert bound[0] < 0.8 * lo and hi < 0.8 * bound[1], (path.name, name, seen[name])
            else:
                assert hi < 0.8 * bound, (path.name, name, seen[name])


@pytest.mark.skipif(not BVH, reason="../shared/mocap/bvh is not here")
@pytest.mark.parametrize("path", BVH, ids=[p.name for p in BVH])
def test_the_dev_bvh_clips_pass(path):
    kp, hips = _frames(path)
    assert implausible_frames(kp, hips) == []


def test_offsets_scales_and_random_points_are_refused_with_reasons(walk):
    kp, hips = walk
    assert why_implausible(kp, hips) is None
    far = np.array([1e6, 0.0, 0.0])
    assert "m from the frame origin" in why_implausible(kp + far, hips + far)
    assert "m from the frame origin" in why_implausible(kp * 1e6, hips * 1e6)  # ×1e6: a giant, far away
    centre = kp[0]  # scaled about the hips: the scale alone
    for factor in (3.0, 0.3, 0.01):
        assert "body scale" in why_implausible((kp - centre) * factor + centre, (hips - centre) * factor + centre)
    rng = np.random.default_rng(7)
    refused = [why_implausible(rng.uniform(-1.0, 1.0, (7, 3)), rng.uniform(-1.0, 1.0, (2, 3))) for _ in range(200)]
    assert all(refused), "random points must never look like a person"
    long_arm = kp.copy()
    long_arm[3] = kp[2] + 1.6 * (kp[3] - kp[2])  # the right forearm 1.6 times the left one
    assert "the forearms differ by a factor" in why_implausible(long_arm, hips)
    wide_hips = hips.copy()
    wide_hips[1] += [0.0, 1.0, 0.0]
    assert "hip width" in why_implausible(kp, wide_hips)
    assert why_implausible(np.full((7, 3), np.nan)) is not None  # NaN is never plausible


def test_frame_ids_and_bounds():
    assert frame_id_problem("world") is None and set(DEFAULT_FRAME_IDS) >= {"world", "map", "mocap", "odom"}
    assert "'camera_optical_frame' is not one of" in frame_id_problem("camera_optical_frame")
    assert frame_id_problem("") is not None
    assert frame_id_problem("lab", ("lab",)) is None
    with pytest.raises(ConfigError, match="upper_arm_m must be"):
        PlausibilityBounds(upper_arm_m=(0.5, 0.2))
    with pytest.raises(ConfigError, match="left_right_ratio"):
        PlausibilityBounds(left_right_ratio=0.5)
    tight = PlausibilityBounds(max_distance_m=0.5)
    kp, _ = _frames("walk")
    assert "from the frame origin" in why_implausible(kp[0], None, tight)
