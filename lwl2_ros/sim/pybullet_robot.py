"""A robot folder's URDF in PyBullet: set controlled joints, read link poses, count self-contacts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb

from lwl2_ros.core.errors import RobotModelError
from lwl2_ros.core.robot.robot_spec import RobotSpec


class PyBulletRobot:
    """One robot in its own PyBullet physics client (DIRECT unless `gui`).

    Args:
        spec: the robot folder.
        urdf: URDF file to load instead of the robot's own (e.g. a capsule-only scene).
        gui: open the PyBullet GUI.
        self_collision: enable self-collision between links (parent-child pairs excluded).
    """

    def __init__(self, spec: RobotSpec, urdf: Path | None = None, gui: bool = False, self_collision: bool = True):
        self.spec = spec
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        flags = pb.URDF_MAINTAIN_LINK_ORDER
        if self_collision:
            flags |= pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        path = Path(urdf or spec.urdf_path)
        try:
            self.body = pb.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=self.client)
        except pb.error as err:
            pb.disconnect(self.client)
            raise RobotModelError(f"PyBullet could not load {path}: {err}") from None
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {pb.getBodyInfo(self.body, physicsClientId=self.client)[0].decode(): -1}
        for i in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, i, physicsClientId=self.client)
            self.joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
        missing = [j for j in spec.controlled_joints if j not in self.joint_index]
        if missing:
            raise RobotModelError(f"PyBullet model {path} lacks controlled joints {missing}")
        self.controlled = [self.joint_index[j] for j in spec.controlled_joints]
        for name, value in spec.locked_joint_values.items():
            if name in self.joint_index:
                pb.resetJointState(self.body, self.joint_index[name], value, physicsClientId=self.client)

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self) -> PyBulletRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def set_pose(self, q: np.ndarray) -> None:
        """Teleport the controlled joints to q (controlled-joint order)."""
        for idx, value in zip(self.controlled, q):
            pb.resetJointState(self.body, idx, float(value), physicsClientId=self.client)

    def link_position(self, link: str) -> np.ndarray:
        """(3,) origin of a link frame in the base (world) frame."""
        if link not in self.link_index:
            raise RobotModelError(f"PyBullet model has no link {link!r}; links: {sorted(self.link_index)}")
        idx = self.link_index[link]
        if idx == -1:
            return np.array(pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0])
        state = pb.getLinkState(self.body, idx, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(state[4])  # URDF link frame, not the inertial frame

    def self_contacts(self, link_pairs: set[frozenset[str]] | None = None) -> list[tuple[str, str]]:
        """Link pairs in penetrating contact after a collision detection pass, optionally only those in
        `link_pairs` (e.g. the pairs the exact check filters in, so neighbours touching do not count)."""
        pb.performCollisionDetection(physicsClientId=self.client)
        names = {v: k for k, v in self.link_index.items()}
        pts = pb.getContactPoints(self.body, self.body, physicsClientId=self.client)
        found: set[tuple[str, str]] = set()
        for p in pts:
            if p[8] < 0:  # contact distance: negative when penetrating
                a, b = sorted((names[p[3]], names[p[4]]))
                found.add((a, b))
        if link_pairs is not None:
            found = {f for f in found if frozenset(f) in link_pairs}
        return sorted(found)
