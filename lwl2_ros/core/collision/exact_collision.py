"""Exact self-collision checks of the URDF collision geometry, through two independent libraries of
the FCL family: coal (inside Pinocchio) and python-fcl. Both use the same pair filter as the capsules,
computed on this geometry, so the final safety gate can ask for a second opinion.

Mesh collision elements are checked as their convex hulls by both (coal `Convex`, python-fcl `Convex`), as
PyBullet does: a conservative superset of the mesh, and GJK on convex shapes also sees one body inside
another, which a triangle-soup test would not. Theo's collision meshes are convex hulls already."""

from __future__ import annotations

import coal
import fcl
import numpy as np
import pinocchio as pin

from lwl2_ros.core.collision.bounding_spheres import BoundingSpheres
from lwl2_ros.core.collision.pair_filter import PairSelection, select_pairs
from lwl2_ros.core.errors import UrdfError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.urdf_model import CollisionPrimitive, UrdfModel, read_urdf


class CoalExactChecker:
    """Collision verdicts on the URDF collision geometry with coal (Pinocchio's geometry model)."""

    def __init__(self, kin: RobotKinematics, urdf: UrdfModel | None = None):
        self.kin = kin
        self.urdf = urdf or read_urdf(kin.spec.urdf_path)
        try:  # relative mesh file names resolve against the URDF's folder
            gm = pin.buildGeomFromUrdf(kin.model, str(kin.spec.urdf_path), pin.GeometryType.COLLISION,
                                       package_dirs=[str(kin.spec.urdf_path.parent)])
        except (ValueError, RuntimeError) as err:
            raise UrdfError(f"robot {kin.spec.name!r}: collision geometry of {kin.spec.urdf_path} "
                            f"failed to load: {err}") from None
        if gm.ngeoms == 0:
            raise UrdfError(f"robot {kin.spec.name!r}: {kin.spec.urdf_path} has no collision geometry")
        for obj in gm.geometryObjects:
            if isinstance(obj.geometry, coal.BVHModelBase):  # a mesh: checked as its convex hull
                obj.geometry.buildConvexHull(True, "Qt")
                obj.geometry = obj.geometry.convex
        names = [g.name for g in gm.geometryObjects]
        links = [kin.model.frames[g.parentFrame].name for g in gm.geometryObjects]
        data = pin.GeometryData(gm)
        pin.updateGeometryPlacements(kin.model, kin.data, gm, data, kin.to_pin(kin.neutral()))

        def zero_distance(i: int, j: int) -> float:
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            return coal.distance(gm.geometryObjects[i].geometry, data.oMg[i],
                                 gm.geometryObjects[j].geometry, data.oMg[j], req, res)

        self.names, self.links = names, links
        self.selection: PairSelection = select_pairs(names, links, self.urdf, kin.joint_names,
                                                     kin.spec.collision, zero_distance)
        self.pairs = np.array(self.selection.pairs, dtype=int).reshape(-1, 2)  # (n_pairs, 2)
        self.pair_names = [f"{names[i]}|{names[j]}" for i, j in self.pairs]
        for i, j in self.pairs:
            gm.addCollisionPair(pin.CollisionPair(int(i), int(j)))
        self.geometry_model = gm
        self.geometry_data = pin.GeometryData(gm)
        # the verdict through coal's dynamic AABB tree (Pinocchio's broad phase, same pair filter): pairs whose
        # boxes are apart are skipped (half the time of all pairs on Theo); colliding_pairs visits every pair
        self._broad = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(kin.model, gm, self.geometry_data)
        self.link_pairs: set[frozenset[str]] = {frozenset((links[i], links[j])) for i, j in self.pairs}

    def in_collision(self, q: np.ndarray) -> bool:
        """True if any checked pair intersects (stops at the first). FK included."""
        return pin.computeCollisions(self.kin.model, self.kin.data, self._broad, self.kin.to_pin(q), True)

    def pairs_in_collision(self, q: np.ndarray, pairs: np.ndarray) -> bool:
        """True if any of the checked pairs with these indices (m,) intersects at q. FK included."""
        pin.updateGeometryPlacements(self.kin.model, self.kin.data, self.geometry_model, self.geometry_data,
                                     self.kin.to_pin(q))
        return any(pin.computeCollision(self.geometry_model, self.geometry_data, int(k)) for k in pairs)

    def colliding_pairs(self, q: np.ndarray) -> list[str]:
        """Names "geomA|geomB" of every intersecting checked pair."""
        pin.computeCollisions(self.kin.model, self.kin.data, self.geometry_model, self.geometry_data,
                              self.kin.to_pin(q), False)
        return [self.pair_names[k] for k, r in enumerate(self.geometry_data.collisionResults) if r.isCollision()]


