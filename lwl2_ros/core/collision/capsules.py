"""Capsule self-collision checks (paper §III) on coal through Pinocchio: per-pair signed distance
(segment distance − (r1 + r2), negative when penetrating), colliding pairs and minimum clearance, for
one pose and for many."""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from lwl2_ros.core.collision.pair_filter import PairSelection, select_pairs
from lwl2_ros.core.collision.segment_distance import closest_points_batch
from lwl2_ros.core.errors import CapsuleFileError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.robot_spec import CapsuleSpec
from lwl2_ros.core.robot.urdf_model import UrdfModel, read_urdf


@dataclass(frozen=True)
class CapsuleReport:
    """Result of a capsule check of one pose."""

    collision_free: bool
    min_distance: float  # smallest signed distance over the checked pairs [m]
    closest_pair: str  # "a|b" of that pair
    colliding: list[str]  # "a|b" of every pair below the margin


def rotation_onto(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking +z onto `direction` ((3,) unit): the axis of a capsule segment."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    s, c = np.linalg.norm(axis), float(z @ direction)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return pin.exp3(axis / s * np.arctan2(s, c))


class CapsuleModel:
    """A robot's capsules, the checked pairs and a coal distance engine over them.

    Args:
        kin: the robot's kinematics.
        capsules: capsule list (default: the robot's capsule file).
        margin: clearance margin [m]; a pair closer than this counts as colliding (default from robot.yaml).
    """

    def __init__(self, kin: RobotKinematics, capsules: list[CapsuleSpec] | None = None,
                 margin: float | None = None, urdf: UrdfModel | None = None):
        self.kin = kin
        self.capsules = capsules if capsules is not None else kin.spec.capsules()
        self.margin = kin.spec.collision.clearance_margin_m if margin is None else float(margin)
        if not np.isfinite(self.margin) or self.margin < 0:
            raise CapsuleFileError(f"clearance margin must be a finite value >= 0 m, got {self.margin}")
        self.names = [c.name for c in self.capsules]
        self.frame_ids = []
        for cap in self.capsules:
            try:
                self.frame_ids.append(kin.frame_id(cap.link))
            except Exception as err:  # noqa: BLE001 - re-raised with the capsule named
                raise CapsuleFileError(f"capsule {cap.name!r}: {err}") from None
        self.local_a = np.array([c.a for c in self.capsules])  # (n_caps, 3)
        self.local_b = np.array([c.b for c in self.capsules])  # (n_caps, 3)
        self.radii = np.array([c.radius for c in self.capsules])  # (n_caps,)
        self.urdf = urdf or read_urdf(kin.spec.urdf_path)
        zero = kin.neutral()
        zero_segments = self.segments(zero)

        def zero_distance(i: int, j: int) -> float:
            d, _, _ = closest_points_batch(zero_segments[[i], 0], zero_segments[[i], 1],
                                           zero_segments[[j], 0], zero_segments[[j], 1])
            return float(d[0] - self.radii[i] - self.radii[j])

        self.selection: PairSelection = select_pairs(self.names, [c.link for c in self.capsules], self.urdf,
                                                     kin.joint_names, kin.spec.collision, zero_distance)
        self.pairs = np.array(self.selection.pairs, dtype=int).reshape(-1, 2)  # (n_pairs, 2)
        self.pair_names = [f"{self.names[i]}|{self.names[j]}" for i, j in self.pairs]
        self._build_coal()

    # ----------------------------------------------------------------- geometry
    def _build_coal(self) -> None:
        model = self.kin.model
        gm = pin.GeometryModel()
        for cap, fid, a, b, r in zip(self.capsules, self.frame_ids, self.local_a, self.local_b, self.radii):
            frame = model.frames[fid]
            seg = b - a
            half = float(np.linalg.norm(seg)) / 2.0
            rot = rotation_onto(seg / (2 * half)) if half > 1e-12 else np.eye(3)
            local = pin.SE3(rot, (a + b) / 2.0)
            # coal.Capsule takes the full segment length (halfLength = lz / 2)
            shape = coal.Capsule(float(r), 2.0 * half) if half > 1e-12 else coal.Sphere(float(r))
            gm.addGeometryObject(pin.GeometryObject(cap.name, frame.parentJoint, fid,
                                                    frame.placement * local, shape))
        for i, j in self.pairs:
            gm.addCollisionPair(pin.CollisionPair(int(i), int(j)))
        self.geometry_model = gm
        self.geometry_data = pin.GeometryData(gm)
        for req in self.geometry_data.distanceRequests:
            req.enable_signed_distance = True

    def segments(self, q: np.ndarray) -> np.ndarray:
        """(n_caps, 2, 3) capsule segment end points in the base frame."""
        self.kin.forward(q)
        oMf = self.kin.data.oMf
        out = np.empty((len(self.capsules), 2, 3))
        for k, fid in enumerate(self.frame_ids):
            m = oMf[fid]
            rot, pos = m.rotation, m.translation
            out[k, 0] = rot @ self.local_a[k] + pos
            out[k, 1] = rot @ self.local_b[k] + pos
        return out

    # ----------------------------------------------------------------- checks (coal)
    def min_distance(self, q: np.ndarray) -> tuple[float, int]:
        """Smallest signed distance over the checked pairs [m] and its pair index. FK included."""
        idx = pin.computeDistances(self.kin.model, self.kin.data, self.geometry_model, self.geometry_data,
                                   self.kin.to_pin(q))
        return self.geometry_data.distanceResults[idx].min_distance, idx

    def is_free(self, q: np.ndarray) -> bool:
        """True when every checked pair is at least `margin` apart."""
        return self.min_distance(q)[0] >= self.margin

    def distances(self, q: np.ndarray) -> np.ndarray:
        """(n_pairs,) signed distances [m] of the checked pairs."""
        pin.computeDistances(self.kin.model, self.kin.data, self.geometry_model, self.geometry_data,
                             self.kin.to_pin(q))
        return np.fromiter((r.min_distance for r in self.geometry_data.distanceResults), float,
                           count=len(self.pairs))

    def check(self, q: np.ndarray) -> CapsuleReport:
        """Verdict, minimum clearance, closest pair and colliding pairs of one pose."""
        d = self.distances(q)
        k = int(np.argmin(d))
        colliding = [self.pair_names[i] for i in np.flatnonzero(d < self.margin)]
        return CapsuleReport(not colliding, float(d[k]), self.pair_names[k], colliding)

    def min_distance_many(self, qs: np.ndarray) -> np.ndarray:
        """(n_poses,) minimum signed distance per pose."""
        out = np.empty(len(qs))
        model, data, gm, gd = self.kin.model, self.kin.data, self.geometry_model, self.geometry_data
        results = gd.distanceResults
        to_pin = self.kin.to_pin
        for k, q in enumerate(qs):
            out[k] = results[pin.computeDistances(model, data, gm, gd, to_pin(q))].min_distance
        return out

    def distances_many(self, qs: np.ndarray) -> np.ndarray:
        """(n_poses, n_pairs) signed distances."""
        return np.array([self.distances(q) for q in qs]).reshape(len(qs), len(self.pairs))

    # ----------------------------------------------------------------- reference (numpy)
    def reference_distances(self, q: np.ndarray) -> np.ndarray:
        """(n_pairs,) signed distances by the independent numpy segment reference."""
        seg = self.segments(q)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        d, _, _ = closest_points_batch(seg[i, 0], seg[i, 1], seg[j, 0], seg[j, 1])
        return d - self.radii[i] - self.radii[j]

    def witness(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distances (n_pairs,) and closest points on the two segments (n_pairs, 3) each."""
        seg = self.segments(q)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        d, s, t = closest_points_batch(seg[i, 0], seg[i, 1], seg[j, 0], seg[j, 1])
        c1 = seg[i, 0] + s[:, None] * (seg[i, 1] - seg[i, 0])
        c2 = seg[j, 0] + t[:, None] * (seg[j, 1] - seg[j, 0])
        return d - self.radii[i] - self.radii[j], c1, c2
