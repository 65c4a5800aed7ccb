"""One frame → one target: the chain the streaming retargeter and the retargeter node share."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.retarget.features import pose_features
from lwl2_ros.core.retarget.frame_retarget import FrameError, FrameRetargeter
from lwl2_ros.core.retarget.joi_refine import JoiRefiner
from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup
from lwl2_ros.core.retarget.streaming import StreamingRetargeter
from lwl2_ros.io.mocap import load_clip


@pytest.fixture(scope="module")
def setup(oracle_bank):
    kin, checker, bank = oracle_bank
    skel = load_clip("punch")
    kp = skel.keypoint_positions()[::3]
    hips = skel.positions[::3][:, [skel.names.index("r_hip"), skel.names.index("l_hip")]]
    return kin, checker, Lwl2Lookup(bank, checker), JoiRefiner(checker), kp, hips, 3 / skel.fps


def test_targets_are_the_streams_and_feasible(setup):
    """The chain gives the streaming retargeter's targets exactly, each feasible, refined ones within reach of
    the previous target."""
    kin, checker, lookup, refiner, kp, hips, dt = setup
    frames = FrameRetargeter(lookup, lambda f: f, refiner)
    stream = StreamingRetargeter(checker, lookup, lambda f: f, refiner=refiner)
    near = None
    for t in range(len(kp)):
        found = frames(kp[t], hips[t], near, dt if near is not None else None)
        frame = stream.on_frame(kp[t], hips[t], dt if t else None)
        np.testing.assert_array_equal(found.q, frame.target)
        assert (found.k, found.refined) == (frame.k, frame.refined)
        assert checker.is_feasible(found.q)
        if found.refined and near is not None:
            assert np.all(np.abs(found.q - near) <= kin.velocity_limit * dt + 1e-12)
        near = found.q


def test_without_refiner_it_is_the_lookup(setup):
    _, _, lookup, _, kp, hips, _ = setup
    found = FrameRetargeter(lookup, lambda f: f)(kp[0], hips[0])
    expected = lookup.query(pose_features(kp[:1], hips[:1])[0])
    np.testing.assert_array_equal(found.q, expected.q)
    assert not found.refined and found.k == expected.k


def test_bad_frames_raise_frame_errors(setup):
    _, _, lookup, refiner, kp, hips, _ = setup
    frames = FrameRetargeter(lookup, lambda f: f, refiner)
    nan = kp[0].copy()
    nan[4, 1] = np.nan
    bone = kp[0].copy()
    bone[2] = bone[1]  # a zero-length upper arm
    for bad, h, what in ((nan, hips[0], "NaN"), (kp[0][:5], hips[0], "wrong size"), (kp[0], hips[0][:1], "wrong size"),
                         (bone, hips[0], "zero-length bone")):
        with pytest.raises(FrameError, match=what):
            frames(bad, h)
    with pytest.raises(FrameError, match="non-finite"):
        FrameRetargeter(lookup, lambda f: f * np.nan)(kp[0], hips[0])
