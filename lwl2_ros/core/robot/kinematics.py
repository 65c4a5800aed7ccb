"""Robot kinematics on Pinocchio: FK of all frames, joints of interest, frame Jacobians, joint limits.

Joint vectors `q` are always in the robot's controlled-joint order (robot.yaml); every other joint of
the URDF is locked at its `locked_joint_values` entry (default 0) in a reduced Pinocchio model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from lwl2_ros.core.errors import PoseError, RobotModelError, UrdfError
from lwl2_ros.core.robot.robot_spec import JOI_NAMES, RobotSpec, as_pose, load_robot
from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def build_full_model(spec: RobotSpec) -> pin.Model:
    """Parse the URDF with Pinocchio; wrap parser failures in UrdfError."""
    if not spec.urdf_path.is_file():
        raise UrdfError(f"robot {spec.name!r}: URDF file not found: {spec.urdf_path}")
    try:
        return pin.buildModelFromUrdf(str(spec.urdf_path))
    except (ValueError, RuntimeError) as err:
        raise UrdfError(f"robot {spec.name!r}: Pinocchio could not parse {spec.urdf_path}: {err}") from None


class RobotKinematics:
    """FK, Jacobians and limits of a robot's controlled joints."""

    def __init__(self, robot: RobotSpec | str):
        self.spec = load_robot(robot) if isinstance(robot, str) else robot
        full = build_full_model(self.spec)
        self.full_model = full
        names = list(full.names)[1:]
        unknown = [j for j in self.spec.controlled_joints if j not in names]
        if unknown:
            raise RobotModelError(f"robot {self.spec.name!r}: controlled joints {unknown} are not in the URDF; "
                                  f"its joints: {names}")
        if len(set(self.spec.controlled_joints)) != len(self.spec.controlled_joints):
            raise RobotModelError(f"robot {self.spec.name!r}: controlled_joints has duplicates")
        bad_locked = [j for j in self.spec.locked_joint_values if j not in names]
        if bad_locked:
            raise RobotModelError(f"robot {self.spec.name!r}: locked_joint_values names unknown joints {bad_locked}")
        q_ref = pin.neutral(full)
        lock_ids = []
        for jid in range(1, full.njoints):
            name = full.names[jid]
            if full.joints[jid].nq != 1:
                raise RobotModelError(f"robot {self.spec.name!r}: joint {name!r} has {full.joints[jid].nq} "
                                      "position coordinates; only 1-dof joints are supported")
            if name not in self.spec.controlled_joints:
                lock_ids.append(jid)
                q_ref[full.joints[jid].idx_q] = self.spec.locked_joint_values.get(name, 0.0)
        self.locked_reference = q_ref
        self.model = pin.buildReducedModel(full, lock_ids, q_ref)
        self.data = self.model.createData()
        idx = [self.model.joints[self.model.getJointId(j)].idx_q for j in self.spec.controlled_joints]
        self._perm = np.array(idx, dtype=int)
        self._identity = bool(np.all(self._perm == np.arange(len(idx))))
        self.joint_names: tuple[str, ...] = self.spec.controlled_joints
        self.n = len(idx)
        self.lower = self.model.lowerPositionLimit[self._perm].copy()  # (n,)
        self.upper = self.model.upperPositionLimit[self._perm].copy()  # (n,)
        self.velocity_limit = self.model.velocityLimit[self._perm].copy()  # (n,) rad/s
        self.joi_frames = {k: self.frame_id(v) for k, v in self.spec.joints_of_interest.items()}
        self._joi_ids = [self.joi_frames[k] for k in JOI_NAMES]

    # ----------------------------------------------------------------- conversions
    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of a link (or any frame) of the reduced model."""
        fid = self.model.getFrameId(name)
        if fid >= self.model.nframes:
            links = sorted({f.name for f in self.model.frames if f.type == pin.FrameType.BODY})
            raise RobotModelError(f"robot {self.spec.name!r} has no frame {name!r}; links: {links}")
        return fid

    @property
    def pin_q_index(self) -> np.ndarray:
        """(n,) for each controlled joint (controlled order), its index in Pinocchio's q vector (a copy)."""
        return self._perm.copy()

    def to_pin(self, q: np.ndarray) -> np.ndarray:
        """Controlled-joint order → Pinocchio's q order."""
        if self._identity:
            return q
        out = np.empty(self.n)
        out[self._perm] = q
        return out

    def from_pin(self, qp: np.ndarray) -> np.ndarray:
        """Pinocchio's q order (or velocity/Jacobian columns) → controlled-joint order."""
        return qp if self._identity else qp[..., self._perm]

    def check_pose(self, q: ArrayLike, what: str = "pose", limits: bool = True) -> np.ndarray:
        """Validate shape, finiteness and (optionally) joint limits (`within_limits`' test); return q as a float
        array (n,)."""
        arr = as_pose(q, self.n, what)
        if limits:
            bad = np.flatnonzero(~((self.lower - LIMIT_TOLERANCE <= arr) & (arr <= self.upper + LIMIT_TOLERANCE)))
            if bad.size:
                details = ", ".join(f"{self.joint_names[i]}={arr[i]:.4f} not in [{self.lower[i]:.4f}, "
                                    f"{self.upper[i]:.4f}]" for i in bad)
                raise PoseError(f"{what} is outside the joint limits: {details}")
        return arr

    def within_limits(self, q: np.ndarray) -> bool:
        """Every joint within [lower - LIMIT_TOLERANCE, upper + LIMIT_TOLERANCE] (NaN is outside): the test of
        every verdict (`FeasibilityChecker.within_limits`)."""
        return bool(((self.lower - LIMIT_TOLERANCE <= q) & (q <= self.upper + LIMIT_TOLERANCE)).all())

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper)

    def neutral(self) -> np.ndarray:
        """The zero pose clipped into the limits."""
        return self.clip(np.zeros(self.n))

    def random_poses(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Uniform random poses within the joint limits, (n, n_joints)."""
        return rng.uniform(self.lower, self.upper, size=(n, self.n))

    # ----------------------------------------------------------------- kinematics
    def forward(self, q: np.ndarray) -> None:
        """FK of all frames into `self.data` (no validation: hot path)."""
        pin.framesForwardKinematics(self.model, self.data, self.to_pin(q))

    def frame_placement(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        """(4, 4) transform base ← frame."""
        self.forward(q)
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return self.data.oMf[fid].homogeneous.copy()

    def frame_positions(self, q: np.ndarray, frames: list[str]) -> np.ndarray:
        """(len(frames), 3) positions in the base frame."""
        ids = [self.frame_id(f) for f in frames]
        self.forward(q)
        return np.array([self.data.oMf[i].translation for i in ids])

    def joi_positions(self, q: np.ndarray) -> np.ndarray:
        """(6, 3) positions of r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand."""
        self.forward(q)
        return np.array([self.data.oMf[i].translation for i in self._joi_ids])

    def joi_positions_many(self, qs: np.ndarray) -> np.ndarray:
        """(n_poses, 6, 3) joints of interest for many poses (n_poses, n_joints)."""
        out = np.empty((len(qs), len(self._joi_ids), 3))
        for k, q in enumerate(qs):
            out[k] = self.joi_positions(q)
        return out

    def frame_jacobian(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        """(6, n) Jacobian of a frame's origin, linear rows first, in the base-aligned frame."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        jac = pin.computeFrameJacobian(self.model, self.data, self.to_pin(q), fid, pin.LOCAL_WORLD_ALIGNED)
        return self.from_pin(jac)

    def point_jacobian(self, q: np.ndarray, frame: str | int, point: np.ndarray) -> np.ndarray:
        """(3, n) Jacobian of a point rigidly attached to `frame`, given in the base frame at q."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        jac = self.frame_jacobian(q, fid)  # also runs FK
        offset = point - self.data.oMf[fid].translation
        return jac[:3] + np.cross(jac[3:].T, offset).T  # v_p = v_o + ω × offset
