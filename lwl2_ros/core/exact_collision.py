"""Exact self-collision checks of the URDF collision geometry, through two independent libraries of
the FCL family: coal (inside Pinocchio) and python-fcl. Both use the same pair filter as the capsules,
computed on this geometry, so the final safety gate can ask for a second opinion."""

from __future__ import annotations

import coal
import fcl
import numpy as np
import pinocchio as pin

from .errors import UrdfError
from .kinematics import RobotKinematics
from .pair_filter import PairSelection, select_pairs
from .urdf_model import CollisionPrimitive, UrdfModel, read_urdf


class CoalExactChecker:
    """Collision verdicts on the URDF collision geometry with coal (Pinocchio's geometry model)."""

    def __init__(self, kin: RobotKinematics, urdf: UrdfModel | None = None):
        self.kin = kin
        self.urdf = urdf or read_urdf(kin.spec.urdf_path)
        try:
            gm = pin.buildGeomFromUrdf(kin.model, str(kin.spec.urdf_path), pin.GeometryType.COLLISION)
        except (ValueError, RuntimeError) as err:
            raise UrdfError(f"robot {kin.spec.name!r}: collision geometry of {kin.spec.urdf_path} "
                            f"failed to load: {err}") from None
        if gm.ngeoms == 0:
            raise UrdfError(f"robot {kin.spec.name!r}: {kin.spec.urdf_path} has no collision geometry")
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

    def colliding_pairs(self, q: np.ndarray) -> list[str]:
        """Names "geomA|geomB" of every intersecting checked pair."""
        pin.computeCollisions(self.kin.model, self.kin.data, self.geometry_model, self.geometry_data,
                              self.kin.to_pin(q), False)
        return [self.pair_names[k] for k, r in enumerate(self.geometry_data.collisionResults) if r.isCollision()]


def _bounding_radius(prim: CollisionPrimitive) -> float:
    """Radius [m] of a sphere about the primitive's origin that contains it (all shapes are centred there)."""
    if prim.kind == "box":
        return 0.5 * float(np.linalg.norm(prim.params))
    if prim.kind == "cylinder":
        return float(np.hypot(prim.params[0], 0.5 * prim.params[1]))
    if prim.kind == "capsule":
        return prim.params[0] + 0.5 * prim.params[1]
    return prim.params[0]


def _fcl_shape(prim: CollisionPrimitive):
    if prim.kind == "box":
        return fcl.Box(*prim.params)
    if prim.kind == "cylinder":
        return fcl.Cylinder(prim.params[0], prim.params[1])
    if prim.kind == "capsule":
        return fcl.Capsule(prim.params[0], prim.params[1])
    if prim.kind == "sphere":
        return fcl.Sphere(prim.params[0])
    raise UrdfError(f"link {prim.link!r}: the python-fcl check supports box, cylinder, capsule and sphere "
                    f"collision geometry, not {prim.kind!r}")


class FclExactChecker:
    """The same verdicts with python-fcl on geometry parsed by this project's own URDF reader.

    It checks exactly the pairs of `reference` (the coal checker's filter), matched by name, so the two
    answers are comparable; the geometry itself comes from an independent parse of the URDF.
    """

    def __init__(self, kin: RobotKinematics, reference: CoalExactChecker):
        self.kin = kin
        prims = {p.name: p for p in reference.urdf.collisions}
        objects, frames, origins = {}, {}, {}
        for name, link in zip(reference.names, reference.links):
            # Pinocchio names URDF collision objects "<link>_<index>"; so does our reader.
            if name not in prims:
                raise UrdfError(f"collision object {name!r} of Pinocchio not found by the URDF reader")
            prim = prims[name]
            objects[name] = fcl.CollisionObject(_fcl_shape(prim), fcl.Transform())
            frames[name] = kin.frame_id(link)
            origins[name] = prim.origin
        self.names = list(reference.names)
        self._objects = [objects[n] for n in self.names]
        self._frames = [frames[n] for n in self.names]
        self._origins = [origins[n] for n in self.names]
        self.pairs = reference.pairs.copy()
        self.pair_names = list(reference.pair_names)
        self._request = fcl.CollisionRequest()
        # broad phase: bounding spheres about each primitive's centre; pairs whose spheres are apart cannot touch
        radii = np.array([_bounding_radius(prims[n]) for n in self.names])  # (n_objects,)
        self._reach2 = (radii[self.pairs[:, 0]] + radii[self.pairs[:, 1]]) ** 2  # (n_pairs,) touching distance²
        # the frames carrying objects, once each; every object's centre in its frame (homogeneous); and the
        # pair difference matrix (+1 first object, -1 second), so the broad phase is a few array operations
        frame_ids, self._frame_of = np.unique(np.array(self._frames), return_inverse=True)  # (n_f,), (n_o,)
        self._frame_ids = [int(f) for f in frame_ids]
        self._centre_local = np.array([o[:, 3] for o in self._origins])  # (n_objects, 4)
        self._pair_diff = np.zeros((len(self.pairs), len(self.names)))  # (n_pairs, n_objects)
        self._pair_diff[np.arange(len(self.pairs)), self.pairs[:, 0]] = 1.0
        self._pair_diff[np.arange(len(self.pairs)), self.pairs[:, 1]] -= 1.0

    def _candidates(self, q: np.ndarray) -> np.ndarray:
        """(m,) indices of the pairs whose bounding spheres overlap at q; their objects get their transforms."""
        self.kin.forward(q)
        oMf = self.kin.data.oMf
        frames = np.array([oMf[fid].homogeneous for fid in self._frame_ids])[self._frame_of]  # (n_objects, 4, 4)
        centres = np.einsum("oij,oj->oi", frames, self._centre_local)  # (n_objects, 4) in the base frame
        d = self._pair_diff @ centres  # (n_pairs, 4) centre to centre (last column 0)
        near = np.flatnonzero(np.einsum("ij,ij->i", d, d) <= self._reach2)
        if near.size:
            for k in np.unique(self.pairs[near]):
                m = frames[k] @ self._origins[k]  # (4, 4) the object in the base frame
                self._objects[k].setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))
        return near

    def colliding_pairs(self, q: np.ndarray) -> list[str]:
        out = []
        for k in self._candidates(q):
            i, j = self.pairs[k]
            if fcl.collide(self._objects[i], self._objects[j], self._request, fcl.CollisionResult()) > 0:
                out.append(self.pair_names[k])
        return out

    def in_collision(self, q: np.ndarray) -> bool:
        for k in self._candidates(q):
            i, j = self.pairs[k]
            if fcl.collide(self._objects[i], self._objects[j], self._request, fcl.CollisionResult()) > 0:
                return True
        return False
