"""Do the capsules enclose the URDF collision geometry? If they do, a pose that is free by capsules is
free by the exact geometry too, so resolving capsule collisions also clears the exact check.

Every collision object is convex as checked (boxes, cylinders, spheres, capsules; meshes are checked as
their convex hulls), so it is enclosed when all its extreme points (corners, rims, poles; every vertex of a
mesh) lie in one capsule of its link: a capsule is convex, so it then holds the object's whole hull."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.collision.segment_distance import closest_points_batch
from lwl2_ros.core.robot.robot_spec import CapsuleSpec
from lwl2_ros.core.robot.urdf_model import CollisionPrimitive


@dataclass(frozen=True)
class EnclosureReport:
    """Per collision primitive: how far its worst sample point sticks out of the link capsule that holds it
    best [m] (≤ 0 when enclosed), or +inf when its link has no capsule."""

    excess: dict[str, float]

    @property
    def enclosed(self) -> bool:
        return all(v <= 1e-9 for v in self.excess.values())

    def offenders(self) -> list[str]:
        return [f"{k} sticks out by {v * 1e3:.1f} mm" if np.isfinite(v) else f"{k} has no capsule on its link"
                for k, v in self.excess.items() if v > 1e-9]


def sample_points(prim: CollisionPrimitive, n_ring: int = 24) -> np.ndarray:
    """(k, 3) points on the primitive's extremities in its link frame (corners, rims, poles; every vertex of
    a mesh)."""
    if prim.kind == "mesh":
        return prim.link_points()
    if prim.kind == "box":
        half = np.array(prim.params) / 2.0
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    elif prim.kind in ("cylinder", "capsule"):
        radius, length = prim.params
        ang = np.linspace(0, 2 * np.pi, n_ring, endpoint=False)
        ring = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros_like(ang)], axis=1)
        ends = [ring + [0, 0, -length / 2], ring + [0, 0, length / 2]]
        if prim.kind == "capsule":
            ends += [np.array([[0, 0, -length / 2 - radius], [0, 0, length / 2 + radius]])]
        local = np.concatenate(ends)
    elif prim.kind == "sphere":
        r = prim.params[0]
        local = np.concatenate([np.eye(3) * r, -np.eye(3) * r])
    else:
        raise ValueError(f"cannot sample collision geometry of kind {prim.kind!r}")
    return local @ prim.origin[:3, :3].T + prim.origin[:3, 3]


def point_excess(points: np.ndarray, cap: CapsuleSpec) -> np.ndarray:
    """(k,) how far each point (k, 3) (the capsule's link frame) lies outside the capsule [m] (≤ 0 inside)."""
    a, b = np.array(cap.a), np.array(cap.b)
    d, _, _ = closest_points_batch(points, points, np.broadcast_to(a, points.shape), np.broadcast_to(b, points.shape))
    return d - cap.radius


def check_enclosure(capsules: list[CapsuleSpec], primitives: list[CollisionPrimitive]) -> EnclosureReport:
    """Excess of every collision primitive over the one capsule of the same link that holds it best."""
    excess = {}
    for prim in primitives:
        own = [c for c in capsules if c.link == prim.link]
        if not own:
            excess[prim.name] = float("inf")
            continue
        pts = sample_points(prim)  # (k, 3)
        excess[prim.name] = float(min(point_excess(pts, cap).max() for cap in own))
    return EnclosureReport(excess)
