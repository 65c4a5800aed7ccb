#!/usr/bin/env python3
"""Fit Theo's capsules to ROBOTIS' own THORMANG3 meshes, so that the safety model encloses the real robot.

Reads ROBOTIS' description (`../shared/robots/thormang3_description`: xacro + STL meshes in mm), flattens
the xacro with the `xacro` package, takes every visual mesh of a link Theo models into that link's frame
(mesh origin, scale 0.001) and fits capsules to it:

- a link's mesh is cut into parts by planes (1 part, or 2 to 4 slabs of equal width along the link
  frame's x, y or z; the faces go by their centroid), one capsule per part, then refined Lloyd-style (each
  face goes to the capsule it fits best, the capsules are refitted) while the union volume shrinks; the
  cut kept is the one with the smallest union volume + EXTRA_CAPSULE_COST (600 cm³) per capsule beyond
  one (a capsule more costs checked pairs; it must save that much volume);
- a part's capsule is the smallest-volume capsule holding every vertex of the part's faces (SLSQP from
  several starts, over the part's convex-hull vertices: the farthest point of a convex set from a
  segment is one of its vertices); end points are rounded to 0.1 mm and the radius rounded up to 0.1 mm
  after the rounding, so nothing is left outside;
- every face lies in the part of one capsule, so each face (the convex hull of its 3 vertices) is inside
  that capsule: the whole mesh surface, not only its vertices, is enclosed; the check at the end
  recomputes it from the written files and stops with an error if any vertex is outside.

The capsules sit on the link that carries the vertices, so they stay valid whichever joints a joint
selection locks; the rigid bodies (links joined by fixed joints or joints Theo keeps locked) are reported.

Writes into `models/theo/`: `meshes/` (the used ROBOTIS meshes byte for byte, their LICENSE and
PROVENANCE.md, `collision/<link>_<k>.stl` = the convex hull of each capsule's part, in metres),
`capsules.yaml` (with `source:`), and the URDF's geometry: visual = ROBOTIS' meshes, collision = the part
hulls (conservative supersets of the real surface, each inside its capsule; coal, python-fcl and PyBullet
all check them as convex shapes). `tools/author_robot_models.py` runs this after writing Theo's folder.

Usage:  python tools/fit_capsules.py [--description DIR] [--robot-dir models/theo] [--collision hulls|mesh]
`--collision mesh` points the collision elements at ROBOTIS' meshes instead (for measuring the check's cost;
the committed folder uses hulls).
"""
from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import struct
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
import yaml
from scipy.optimize import minimize
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

REPO = "ROBOTIS-GIT/ROBOTIS-THORMANG-Common"
COMMIT = "c1159a16dfdca00db1c9b00fed78c2e116e338a9"
GRID = 1e-4  # end points rounded to, radius rounded up to [m]
EXTRA_CAPSULE_COST = 6e-4  # [m³] a capsule more on a link must cut the link's union volume by this much
MAX_SLABS = 4
UNION_SAMPLES = 40_000  # Monte Carlo points for a union volume (fixed seed: the fit is deterministic)
LLOYD_ROUNDS = 8
STL_HEADER = b"lwl2_ros fit_capsules: convex hull of one capsule's mesh part, metres".ljust(80, b" ")


