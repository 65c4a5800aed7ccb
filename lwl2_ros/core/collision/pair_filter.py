"""Which pairs of collision bodies are checked. One rule set for capsules and for the exact URDF
geometry: skip pairs at most N joints apart, pairs with no controlled joint between them (rigid),
pairs already overlapping at the zero pose, and an explicit allow list."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from lwl2_ros.core.robot.robot_spec import CollisionFilterSpec
from lwl2_ros.core.robot.urdf_model import UrdfModel


@dataclass(frozen=True)
class PairSelection:
    """Checked pairs (i, j) with i < j, and the excluded ones with a reason each."""

    pairs: list[tuple[int, int]]
    excluded: list[tuple[str, str, str]]


def select_pairs(names: Sequence[str], links: Sequence[str], urdf: UrdfModel, controlled: Sequence[str],
                 rule: CollisionFilterSpec, zero_pose_distance: Callable[[int, int], float] | None
                 ) -> PairSelection:
    """Apply the filter to all pairs of bodies (`names[i]` attached to `links[i]`).

    `zero_pose_distance(i, j)` gives the signed distance at the zero pose (negative = overlap).
    Allow-list entries may name bodies or links.
    """
    allowed = {frozenset(p) for p in rule.allowed_pairs}
    controlled_set = set(controlled)
    pairs, excluded = [], []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            between = urdf.joints_between(links[i], links[j])
            reason = None
            if links[i] == links[j]:
                reason = "same link"
            elif frozenset((names[i], names[j])) in allowed or frozenset((links[i], links[j])) in allowed:
                reason = "allow list"
            elif len(between) <= rule.max_joints_apart:
                reason = f"{len(between)} joint(s) apart"
            elif not any(jt.name in controlled_set for jt in between):
                reason = "rigid (no controlled joint between)"
            elif rule.exclude_zero_pose_overlap and zero_pose_distance is not None:
                d = zero_pose_distance(i, j)
                if d < 0.0:
                    reason = f"overlap at q=0 ({d:.3f} m)"
            if reason is None:
                pairs.append((i, j))
            else:
                excluded.append((names[i], names[j], reason))
    return PairSelection(pairs, excluded)
