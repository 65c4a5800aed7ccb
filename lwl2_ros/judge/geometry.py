"""Collision objects of the URDF geometry, built twice: coal and python-fcl.

Primitives become the libraries' own shapes. A mesh (read with trimesh, scaled as the URDF says) becomes a
BVH of its triangles in both libraries and, for coal, also its convex hull: the hull contains the mesh, so
the distance between hulls is a lower bound on the distance between the meshes (GJK on a hull of a few
hundred vertices takes microseconds, the mesh-to-mesh distance milliseconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import coal
import fcl
import numpy as np

from .errors import JudgeError
from .urdf import Geometry


@cache
def _mesh_arrays(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as err:  # noqa: BLE001 - trimesh raises many kinds on a bad file
        raise JudgeError(f"cannot read mesh {path}: {err}") from None
    vertices = np.asarray(mesh.vertices, dtype=float)  # (V, 3)
    faces = np.asarray(mesh.faces, dtype=np.int64)  # (F, 3)
    if vertices.ndim != 2 or len(vertices) < 4 or len(faces) < 1 or not np.isfinite(vertices).all():
        raise JudgeError(f"mesh {path} has no usable triangles ({len(vertices)} vertices, {len(faces)} faces)")
    return vertices, faces


def _coal_bvh(vertices: np.ndarray, faces: np.ndarray) -> coal.BVHModelOBBRSS:
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(np.ascontiguousarray(vertices, dtype=float))
    bvh.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    bvh.endModel()
    return bvh


def _fcl_bvh(vertices: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    bvh = fcl.BVHModel()
    bvh.beginModel(len(vertices), len(faces))
    bvh.addSubModel(np.ascontiguousarray(vertices, dtype=float), np.ascontiguousarray(faces, dtype=np.int32))
    bvh.endModel()
    return bvh


@dataclass
class Shape:
    """One collision element: where it sits on its link and its objects in both libraries.

    `radius`: the largest distance of any of its points from the link frame's origin [m] (for the reach
    bounds). `bound`: the coal geometry whose distances bound this shape's from below (the shape itself for
    primitives, the convex hull for meshes). `exact`: the coal geometry itself.
    """

    geometry: Geometry
    local: np.ndarray = field(repr=False)  # (4, 4) link ← shape
    radius: float
    exact: object = field(repr=False)
    bound: object = field(repr=False)
    fcl_geometry: object = field(repr=False)
    is_mesh: bool = False
    vertices: np.ndarray | None = field(default=None, repr=False)  # (V, 3) in the link frame (meshes)

    @property
    def name(self) -> str:
        return self.geometry.name


def build_shape(g: Geometry) -> Shape:
    """The coal and python-fcl objects of one URDF collision element."""
    origin = g.origin
    offset = float(np.linalg.norm(origin[:3, 3]))
    if g.kind == "box":
        x, y, z = g.size
        c, f = coal.Box(x, y, z), fcl.Box(x, y, z)
        return Shape(g, origin, offset + 0.5 * math.sqrt(x * x + y * y + z * z), c, c, f)
    if g.kind == "cylinder":
        r, length = g.size
        c, f = coal.Cylinder(r, length), fcl.Cylinder(r, length)
        return Shape(g, origin, offset + math.hypot(r, 0.5 * length), c, c, f)
    if g.kind == "capsule":
        r, length = g.size
        c, f = coal.Capsule(r, length), fcl.Capsule(r, length)
        return Shape(g, origin, offset + r + 0.5 * length, c, c, f)
    if g.kind == "sphere":
        (r,) = g.size
        c, f = coal.Sphere(r), fcl.Sphere(r)
        return Shape(g, origin, offset + r, c, c, f)
    if g.kind == "mesh":
        vertices, faces = _mesh_arrays(g.mesh)
        vertices = vertices * np.asarray(g.size)  # (V, 3) in the geometry frame
        exact, fcl_geometry = _coal_bvh(vertices, faces), _fcl_bvh(vertices, faces)
        hull = _coal_bvh(vertices, faces)
        hull.buildConvexRepresentation(False)
        in_link = vertices @ origin[:3, :3].T + origin[:3, 3]  # (V, 3)
        return Shape(g, origin, float(np.linalg.norm(in_link, axis=1).max()), exact, hull.convex, fcl_geometry,
                     is_mesh=True, vertices=in_link)
    raise JudgeError(f"unsupported geometry kind {g.kind!r} of {g.name}")
