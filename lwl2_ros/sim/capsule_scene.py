"""The robot's capsules as a PyBullet body (one fixed child link per capsule), for the benchmark peer
`getClosestPoints` on exactly the same capsules."""

from __future__ import annotations

import tempfile
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from lwl2_ros.core.capsules import CapsuleModel, _z_to

from .pybullet_robot import PyBulletRobot

CHUNK = 30  # capsules per PyBullet body: its URDF importer refuses bodies of more than about 60 links


def capsule_urdf(caps: CapsuleModel, indices: list[int] | None = None) -> str:
    """URDF text: the robot's links and joints without geometry, plus one link per capsule (those with these
    indices; default all)."""
    tree = ET.parse(caps.kin.spec.urdf_path)
    robot = tree.getroot()
    for link in robot.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for k in range(len(caps.capsules)) if indices is None else indices:
        cap, a, b, r = caps.capsules[k], caps.local_a[k], caps.local_b[k], caps.radii[k]
        seg = b - a
        length = float(np.linalg.norm(seg))
        rot = _z_to(seg / length) if length > 1e-12 else np.eye(3)
        with warnings.catch_warnings():  # gimbal lock: scipy still returns an equivalent rpy
            warnings.simplefilter("ignore", UserWarning)
            rpy = Rotation.from_matrix(rot).as_euler("xyz")
        link = ET.SubElement(robot, "link", name=f"capsule_{cap.name}")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "mass", value="0.01")
        ET.SubElement(inertial, "inertia", ixx="1e-5", ixy="0", ixz="0", iyy="1e-5", iyz="0", izz="1e-5")
        coll = ET.SubElement(link, "collision")
        geometry = ET.SubElement(coll, "geometry")
        if length > 1e-12:
            ET.SubElement(geometry, "capsule", radius=f"{r:.9g}", length=f"{length:.9g}")
        else:
            ET.SubElement(geometry, "sphere", radius=f"{r:.9g}")
        joint = ET.SubElement(robot, "joint", name=f"capsule_{cap.name}_fixed", type="fixed")
        ET.SubElement(joint, "parent", link=cap.link)
        ET.SubElement(joint, "child", link=f"capsule_{cap.name}")
        centre = (a + b) / 2.0
        ET.SubElement(joint, "origin", xyz=" ".join(f"{v:.9g}" for v in centre),
                      rpy=" ".join(f"{v:.12g}" for v in rpy))
    return ET.tostring(robot, encoding="unicode")


class PyBulletCapsuleChecker:
    """Signed capsule distances of the checked pairs by PyBullet `getClosestPoints` (DIRECT)."""

    def __init__(self, caps: CapsuleModel, max_distance: float = 2.0):
        self.caps = caps
        self.max_distance = max_distance
        n = len(caps.capsules)
        chunks = [list(range(i, min(i + CHUNK, n))) for i in range(0, n, CHUNK)]
        with tempfile.TemporaryDirectory() as tmp:  # one body per chunk of capsules, all in one client
            paths = [Path(tmp) / f"capsules_{c}.urdf" for c in range(len(chunks))]
            for path, chunk in zip(paths, chunks):
                path.write_text(capsule_urdf(caps, chunk))
            self.robot = PyBulletRobot(caps.kin.spec, urdf=paths[0], self_collision=False)
            client = self.robot.client
            self._bodies = [self.robot.body] + [
                pb.loadURDF(str(p), useFixedBase=True, flags=pb.URDF_MAINTAIN_LINK_ORDER, physicsClientId=client)
                for p in paths[1:]]
        where = {}
        for body, chunk in zip(self._bodies, chunks):
            links = {pb.getJointInfo(body, i, physicsClientId=client)[12].decode(): i
                     for i in range(pb.getNumJoints(body, physicsClientId=client))}
            where.update({k: (body, links[f"capsule_{caps.names[k]}"]) for k in chunk})
        self._pairs = [(*where[int(i)], *where[int(j)]) for i, j in caps.pairs]

    def close(self) -> None:
        self.robot.close()

    def distances(self, q: np.ndarray) -> np.ndarray:
        """(n_pairs,) signed distances [m] (max_distance where PyBullet reports nothing closer)."""
        self.robot.set_pose(q)
        client = self.robot.client
        for body in self._bodies[1:]:  # the same chain, so the same joint indices
            for idx, value in zip(self.robot.controlled, q):
                pb.resetJointState(body, idx, float(value), physicsClientId=client)
        out = np.full(len(self._pairs), self.max_distance)
        for k, (ba, la, bb, lb) in enumerate(self._pairs):
            pts = pb.getClosestPoints(ba, bb, self.max_distance, la, lb, physicsClientId=client)
            if pts:
                out[k] = min(p[8] for p in pts)
        return out
