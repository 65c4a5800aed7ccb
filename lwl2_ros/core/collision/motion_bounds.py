"""How much a joint move can change the distance between two bodies of the robot: bounds B (n_pairs, n)
such that moving the joints by Δq along the straight line changes each pair's distance by at most
(B @ |Δq|)[pair], whatever the pose. They let the line check certify a piece without sampling it and
the stream check certify a pose from the exact distances at an earlier one.

A point p carried by the chain moves, when revolute joint i turns, at |q̇_i| · |p − o_i| at most (o_i on
the joint axis); |p − o_i| is bounded by the distance from the body's own joint plus the joint offsets
down the chain (triangle inequality); a prismatic joint moves it at |q̇_i|. A joint above both bodies of
a pair moves them rigidly together and cannot change their distance; the distance rate is at most the
sum of the two bodies' point speeds over the joints above exactly one of them."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.robot.kinematics import RobotKinematics

if TYPE_CHECKING:
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker


def _joint_kind(name: str) -> str:
    """'revolute', 'prismatic' or '' (anything else) from a Pinocchio joint model's short name."""
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"):
        return "revolute"
    if name in ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"):
        return "prismatic"
    return ""


def chain_reach(kin: RobotKinematics, frame_ids: Sequence[int], reach0: np.ndarray) -> np.ndarray:
    """(m, n) per item and controlled joint: how fast [m per rad, or m per m] the joint can move any point
    of the item (for a revolute joint, a bound on the point's distance from the joint axis), 0 for joints
    not above it. Item k lies on frame `frame_ids[k]` within `reach0[k]` of the origin of that frame's
    parent joint. Revolute and prismatic joints (a prismatic joint moves its points at its own speed and
    lengthens the chain above it by its travel); ConfigError for other joint types."""
    model = kin.model
    out = np.zeros((len(frame_ids), kin.n))
    pin_to_ctrl = {int(p): c for c, p in enumerate(kin.pin_q_index)}  # Pinocchio idx_q → controlled index
    for k, fid in enumerate(frame_ids):
        reach = float(reach0[k])
        joint = model.frames[int(fid)].parentJoint
        while joint > 0:
            jm = model.joints[joint]
            kind = _joint_kind(jm.shortname())
            if not kind:
                raise ConfigError(f"robot {kin.spec.name!r}: joint {model.names[joint]!r} is a {jm.shortname()}: "
                                  "the distance bounds of the line and stream checks need revolute or prismatic "
                                  "joints")
            out[k, pin_to_ctrl[jm.idx_q]] = reach if kind == "revolute" else 1.0
            reach += float(np.linalg.norm(model.jointPlacements[joint].translation))
            if kind == "prismatic":  # its child frame slides along the axis by up to the travel
                reach += float(max(abs(model.lowerPositionLimit[jm.idx_q]), abs(model.upperPositionLimit[jm.idx_q])))
            joint = model.parents[joint]
    return out


def pair_bounds(per_item: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """(n_pairs, n) distance-change bounds of item pairs (n_pairs, 2) from `chain_reach` (m, n)."""
    above = per_item > 0.0  # (m, n)
    a, b = pairs[:, 0], pairs[:, 1]
    own = above[a] ^ above[b]  # joints above exactly one of the two
    return own * (per_item[a] + per_item[b])


def capsule_motion_bounds(checker: FeasibilityChecker) -> np.ndarray:
    """(n_pairs, n) bounds for the capsule pairs of a FeasibilityChecker: the witness points lie within
    the segment's farther end plus the radius from the capsule's joint."""
    kin, caps = checker.kin, checker.capsules
    reach0 = np.array([max(np.linalg.norm(kin.model.frames[fid].placement.act(caps.local_a[c])),
                           np.linalg.norm(kin.model.frames[fid].placement.act(caps.local_b[c]))) + caps.radii[c]
                       for c, fid in enumerate(caps.frame_ids)])
    return pair_bounds(chain_reach(kin, caps.frame_ids, reach0), caps.pairs)


def centre_motion_bounds(kin: RobotKinematics, frame_ids: Sequence[int], centres_local: np.ndarray,
                         pairs: np.ndarray) -> np.ndarray:
    """(n_pairs, n) bounds for the distance between two points, e.g. bounding-sphere centres: point k
    at `centres_local[k]` (3,) in frame `frame_ids[k]`."""
    reach0 = np.array([np.linalg.norm(kin.model.frames[int(fid)].placement.act(np.asarray(c, dtype=float)))
                       for fid, c in zip(frame_ids, centres_local)])
    return pair_bounds(chain_reach(kin, frame_ids, reach0), pairs)