def _fcl_convex(prim: CollisionPrimitive) -> fcl.Convex:
    """python-fcl Convex of a mesh primitive's convex hull (geometry frame, scaled)."""
    from scipy.spatial import ConvexHull

    verts, _ = prim.mesh_geometry()
    hull = ConvexHull(verts)
    used = np.unique(hull.simplices)
    index = np.full(len(verts), -1)
    index[used] = np.arange(len(used))
    tris = index[hull.simplices]  # (m, 3) into the hull's own vertices
    faces = np.column_stack([np.full(len(tris), 3), tris]).reshape(-1)
    return fcl.Convex(np.ascontiguousarray(verts[used]), len(tris), faces.astype(np.int64))


def _fcl_shape(prim: CollisionPrimitive) -> fcl.CollisionGeometry:
    if prim.kind == "mesh":
        return _fcl_convex(prim)
    if prim.kind == "box":
        return fcl.Box(*prim.params)
    if prim.kind == "cylinder":
        return fcl.Cylinder(prim.params[0], prim.params[1])
    if prim.kind == "capsule":
        return fcl.Capsule(prim.params[0], prim.params[1])
    if prim.kind == "sphere":
        return fcl.Sphere(prim.params[0])
    raise UrdfError(f"link {prim.link!r}: the python-fcl check supports box, cylinder, capsule, sphere and mesh "
                    f"collision geometry, not {prim.kind!r}")


class FclExactChecker:
    """The same verdicts with python-fcl on geometry parsed by this project's own URDF reader.

    It checks exactly the pairs of `reference` (the coal checker's filter), matched by name, so the two
    answers are comparable; the geometry itself comes from an independent parse of the URDF.
    """

    def __init__(self, kin: RobotKinematics, reference: CoalExactChecker):
        self.kin = kin
        self.spheres = BoundingSpheres(kin, reference)  # the broad phase; raises for unknown objects
        self.names = self.spheres.names
        self._objects = [fcl.CollisionObject(_fcl_shape(p), fcl.Transform()) for p in self.spheres.primitives]
        self._origins = [p.origin for p in self.spheres.primitives]
        self.pairs = reference.pairs.copy()
        self.pair_names = list(reference.pair_names)
        self._request = fcl.CollisionRequest()

    def _place(self, placements: np.ndarray, pairs: np.ndarray) -> None:
        """Give the objects of these pairs (m,) their transforms from `BoundingSpheres.placements`."""
        for k in np.unique(self.pairs[pairs]):
            m = placements[k] @ self._origins[k]  # (4, 4) the object in the base frame
            self._objects[k].setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))

    def _colliding(self, pairs: np.ndarray, first: bool) -> list[int]:
        out = []
        for k in pairs:
            i, j = self.pairs[k]
            if fcl.collide(self._objects[i], self._objects[j], self._request, fcl.CollisionResult()) > 0:
                out.append(int(k))
                if first:
                    break
        return out

    def _candidates(self, q: np.ndarray) -> np.ndarray:
        """(m,) indices of the pairs whose bounding spheres overlap at q; their objects get their transforms."""
        frames = self.spheres.placements(q)  # (n_objects, 4, 4)
        near = np.flatnonzero(self.spheres.gaps(q, frames) <= 0.0)
        self._place(frames, near)
        return near

    def colliding_pairs(self, q: np.ndarray) -> list[str]:
        return [self.pair_names[k] for k in self._colliding(self._candidates(q), first=False)]

    def in_collision(self, q: np.ndarray) -> bool:
        return bool(self._colliding(self._candidates(q), first=True))

    def pairs_in_collision(self, placements: np.ndarray, pairs: np.ndarray) -> bool:
        """True if any of the checked pairs with these indices (m,) intersects, the links placed by
        `self.spheres.placements(q)`."""
        self._place(placements, pairs)
        return bool(self._colliding(pairs, first=True))