# ------------------------------------------------------------------------------------------ geometry
def seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) distances of points p (n, 3) from the segment a-b."""
    ab = b - a
    l2 = float(ab @ ab)
    t = np.zeros(len(p)) if l2 < 1e-18 else np.clip((p - a) @ ab / l2, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def capsule_volume(a: np.ndarray, b: np.ndarray, r: float) -> float:
    return float(np.pi * r * r * np.linalg.norm(b - a) + 4.0 / 3.0 * np.pi * r**3)


def hull_points(p: np.ndarray) -> np.ndarray:
    """The convex-hull vertices of p (n, 3) (all of p when it is flat or tiny)."""
    try:
        return p[ConvexHull(p).vertices]
    except Exception:  # noqa: BLE001 - qhull refuses flat sets; every point is then kept
        return p


def hull_volume(p: np.ndarray) -> float:
    try:
        return float(ConvexHull(p).volume)
    except Exception:  # noqa: BLE001 - a flat set has no volume
        return 0.0


def union_volume(caps: list[tuple[np.ndarray, np.ndarray, float]], n: int = UNION_SAMPLES) -> float:
    """Volume [m³] of a union of capsules, by Monte Carlo in their bounding box (fixed seed)."""
    lo = np.min([np.minimum(a, b) - r for a, b, r in caps], axis=0)
    hi = np.max([np.maximum(a, b) + r for a, b, r in caps], axis=0)
    pts = np.random.default_rng(0).uniform(lo, hi, (n, 3))
    inside = np.zeros(n, dtype=bool)
    for a, b, r in caps:
        inside |= seg_dist(pts, a, b) <= r
    return float(inside.mean() * np.prod(hi - lo))


def _circle_centre(q: np.ndarray, iters: int = 300) -> np.ndarray:
    """Approximate centre (2,) of the smallest circle around 2-D points q (Badoiu-Clarkson)."""
    c = q.mean(axis=0)
    for i in range(1, iters + 1):
        far = q[np.argmax(((q - c) ** 2).sum(axis=1))]
        c = c + (far - c) / (i + 1)
    return c


def _capsule_along(p: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule holding p with its axis along d: the line through the centre of the points' smallest circle
    across d, the radius (1 to 3 × that circle's) of smallest volume, the segment as short as it allows."""
    d = d / np.linalg.norm(d)
    e1 = np.cross(d, [1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.cross(d, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    s, q = p @ d, np.stack([p @ e1, p @ e2], axis=1)
    c2 = _circle_centre(q)
    rho = np.linalg.norm(q - c2, axis=1)
    rs = rho.max() * np.linspace(1.0, 3.0, 241)[:, None]  # (R, 1) candidate radii
    w = np.sqrt(np.maximum(rs**2 - rho**2, 0.0))  # (R, n) half-chord of each point's allowance
    t0, t1 = (s + w).min(axis=1), (s - w).max(axis=1)
    vols = np.pi * rs[:, 0] ** 2 * np.maximum(t1 - t0, 0.0) + 4.0 / 3.0 * np.pi * rs[:, 0] ** 3
    k = int(np.argmin(vols))
    lo, hi = (t0[k], t1[k]) if t1[k] >= t0[k] else ((t0[k] + t1[k]) / 2,) * 2
    base = c2[0] * e1 + c2[1] * e2
    a, b = base + lo * d, base + hi * d
    return a, b, float(seg_dist(p, a, b).max())


def _polish(p: np.ndarray, a: np.ndarray, b: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Smallest volume near (a, b, r) with every point of p inside (SLSQP, analytic gradients)."""
    scale = max(r, 1e-3)
    pts = p / scale

    def vol(x):
        return capsule_volume(x[:3], x[3:6], x[6])

    def vol_grad(x):
        ab = x[3:6] - x[:3]
        length = np.linalg.norm(ab)
        u = ab / length if length > 1e-12 else np.zeros(3)
        g = np.zeros(7)
        g[:3], g[3:6] = -np.pi * x[6] ** 2 * u, np.pi * x[6] ** 2 * u
        g[6] = 2 * np.pi * x[6] * length + 4 * np.pi * x[6] ** 2
        return g

    def inside(x):
        return x[6] - seg_dist(pts, x[:3], x[3:6])

    def inside_jac(x):
        a_, ab = x[:3], x[3:6] - x[:3]
        l2 = ab @ ab
        t = np.zeros(len(pts)) if l2 < 1e-18 else np.clip((pts - a_) @ ab / l2, 0.0, 1.0)
        v = pts - (a_ + t[:, None] * ab)
        v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
        jac = np.empty((len(pts), 7))
        jac[:, :3], jac[:, 3:6], jac[:, 6] = (1 - t)[:, None] * v, t[:, None] * v, 1.0
        return jac

    res = minimize(vol, np.r_[a, b, r] / scale, jac=vol_grad, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": inside, "jac": inside_jac}],
                   options={"maxiter": 300, "ftol": 1e-12})
    a2, b2 = res.x[:3] * scale, res.x[3:6] * scale
    r2 = float(seg_dist(p, a2, b2).max())
    return (a2, b2, r2) if capsule_volume(a2, b2, r2) < capsule_volume(a, b, r) else (a, b, r)


def fit_capsule(points: np.ndarray, starts: int = 6) -> tuple[np.ndarray, np.ndarray, float]:
    """The smallest-volume capsule found holding every point (n, 3): polished from axes along the points'
    principal directions and the frame's x, y, z."""
    p = hull_points(points)
    _, _, vt = np.linalg.svd(p - p.mean(axis=0), full_matrices=False)
    best = None
    for d in [*vt, *np.eye(3)][:starts]:
        cap = _polish(p, *_capsule_along(p, d))
        if best is None or capsule_volume(*cap) < capsule_volume(*best):
            best = cap
    return best


# ------------------------------------------------------------------------------------------ parts
@dataclass
class Part:
    """One capsule of a link: the faces it holds, their vertices (k, 3) [m, link frame], the capsule."""

    faces: np.ndarray
    points: np.ndarray
    a: np.ndarray
    b: np.ndarray
    radius: float


def _groups(labels: np.ndarray) -> list[np.ndarray]:
    return [g for g in (np.flatnonzero(labels == j) for j in range(labels.max() + 1)) if len(g)]


def _fit_parts(verts: np.ndarray, faces: np.ndarray, groups: list[np.ndarray], starts: int) -> list[Part]:
    parts = []
    for g in groups:
        pts = verts[np.unique(faces[g])]
        parts.append(Part(g, pts, *fit_capsule(pts, starts)))
    return parts


def _lloyd(verts: np.ndarray, faces: np.ndarray, parts: list[Part]) -> tuple[float, list[Part]]:
    """Each face to the capsule it sticks out of least, capsules refitted, while the union shrinks."""
    best = (union_volume([(p.a, p.b, p.radius) for p in parts]), parts)
    labels = np.empty(len(faces), dtype=int)
    for j, p in enumerate(parts):
        labels[p.faces] = j
    for _ in range(LLOYD_ROUNDS):
        excess = np.stack([(seg_dist(verts, p.a, p.b) - p.radius)[faces].max(axis=1) for p in best[1]], axis=1)
        new = np.argmin(excess, axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        parts = _fit_parts(verts, faces, _groups(labels), 3)
        vol = union_volume([(p.a, p.b, p.radius) for p in parts])
        if vol >= best[0]:
            break
        best = (vol, parts)
    return best


def fit_link(verts: np.ndarray, faces: np.ndarray) -> list[Part]:
    """The capsules of one link's mesh (verts (n, 3) [m], faces (m, 3)), fitted as the module says."""
    centroids = verts[faces].mean(axis=1)  # (m, 3)
    candidates = [[np.arange(len(faces))]]
    for k in range(2, MAX_SLABS + 1):
        for axis in range(3):
            c = centroids[:, axis]
            span = max(float(c.max() - c.min()), 1e-12)
            labels = np.minimum(((c - c.min()) / span * k).astype(int), k - 1)
            candidates.append(_groups(labels))
    scored = []
    for groups in candidates:
        if len(groups) < 1 or any(len(g) < 2 for g in groups):
            continue
        parts = _fit_parts(verts, faces, groups, 3)
        vol, parts = _lloyd(verts, faces, parts)
        scored.append((vol + EXTRA_CAPSULE_COST * (len(parts) - 1), vol, parts))
    _, _, parts = min(scored, key=lambda s: (s[0], len(s[2])))
    return _fit_parts(verts, faces, [p.faces for p in parts], 6)


def round_capsule(part: Part, also: np.ndarray) -> None:
    """End points to the 0.1 mm grid, radius rounded up so every point of the part and of `also` (k, 3)
    stays inside."""
    part.a, part.b = np.round(part.a / GRID) * GRID, np.round(part.b / GRID) * GRID
    need = max(float(seg_dist(part.points, part.a, part.b).max()), float(seg_dist(also, part.a, part.b).max()))
    part.radius = float(np.ceil(need / GRID + 1e-6) * GRID)


# ------------------------------------------------------------------------------------------ ROBOTIS files
def flatten_xacro(description: Path) -> ET.Element:
    """ROBOTIS' thormang3.xacro flattened by the xacro package ($(find thormang3_description) resolves through
    a temporary ament prefix pointing at `description`)."""
    import xacro

    with tempfile.TemporaryDirectory() as tmp:
        prefix = Path(tmp)
        (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
        (prefix / "share" / "ament_index" / "resource_index" / "packages" / "thormang3_description").touch()
        (prefix / "share" / "thormang3_description").symlink_to(description.resolve())
        old = os.environ.get("AMENT_PREFIX_PATH")
        os.environ["AMENT_PREFIX_PATH"] = str(prefix) + (os.pathsep + old if old else "")
        try:
            doc = xacro.process_file(str(description / "urdf" / "thormang3.xacro"))
        finally:
            if old is None:
                del os.environ["AMENT_PREFIX_PATH"]
            else:
                os.environ["AMENT_PREFIX_PATH"] = old
    return ET.fromstring(doc.toxml())


def _transform(origin: ET.Element | None) -> np.ndarray:
    m = np.eye(4)
    if origin is not None:
        m[:3, :3] = Rotation.from_euler("xyz", [float(v) for v in origin.get("rpy", "0 0 0").split()]).as_matrix()
        m[:3, 3] = [float(v) for v in origin.get("xyz", "0 0 0").split()]
    return m


def link_meshes(flat: ET.Element, links: list[str]) -> dict[str, list[tuple[str, np.ndarray, np.ndarray]]]:
    """Per link of `links`: its visual meshes (file name, (4, 4) origin in the link frame, (3,) scale)."""
    out: dict[str, list] = {}
    for link in flat.findall("link"):
        if link.get("name") not in links:
            continue
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
            out.setdefault(link.get("name"), []).append((mesh.get("filename").rsplit("/", 1)[-1],
                                                         _transform(visual.find("origin")), scale))
    return out


def load_mesh(path: Path, origin: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) in the link frame [m] and faces (m, 3) of one STL."""
    mesh = trimesh.load(str(path), force="mesh")
    verts = np.asarray(mesh.vertices, dtype=float) * scale
    return verts @ origin[:3, :3].T + origin[:3, 3], np.asarray(mesh.faces, dtype=int)


def write_stl(path: Path, points: np.ndarray) -> np.ndarray:
    """Write the convex hull of points (n, 3) as binary STL (float32, outward normals); return its vertices
    as stored (k, 3)."""
    hull = ConvexHull(points)
    centre = points[hull.vertices].mean(axis=0)
    tris = []
    for simplex in hull.simplices:
        tri = points[simplex]
        normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        if normal @ (tri[0] - centre) < 0:
            tri, normal = tri[[0, 2, 1]], -normal
        tris.append((normal / np.linalg.norm(normal), tri))
    with open(path, "wb") as f:
        f.write(STL_HEADER)
        f.write(struct.pack("<I", len(tris)))
        for normal, tri in tris:
            f.write(struct.pack("<12fH", *normal, *tri.reshape(-1), 0))
    return points[hull.vertices].astype(np.float32).astype(float)


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ------------------------------------------------------------------------------------------ the robot folder
def rigid_bodies(urdf: Path, controlled: list[str]) -> list[list[str]]:
    """Links grouped into rigid bodies: joined by joints that are fixed or not controlled (locked)."""
    root = ET.parse(urdf).getroot()
    links = [link.get("name") for link in root.findall("link")]
    parent = {name: name for name in links}

    def find(x):
        while parent[x] != x:
            x = parent[x]
        return x

    for joint in root.findall("joint"):
        if joint.get("type") == "fixed" or joint.get("name") not in controlled:
            parent[find(joint.find("child").get("link"))] = find(joint.find("parent").get("link"))
    bodies: dict[str, list[str]] = {}
    for name in links:
        bodies.setdefault(find(name), []).append(name)
    return list(bodies.values())


def _fmt(values) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def rewrite_urdf(urdf: Path, visuals: dict[str, list[tuple[str, np.ndarray, np.ndarray]]],
                 collisions: dict[str, list[tuple[str, np.ndarray, np.ndarray]]]) -> None:
    """Replace each listed link's <visual> and <collision> elements by mesh elements (file relative to the
    URDF, origin, scale)."""
    text = urdf.read_text()

    def element(tag: str, fname: str, origin: np.ndarray, scale: np.ndarray, material: str) -> str:
        rpy = Rotation.from_matrix(origin[:3, :3]).as_euler("xyz")
        return (f'    <{tag}>\n      <origin xyz="{_fmt(origin[:3, 3])}" rpy="{_fmt(rpy)}"/>\n'
                f'      <geometry><mesh filename="{fname}" scale="{_fmt(scale)}"/></geometry>{material}\n'
                f'    </{tag}>\n')

    for link in sorted(set(visuals) | set(collisions)):
        pattern = re.compile(rf'(  <link name="{re.escape(link)}">\n)(.*?)(  </link>\n)', re.S)
        match = pattern.search(text)
        if match is None:
            raise SystemExit(f"fit_capsules: link {link!r} not found in {urdf}")
        body = re.sub(r"    <(visual|collision)>\n.*?    </\1>\n", "", match.group(2), flags=re.S)
        material = '\n      <material name="body"/>'
        body += "".join(element("visual", f, o, s, material) for f, o, s in visuals.get(link, []))
        body += "".join(element("collision", f, o, s, "") for f, o, s in collisions.get(link, []))
        text = text[:match.start()] + match.group(1) + body + match.group(3) + text[match.end():]
    text = re.sub(r"<!-- (.*?): authored by tools/author_robot_models.py .*? -->",
                  r"<!-- \1: authored by tools/author_robot_models.py from tabulated kinematic facts; geometry by "
                  r"tools/fit_capsules.py: visual = ROBOTIS' meshes, collision = convex hulls of the mesh parts "
                  r"(each inside one capsule); see README.md. -->", text, count=1)
    urdf.write_text(text)


def main(argv: list[str] | None = None) -> int:
    here = Path(__file__).resolve().parent.parent
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--description", type=Path,
                        default=here.parent / "shared" / "robots" / "thormang3_description")
    parser.add_argument("--robot-dir", type=Path, default=here / "models" / "theo")
    parser.add_argument("--collision", choices=("hulls", "mesh"), default="hulls")
    args = parser.parse_args(argv)
    folder, desc = args.robot_dir, args.description
    if not (desc / "urdf" / "thormang3.xacro").is_file():
        raise SystemExit(f"fit_capsules: ROBOTIS' description not found at {desc} (give --description DIR)")
    cfg = yaml.safe_load((folder / "robot.yaml").read_text())
    urdf = folder / cfg["urdf"]
    links = [link.get("name") for link in ET.parse(urdf).getroot().findall("link")]
    meshes = link_meshes(flatten_xacro(desc), links)

    mesh_dir, hull_dir = folder / "meshes", folder / "meshes" / "collision"
    if mesh_dir.exists():
        shutil.rmtree(mesh_dir)
    hull_dir.mkdir(parents=True)
    shutil.copyfile(desc / "LICENSE", mesh_dir / "LICENSE")
    visuals, collisions, capsules, report, copied = {}, {}, [], [], []
    for link in links:
        if link not in meshes:
            continue
        stem = link.removesuffix("_link")
        vs, fs, offset = [], [], 0
        for fname, origin, scale in meshes[link]:
            src = desc / "meshes" / fname
            shutil.copyfile(src, mesh_dir / fname)
            copied.append(fname)
            visuals.setdefault(link, []).append((f"meshes/{fname}", origin, scale))
            if args.collision == "mesh":
                collisions.setdefault(link, []).append((f"meshes/{fname}", origin, scale))
            v, f = load_mesh(src, origin, scale)
            vs.append(v)
            fs.append(f + offset)
            offset += len(v)
        verts, faces = np.vstack(vs), np.vstack(fs)
        parts = fit_link(verts, faces)
        for k, part in enumerate(parts):
            hull_file = hull_dir / f"{link}_{k}.stl"
            stored = write_stl(hull_file, part.points)
            round_capsule(part, stored)
            if args.collision == "hulls":
                collisions.setdefault(link, []).append((f"meshes/collision/{hull_file.name}", np.eye(4), np.ones(3)))
            name = stem if len(parts) == 1 else f"{stem}_{k}"
            capsules.append({"name": name, "link": link, "a": [round(float(x), 4) for x in part.a],
                             "b": [round(float(x), 4) for x in part.b], "radius": round(part.radius, 4)})
            report.append((name, link, len(part.points), capsule_volume(part.a, part.b, part.radius),
                           hull_volume(part.points)))
        check = np.min([seg_dist(verts, p.a, p.b) - p.radius for p in parts], axis=0)
        if check.max() > 0.0:
            raise SystemExit(f"fit_capsules: {link}: a vertex is {check.max() * 1e3:.3f} mm outside its capsules")
        union = union_volume([(p.a, p.b, p.radius) for p in parts])
        report.append((f"  {link} (all {len(parts)})", link, len(verts), union, hull_volume(verts)))
    if args.collision == "mesh":
        shutil.rmtree(hull_dir)
    write_provenance(mesh_dir, desc, sorted(set(copied)))
    rewrite_urdf(urdf, visuals, collisions)
    doc = {"schema": 1, "robot": cfg["name"],
           "source": (f"tools/fit_capsules.py: fitted to the visual meshes of {REPO} @ {COMMIT[:10]} "
                      "(meshes/, flattened thormang3.xacro); every vertex of each link's mesh inside that link's "
                      "capsules (each mesh face inside one capsule), end points on a 0.1 mm grid, radii rounded up"),
           "capsules": capsules}
    (folder / cfg["capsules"]).write_text(
        "# Capsules: segment end points a, b in the link frame [m], radius [m].\n"
        + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=110))
    print(f"{'capsule':34s} {'points':>7s} {'capsule cm3':>12s} {'hull cm3':>9s} {'overhead':>9s}")
    for name, _link, n, vol, hull in report:
        print(f"{name:34s} {n:7d} {vol * 1e6:12.1f} {hull * 1e6:9.1f} {vol / hull - 1 if hull else float('nan'):9.2f}")
    bodies = rigid_bodies(urdf, cfg["controlled_joints"])
    print(f"{len(capsules)} capsules on {len(visuals)} links; rigid bodies: "
          + "; ".join("+".join(b) for b in bodies if any(link in visuals for link in b)))
    return 0


def write_provenance(mesh_dir: Path, desc: Path, files: list[str]) -> None:
    lines = ["# Provenance of these meshes", "",
             f"Copied byte for byte from `{REPO}` at commit `{COMMIT}` (2018-04-02), folder",
             "`thormang3_description/meshes/` (through `../shared/robots/thormang3_description/`), by",
             "`tools/fit_capsules.py`. STL, millimetres (the URDF scales them by 0.001). License: `LICENSE` beside",
             "this file (BSD, ROBOTIS 2014; the package.xml says Apache 2.0; both permissive).", "",
             "Only the meshes of the links Theo models are here. `collision/` is not ROBOTIS': the convex hull of",
             "each capsule's part of a link mesh, in metres, written by `tools/fit_capsules.py`.", "",
             "| file | sha256 |", "|---|---|"]
    lines += [f"| {f} | `{sha256(mesh_dir / f)}` |" for f in files]
    (mesh_dir / "PROVENANCE.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
