"""Evaluation metrics of DESIGN §4: tracking error of the joints of interest against their targets,
bone-direction error, and self-collision flags of a command stream."""

from __future__ import annotations

import numpy as np

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker

BONES = ((0, 1), (1, 2), (3, 4), (4, 5))  # r upper arm, r forearm, l upper arm, l forearm (JOI indices)


def tracking_error(joi: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(F,) mean distance [m] over the six joints of interest; joi, targets: (F, 6, 3)."""
    return np.linalg.norm(joi - targets, axis=2).mean(axis=1)


def bone_direction_error(joi: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(F,) mean angle [deg] between the robot's and the targets' upper-arm and forearm directions."""
    out = np.zeros(len(joi))
    for a, b in BONES:
        u = joi[:, b] - joi[:, a]
        v = targets[:, b] - targets[:, a]
        out += np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.sum(u * v, axis=1)))
    return out / len(BONES)


def collision_flags(commands: np.ndarray, caps: CapsuleModel, exact: CoalExactChecker) -> dict[str, np.ndarray]:
    """Per command (F,) bool flags: capsules (below the margin) and exact geometry (coal)."""
    return {"capsules": caps.min_distance_many(commands) < caps.margin,
            "exact": np.array([exact.in_collision(q) for q in commands], dtype=bool)}
