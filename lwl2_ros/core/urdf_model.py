"""A small reader of the URDF facts this project needs outside Pinocchio: the link tree and the
collision primitives. Pinocchio parses the same file independently for kinematics and coal."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import UrdfError


@dataclass(frozen=True)
class JointInfo:
    """A URDF joint: its type, parent link and child link."""

    name: str
    type: str
    parent: str
    child: str


@dataclass(frozen=True)
class CollisionPrimitive:
    """One <collision> element: shape kind, size parameters and its origin in the link frame.

    `params`: box → (x, y, z) full sizes; cylinder/capsule → (radius, length); sphere → (radius,).
    `origin`: (4, 4) homogeneous transform link ← geometry.
    """

    link: str
    index: int
    kind: str
    params: tuple[float, ...]
    origin: np.ndarray = field(repr=False)

    @property
    def name(self) -> str:
        return f"{self.link}_{self.index}"


@dataclass(frozen=True)
class UrdfModel:
    """The link tree and the collision primitives of a URDF file."""

    path: Path
    name: str
    root: str
    joints: dict[str, JointInfo]  # by child link
    collisions: list[CollisionPrimitive]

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


def _primitive(link: str, index: int, element: ET.Element, path: Path) -> CollisionPrimitive:
    geometry = element.find("geometry")
    shape = geometry[0] if geometry is not None and len(geometry) else None
    if shape is None:
        raise UrdfError(f"{path}: link {link!r} has a <collision> without geometry")
    origin = _origin(element.find("origin"))
    try:
        if shape.tag == "box":
            params = tuple(float(v) for v in shape.get("size", "").split())
            if len(params) != 3:
                raise ValueError("box size needs 3 numbers")
        elif shape.tag in ("cylinder", "capsule"):
            params = (float(shape.get("radius")), float(shape.get("length")))
        elif shape.tag == "sphere":
            params = (float(shape.get("radius")),)
        else:
            params = ()
    except (TypeError, ValueError) as err:
        raise UrdfError(f"{path}: link {link!r}: bad {shape.tag} geometry ({err})") from None
    return CollisionPrimitive(link, index, shape.tag, params, origin)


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
    link_names = [link.get("name") for link in robot.findall("link")]
    joints: dict[str, JointInfo] = {}
    for joint in robot.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise UrdfError(f"URDF {path}: joint {joint.get('name')!r} lacks <parent> or <child>")
        info = JointInfo(joint.get("name"), joint.get("type"), parent.get("link"), child.get("link"))
        for link in (info.parent, info.child):
            if link not in link_names:
                raise UrdfError(f"URDF {path}: joint {info.name!r} names unknown link {link!r}")
        joints[info.child] = info
    roots = [name for name in link_names if name not in joints]
    if len(roots) != 1:
        raise UrdfError(f"URDF {path}: expected one root link, found {roots}")
    collisions = []
    for link in robot.findall("link"):
        for index, element in enumerate(link.findall("collision")):
            collisions.append(_primitive(link.get("name"), index, element, path))
    return UrdfModel(path, robot.get("name", path.stem), roots[0], joints, collisions)
