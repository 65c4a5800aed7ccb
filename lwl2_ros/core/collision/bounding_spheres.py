"""Bounding spheres of the URDF collision objects, from this project's own URDF reader: the broad phase
of the python-fcl check and of the stream check. Two objects whose spheres are apart cannot touch."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from lwl2_ros.core.collision.motion_bounds import centre_motion_bounds
from lwl2_ros.core.errors import UrdfError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.urdf_model import CollisionPrimitive

if TYPE_CHECKING:
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker


def bounding_sphere(prim: CollisionPrimitive) -> tuple[np.ndarray, float]:
    """Centre (3,) in the link frame and radius [m] of a sphere that contains the primitive: about its origin
    for the primitive shapes (centred there), about the middle of its vertices' box for a mesh."""
    if prim.kind == "mesh":
        verts, _ = prim.mesh_geometry()  # (n, 3) geometry frame
        centre = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
        radius = float(np.sqrt(((verts - centre) ** 2).sum(axis=1).max()))
        return prim.origin[:3, :3] @ centre + prim.origin[:3, 3], radius
    return prim.origin[:3, 3].copy(), bounding_radius(prim)


def bounding_radius(prim: CollisionPrimitive) -> float:
    """Radius [m] of a sphere about the primitive's origin that contains it (shapes centred there; a mesh's
    radius is about its own origin)."""
    if prim.kind == "mesh":
        verts, _ = prim.mesh_geometry()
        return float(np.sqrt((verts**2).sum(axis=1).max()))
    if prim.kind == "box":
        return 0.5 * float(np.linalg.norm(prim.params))
    if prim.kind == "cylinder":
        return float(np.hypot(prim.params[0], 0.5 * prim.params[1]))
    if prim.kind == "capsule":
        return prim.params[0] + 0.5 * prim.params[1]
    if prim.kind == "sphere":
        return prim.params[0]
    raise UrdfError(f"link {prim.link!r}: no bounding sphere for {prim.kind!r} collision geometry (box, cylinder, "
                    "capsule, sphere and mesh are supported)")


class BoundingSpheres:
    """One sphere per collision object of `reference` (a CoalExactChecker: its object names, links and
    checked pairs), sized from the URDF reader's primitives.

    Args:
        kin: the robot's kinematics (FK).
        reference: the coal checker whose objects and pair filter are used.
    """

    def __init__(self, kin: RobotKinematics, reference: CoalExactChecker):
        self.kin = kin
        prims = {p.name: p for p in reference.urdf.collisions}
        missing = [n for n in reference.names if n not in prims]
        if missing:  # Pinocchio names URDF collision objects "<link>_<index>"; so does our reader
            raise UrdfError(f"collision objects {missing} of Pinocchio not found by the URDF reader")
        self.names = list(reference.names)
        self.primitives = [prims[n] for n in self.names]
        self.pairs = np.asarray(reference.pairs, dtype=int).reshape(-1, 2)  # (n_pairs, 2)
        self.frames = [kin.frame_id(link) for link in reference.links]  # (n_objects,) frame of each object
        spheres = [bounding_sphere(p) for p in self.primitives]
        radii = np.array([r for _, r in spheres])  # (n_objects,)
        self.touching = radii[self.pairs[:, 0]] + radii[self.pairs[:, 1]]  # (n_pairs,) centre distance of contact
        # the frames carrying objects, once each; every object's centre in its frame (homogeneous); and the
        # pair difference matrix (+1 first object, -1 second), so the centres' distances are a few array ops
        frame_ids, self._frame_of = np.unique(np.array(self.frames), return_inverse=True)  # (n_f,), (n_o,)
        self._frame_ids = [int(f) for f in frame_ids]
        self._centre_local = np.array([[*c, 1.0] for c, _ in spheres])  # (n_objects, 4) homogeneous, link frame
        self._pair_diff = np.zeros((len(self.pairs), len(self.names)))  # (n_pairs, n_objects)
        self._pair_diff[np.arange(len(self.pairs)), self.pairs[:, 0]] = 1.0
        self._pair_diff[np.arange(len(self.pairs)), self.pairs[:, 1]] -= 1.0

    def placements(self, q: np.ndarray) -> np.ndarray:
        """(n_objects, 4, 4) base ← frame of each object's link at q (FK included)."""
        self.kin.forward(q)
        oMf = self.kin.data.oMf
        return np.array([oMf[fid].homogeneous for fid in self._frame_ids])[self._frame_of]

    def gaps(self, q: np.ndarray, placements: np.ndarray | None = None) -> np.ndarray:
        """(n_pairs,) centre distance minus the touching distance [m]: > 0 = the two spheres are apart."""
        frames = self.placements(q) if placements is None else placements
        centres = np.einsum("oij,oj->oi", frames, self._centre_local)  # (n_objects, 4) in the base frame
        d = self._pair_diff @ centres  # (n_pairs, 4) centre to centre (last column 0)
        return np.sqrt(np.einsum("ij,ij->i", d, d)) - self.touching

    def motion_bounds(self) -> np.ndarray:
        """(n_pairs, n) how much a joint move can change each pair's centre distance (`motion_bounds`)."""
        return centre_motion_bounds(self.kin, self.frames, self._centre_local[:, :3], self.pairs)
