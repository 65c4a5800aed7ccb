"""Theo's safety model encloses the real robot: every vertex (and every face) of ROBOTIS' THORMANG3 meshes lies
inside the capsules of its rigid body, in the link frames and at random poses; the collision hulls are inside
their capsules; the meshes are ROBOTIS' own, byte for byte."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np
import pytest

from lwl2_ros.core.collision.enclosure import check_enclosure, point_excess
from lwl2_ros.core.collision.segment_distance import closest_points_batch

TOLERANCE_M = 1e-6
ROBOTIS = Path(__file__).resolve().parents[3] / "shared" / "robots" / "thormang3_description"


@pytest.fixture(scope="module")
def theo(models):
    kin, caps, exact = models("theo")
    meshes = [v for v in caps.urdf.visuals if v.kind == "mesh"]
    return kin, caps, exact, meshes


def rigid_bodies(urdf, controlled: set[str]) -> dict[str, str]:
    """link -> the root link of its rigid body (links joined by fixed or locked joints)."""
    out = {}
    for link in urdf.links:
        top = link
        while top in urdf.joints and (urdf.joints[top].type == "fixed" or urdf.joints[top].name not in controlled):
            top = urdf.joints[top].parent
        out[link] = top
    return out


def test_every_modelled_link_has_its_real_mesh_and_capsules(theo):
    kin, caps, _, meshes = theo
    mesh_links = {m.link for m in meshes}
    assert len(meshes) == 22 and mesh_links == {c.link for c in caps.capsules}
    assert {"r_arm_wr_r_link", "l_arm_wr_r_link", "r_arm_grip_link", "l_arm_grip_1_link", "head_p_link",
            "chest_link", "pelvis_link"} <= mesh_links
    assert all(m.mesh.parent.name == "meshes" and m.mesh.name.startswith("robotis_") for m in meshes)
    assert sum(len(m.link_points()) for m in meshes) > 25_000  # ROBOTIS' full meshes, not a decimation


def test_every_vertex_and_face_is_inside_its_links_capsules_in_the_link_frame(theo):
    """Each face of a real mesh lies in one capsule of its link (so the surface between the vertices too)."""
    _, caps, _, meshes = theo
    worst_vertex, worst_face = -np.inf, -np.inf
    for mesh in meshes:
        points = mesh.link_points()  # (n, 3)
        _, faces = mesh.mesh_geometry()
        excess = np.stack([point_excess(points, c) for c in caps.capsules if c.link == mesh.link])  # (k, n)
        worst_vertex = max(worst_vertex, float(excess.min(axis=0).max()))
        worst_face = max(worst_face, float(excess[:, faces].max(axis=2).min(axis=0).max()))
    assert worst_vertex <= TOLERANCE_M and worst_face <= TOLERANCE_M, (worst_vertex, worst_face)


def test_every_vertex_is_inside_its_rigid_bodys_capsules_at_random_poses(theo, rng):
    kin, caps, _, meshes = theo
    body_of = rigid_bodies(caps.urdf, set(kin.joint_names))
    cap_body = np.array([body_of[c.link] for c in caps.capsules])
    poses = np.vstack([kin.neutral(), kin.random_poses(12, rng)])
    local = {m.name: m.link_points() for m in meshes}
    worst = -np.inf
    for q in poses:
        segments = caps.segments(q)  # (n_caps, 2, 3) base frame; FK done
        for mesh in meshes:
            m = kin.data.oMf[kin.frame_id(mesh.link)]
            pts = local[mesh.name] @ m.rotation.T + m.translation  # (n, 3) base frame
            best = np.full(len(pts), np.inf)
            for k in np.flatnonzero(cap_body == body_of[mesh.link]):
                a, b = (np.broadcast_to(segments[k, e], pts.shape) for e in (0, 1))
                d, _, _ = closest_points_batch(pts, pts, a, b)
                best = np.minimum(best, d - caps.radii[k])
            worst = max(worst, float(best.max()))
    assert worst <= TOLERANCE_M, f"a real-mesh vertex is {worst * 1e3:.3f} mm outside its body's capsules"


def test_collision_geometry_is_the_capsule_parts_hulls(theo):
    """The URDF's collision objects are convex meshes, each inside one capsule of its link; a capsule per object."""
    _, caps, exact, _ = theo
    prims = caps.urdf.collisions
    assert all(p.kind == "mesh" and p.mesh.parent.name == "collision" for p in prims)
    assert len(prims) == len(caps.capsules) == len(exact.names)
    report = check_enclosure(caps.capsules, prims)
    assert report.enclosed, report.offenders()
    assert max(report.excess.values()) <= 0.0


def test_meshes_are_robotis_copies_byte_for_byte(theo):
    folder = theo[1].kin.spec.folder / "meshes"
    listed = dict(re.findall(r"\| (robotis_\S+\.stl) \| `([0-9a-f]{64})` \|", (folder / "PROVENANCE.md").read_text()))
    present = sorted(p.name for p in folder.glob("*.stl"))
    assert present == sorted(listed) and len(present) == 22 and (folder / "LICENSE").is_file()
    for name in present:
        data = (folder / name).read_bytes()
        assert hashlib.sha256(data).hexdigest() == listed[name]
        if ROBOTIS.is_dir():
            assert data == (ROBOTIS / "meshes" / name).read_bytes()
