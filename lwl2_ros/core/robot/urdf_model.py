"""A small reader of the URDF facts this project needs outside Pinocchio: the link tree, the collision
primitives and the visual meshes. Pinocchio parses the same file independently for kinematics and coal."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from lwl2_ros.core.errors import UrdfError


@dataclass(frozen=True)
class JointInfo:
    """A URDF joint: its type, parent link and child link."""

    name: str
    type: str
    parent: str
    child: str


@dataclass(frozen=True)
class CollisionPrimitive:
    """One <collision> (or <visual>) element: shape kind, size parameters and its origin in the link frame.

    `params`: box → (x, y, z) full sizes; cylinder/capsule → (radius, length); sphere → (radius,);
    mesh → (sx, sy, sz) scale. `origin`: (4, 4) homogeneous transform link ← geometry. `mesh`: the mesh
    file (absolute; a relative URDF file name is taken relative to the URDF's folder).
    """

    link: str
    index: int
    kind: str
    params: tuple[float, ...]
    origin: np.ndarray = field(repr=False)
    mesh: Path | None = None

    @property
    def name(self) -> str:
        return f"{self.link}_{self.index}"

    def mesh_geometry(self) -> tuple[np.ndarray, np.ndarray]:
        """A mesh primitive's vertices (n, 3) in its geometry frame (scaled) [m] and faces (m, 3)."""
        if self.kind != "mesh" or self.mesh is None:
            raise UrdfError(f"link {self.link!r}: collision object {self.name} is a {self.kind}, not a mesh")
        verts, faces = _load_mesh(str(self.mesh))
        return verts * np.asarray(self.params, dtype=float), faces

    def link_points(self) -> np.ndarray:
        """A mesh primitive's vertices (n, 3) in the link frame [m]."""
        verts, _ = self.mesh_geometry()
        return verts @ self.origin[:3, :3].T + self.origin[:3, 3]


@lru_cache(maxsize=256)
def _load_mesh(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and faces (m, 3) of a mesh file (trimesh; cached, read-only arrays)."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh")
    except (OSError, ValueError) as err:
        raise UrdfError(f"mesh file {path} cannot be read: {err}") from None
    if not isinstance(mesh, trimesh.Trimesh):
        raise UrdfError(f"mesh file {path} holds no triangle mesh (trimesh read a {type(mesh).__name__})")
    verts, faces = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=int)
    if verts.ndim != 2 or len(verts) < 4 or not np.all(np.isfinite(verts)):
        raise UrdfError(f"mesh file {path} has no usable vertices ({verts.shape})")
    verts.flags.writeable = faces.flags.writeable = False
    return verts, faces


@dataclass(frozen=True)
class UrdfModel:
    """The link tree and the collision primitives of a URDF file."""

    path: Path
    name: str
    root: str
    joints: dict[str, JointInfo]  # by child link
    collisions: list[CollisionPrimitive]
    visuals: list[CollisionPrimitive] = field(default_factory=list)

    @property
    def links(self) -> list[str]:
        return [self.root, *self.joints]

    def path_to_root(self, link: str) -> list[JointInfo]:
        """Joints from `link` up to the root, nearest first."""
        chain = []
        while link in self.joints:
            joint = self.joints[link]
            chain.append(joint)
            link = joint.parent
        return chain

    def joints_between(self, link_a: str, link_b: str) -> list[JointInfo]:
        """The joints on the tree path between two links (fixed joints included)."""
        up_a, up_b = self.path_to_root(link_a), self.path_to_root(link_b)
        names_b = {j.name for j in up_b}
        common = [j for j in up_a if j.name in names_b]
        keep = {j.name for j in common}
        return [j for j in up_a if j.name not in keep] + [j for j in up_b if j.name not in keep]


def _origin(element: ET.Element | None) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    transform = np.eye(4)
    if element is not None:
        xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
        transform[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
        transform[:3, 3] = xyz
    return transform


def _number(shape: ET.Element, name: str) -> float:
    """The number in attribute `name` of a geometry element; ValueError when it is missing or not a number."""
    value = shape.get(name)
    if value is None:
        raise ValueError(f"no {name!r} attribute")
    return float(value)


def _primitive(link: str, index: int, element: ET.Element, path: Path) -> CollisionPrimitive:
    geometry = element.find("geometry")
    shape = geometry[0] if geometry is not None and len(geometry) else None
    if shape is None:
        raise UrdfError(f"{path}: link {link!r} has a <{element.tag}> without geometry")
    origin = _origin(element.find("origin"))
    mesh = None
    params: tuple[float, ...]
    try:
        if shape.tag == "box":
            params = tuple(float(v) for v in shape.get("size", "").split())
            if len(params) != 3:
                raise ValueError("box size needs 3 numbers")
        elif shape.tag in ("cylinder", "capsule"):
            params = (_number(shape, "radius"), _number(shape, "length"))
        elif shape.tag == "sphere":
            params = (_number(shape, "radius"),)
        elif shape.tag == "mesh":
            params = tuple(float(v) for v in shape.get("scale", "1 1 1").split())
            if len(params) != 3:
                raise ValueError("mesh scale needs 3 numbers")
            name = shape.get("filename") or ""
            if not name or name.startswith("package://"):
                raise ValueError(f"mesh filename {name!r}: give a path relative to the URDF (no package://)")
            mesh = (path.parent / name).resolve()
            if not mesh.is_file():
                raise ValueError(f"mesh file {mesh} not found")
        else:
            params = ()
    except (TypeError, ValueError) as err:
        raise UrdfError(f"{path}: link {link!r}: bad {shape.tag} geometry ({err})") from None
    return CollisionPrimitive(link, index, shape.tag, params, origin, mesh)


def read_urdf(path: str | Path) -> UrdfModel:
    """Parse a URDF's link tree and collision primitives; raise UrdfError naming the problem."""
    path = Path(path)
    try:
        text = path.read_bytes().rstrip(b"\x00")
        robot = ET.fromstring(text)
    except FileNotFoundError:
        raise UrdfError(f"URDF file not found: {path}") from None
    except ET.ParseError as err:
        raise UrdfError(f"URDF {path} does not parse as XML: {err}") from None
    if robot.tag != "robot":
        raise UrdfError(f"URDF {path}: root element is <{robot.tag}>, expected <robot>")
    link_names = [link.get("name", "") for link in robot.findall("link")]
    joints: dict[str, JointInfo] = {}
    for joint in robot.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise UrdfError(f"URDF {path}: joint {joint.get('name')!r} lacks <parent> or <child>")
        info = JointInfo(joint.get("name", ""), joint.get("type", ""), parent.get("link", ""), child.get("link", ""))
        for link in (info.parent, info.child):
            if link not in link_names:
                raise UrdfError(f"URDF {path}: joint {info.name!r} names unknown link {link!r}")
        joints[info.child] = info
    roots = [name for name in link_names if name not in joints]
    if len(roots) != 1:
        raise UrdfError(f"URDF {path}: expected one root link, found {roots}")
    collisions, visuals = [], []
    for link_element in robot.findall("link"):
        name = link_element.get("name", "")
        for index, element in enumerate(link_element.findall("collision")):
            collisions.append(_primitive(name, index, element, path))
        for index, element in enumerate(link_element.findall("visual")):
            try:
                visuals.append(_primitive(name, index, element, path))
            except UrdfError:  # visuals are for display; one this reader cannot use is left out
                continue
    return UrdfModel(path, robot.get("name", path.stem), roots[0], joints, collisions, visuals)
