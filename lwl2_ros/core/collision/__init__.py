"""Self-collision geometry: capsules and the distance between them, the exact-geometry checkers (coal and
python-fcl), the pair filter, capsule-based resolution and motion bounds."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    "CapsuleModel", "CapsuleReport", "CoalExactChecker", "FclExactChecker", "FclCapsuleChecker", "BoundingSpheres",
    "PairSelection", "select_pairs", "ResolveResult", "capsule_signed_distance", "closest_points",
    "closest_points_batch", "EnclosureReport", "check_enclosure", "capsule_motion_bounds", "centre_motion_bounds",
]

if TYPE_CHECKING:
    from lwl2_ros.core.collision.bounding_spheres import BoundingSpheres
    from lwl2_ros.core.collision.capsules import CapsuleModel, CapsuleReport
    from lwl2_ros.core.collision.enclosure import EnclosureReport, check_enclosure
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker, FclExactChecker
    from lwl2_ros.core.collision.fcl_capsules import FclCapsuleChecker
    from lwl2_ros.core.collision.motion_bounds import capsule_motion_bounds, centre_motion_bounds
    from lwl2_ros.core.collision.pair_filter import PairSelection, select_pairs
    from lwl2_ros.core.collision.resolve import ResolveResult
    from lwl2_ros.core.collision.segment_distance import capsule_signed_distance, closest_points, closest_points_batch
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".capsules": ("CapsuleModel", "CapsuleReport"),
        ".exact_collision": ("CoalExactChecker", "FclExactChecker"),
        ".fcl_capsules": ("FclCapsuleChecker",),
        ".bounding_spheres": ("BoundingSpheres",),
        ".pair_filter": ("PairSelection", "select_pairs"),
        ".resolve": ("ResolveResult",),
        ".segment_distance": ("capsule_signed_distance", "closest_points", "closest_points_batch"),
        ".enclosure": ("EnclosureReport", "check_enclosure"),
        ".motion_bounds": ("capsule_motion_bounds", "centre_motion_bounds"),
    })
