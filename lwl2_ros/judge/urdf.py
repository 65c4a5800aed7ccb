"""The judge's own reading of a URDF: the joint tree (types, origins, axes, limits) and the collision
geometry of every link (boxes, cylinders, spheres, capsules, meshes with their files and scales)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import JudgeError

MOVING = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Joint:
    """A URDF joint: parent → child link, its origin (4, 4) in the parent link frame, axis and limits."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray = field(repr=False)  # (4, 4)
    axis: np.ndarray = field(repr=False)  # (3,)
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf


@dataclass(frozen=True)
class Geometry:
    """One <collision> element of a link. `size`: box (x, y, z) full sizes, cylinder/capsule (radius,
    length), sphere (radius,), mesh (scale x, y, z); `origin` (4, 4) link ← geometry; `mesh` the file."""

    link: str
    index: int
    kind: str
    size: tuple[float, ...]
    origin: np.ndarray = field(repr=False)
    mesh: Path | None = None

    @property
    def name(self) -> str:
        return f"{self.link}#{self.index}"


@dataclass(frozen=True)
class Urdf:
    path: Path
    root: str
    links: tuple[str, ...]
    joints: dict[str, Joint]  # by child link
    geometry: tuple[Geometry, ...]

    def joint_named(self, name: str) -> Joint:
        for j in self.joints.values():
            if j.name == name:
                return j
        raise JudgeError(f"URDF {self.path} has no joint {name!r}")

    def chain(self, link: str) -> list[Joint]:
        """Joints from the root down to `link`, root first."""
        out = []
        while link in self.joints:
            out.append(self.joints[link])
            link = self.joints[link].parent
        return out[::-1]


def _floats(text: str | None, n: int, what: str, default: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in (text if text is not None else default).split())
    except ValueError:
        raise JudgeError(f"{what}: {text!r} is not {n} numbers") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise JudgeError(f"{what}: {text!r} is not {n} finite numbers")
    return values


def _origin(element: ET.Element | None, what: str) -> np.ndarray:
    out = np.eye(4)
    if element is None:
        return out
    x, y, z = _floats(element.get("xyz"), 3, f"{what} origin xyz", "0 0 0")
    r, p, w = _floats(element.get("rpy"), 3, f"{what} origin rpy", "0 0 0")
    cr, sr, cp, sp, cw, sw = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(w), math.sin(w)
    # URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z: R = Rz(w) Ry(p) Rx(r)
    out[:3, :3] = [[cw * cp, cw * sp * sr - sw * cr, cw * sp * cr + sw * sr],
                   [sw * cp, sw * sp * sr + cw * cr, sw * sp * cr - cw * sr],
                   [-sp, cp * sr, cp * cr]]
    out[:3, 3] = (x, y, z)
    return out


def resolve_mesh(filename: str, urdf_path: Path) -> Path:
    """A mesh file name of a URDF (relative to the URDF's folder, `package://<pkg>/...` or `file://...`) → an
    existing file."""
    base = urdf_path.resolve().parent
    if filename.startswith("file://"):
        candidates = [Path(filename[len("file://"):])]
    elif filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        candidates = []
        for folder in (base, *base.parents):  # the package folder above the URDF, or the URDF's own tree
            candidates += [folder / pkg / rest, folder / rest]
            if folder.name == pkg:
                candidates.append(folder / rest)
    else:
        candidates = [Path(filename) if Path(filename).is_absolute() else base / filename]
    for c in candidates:
        if c.is_file():
            return c
    raise JudgeError(f"URDF {urdf_path}: mesh {filename!r} not found (tried {[str(c) for c in candidates[:4]]})")


def _geometry(link: str, index: int, element: ET.Element, path: Path) -> Geometry | None:
    geom = element.find("geometry")
    shape = geom[0] if geom is not None and len(geom) else None
    what = f"URDF {path}: link {link!r} collision {index}"
    if shape is None:
        raise JudgeError(f"{what} has no geometry")
    origin = _origin(element.find("origin"), what)
    tag = shape.tag
    if tag == "box":
        size = _floats(shape.get("size"), 3, f"{what} box size", "")
    elif tag in ("cylinder", "capsule"):
        size = (_floats(shape.get("radius"), 1, f"{what} radius", "")[0],
                _floats(shape.get("length"), 1, f"{what} length", "")[0])
    elif tag == "sphere":
        size = _floats(shape.get("radius"), 1, f"{what} radius", "")
    elif tag == "mesh":
        name = shape.get("filename")
        if not name:
            raise JudgeError(f"{what}: mesh without a filename")
        size = _floats(shape.get("scale"), 3, f"{what} mesh scale", "1 1 1")
        return Geometry(link, index, tag, size, origin, resolve_mesh(name, path))
    else:
        raise JudgeError(f"{what}: unsupported geometry <{tag}> (box, cylinder, sphere, capsule, mesh)")
    if not all(v > 0 for v in size):
        raise JudgeError(f"{what}: {tag} sizes must be > 0, got {size}")
    return Geometry(link, index, tag, size, origin)


def read(path: str | Path) -> Urdf:
    """Parse a URDF file; JudgeError naming the problem."""
    path = Path(path)
    try:
        robot = ET.fromstring(path.read_bytes().rstrip(b"\x00"))
    except (OSError, ET.ParseError) as err:
        raise JudgeError(f"cannot read URDF {path}: {err}") from None
    links = tuple(link.get("name") for link in robot.findall("link"))
    joints: dict[str, Joint] = {}
    for j in robot.findall("joint"):
        name, kind = j.get("name"), j.get("type")
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None or parent.get("link") not in links or child.get("link") not in links:
            raise JudgeError(f"URDF {path}: joint {name!r} lacks a known parent or child link")
        axis = np.array(_floats((j.find("axis").get("xyz") if j.find("axis") is not None else None), 3,
                                f"joint {name} axis", "1 0 0"))
        if kind in MOVING and not np.linalg.norm(axis) > 0:
            raise JudgeError(f"URDF {path}: joint {name!r} has a zero axis")
        lim = j.find("limit")
        lower, upper, velocity = -math.inf, math.inf, math.inf
        if lim is not None:
            if kind in ("revolute", "prismatic"):
                lower = float(lim.get("lower", "0"))
                upper = float(lim.get("upper", "0"))
            velocity = float(lim.get("velocity", "inf"))
        joints[child.get("link")] = Joint(name, kind, parent.get("link"), child.get("link"),
                                          _origin(j.find("origin"), f"joint {name}"),
                                          axis / (np.linalg.norm(axis) or 1.0), lower, upper, velocity)
    roots = [n for n in links if n not in joints]
    if len(roots) != 1:
        raise JudgeError(f"URDF {path}: expected one root link, found {roots}")
    geometry = []
    for link in robot.findall("link"):
        for index, element in enumerate(link.findall("collision")):
            g = _geometry(link.get("name"), index, element, path)
            if g is not None:
                geometry.append(g)
    return Urdf(path, roots[0], links, joints, tuple(geometry))
