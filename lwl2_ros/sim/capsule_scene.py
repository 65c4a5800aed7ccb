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

from lwl2_ros.core.collision.capsules import CapsuleModel, rotation_onto

from .pybullet_robot import PyBulletRobot


def capsule_urdf(caps: CapsuleModel) -> str:
    """URDF text: the robot's links and joints without geometry, plus one link per capsule."""
    tree = ET.parse(caps.kin.spec.urdf_path)
    robot = tree.getroot()
    for link in robot.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for cap, a, b, r in zip(caps.capsules, caps.local_a, caps.local_b, caps.radii):
        seg = b - a
        length = float(np.linalg.norm(seg))
        rot = rotation_onto(seg / length) if length > 1e-12 else np.eye(3)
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
    ET.indent(robot)  # one element per line: PyBullet's URDF reader fails on very long lines
    return ET.tostring(robot, encoding="unicode")


class PyBulletCapsuleChecker:
    """Signed capsule distances of the checked pairs by PyBullet `getClosestPoints` (DIRECT)."""

    def __init__(self, caps: CapsuleModel, max_distance: float = 2.0):
        self.caps = caps
        self.max_distance = max_distance
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "capsules.urdf"
            path.write_text(capsule_urdf(caps))
            self.robot = PyBulletRobot(caps.kin.spec, urdf=path, self_collision=False)
        idx = self.robot.link_index
        self._pairs = [(idx[f"capsule_{caps.names[i]}"], idx[f"capsule_{caps.names[j]}"]) for i, j in caps.pairs]

    def close(self) -> None:
        self.robot.close()

    def distances(self, q: np.ndarray) -> np.ndarray:
        """(n_pairs,) signed distances [m] (max_distance where PyBullet reports nothing closer)."""
        self.robot.set_pose(q)
        body, client = self.robot.body, self.robot.client
        out = np.full(len(self._pairs), self.max_distance)
        for k, (la, lb) in enumerate(self._pairs):
            pts = pb.getClosestPoints(body, body, self.max_distance, la, lb, physicsClientId=client)
            if pts:
                out[k] = min(p[8] for p in pts)
        return out
