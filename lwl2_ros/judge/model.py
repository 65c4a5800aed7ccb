"""The judge's robot: its own Pinocchio model of the URDF (non-controlled joints locked), the joint and
velocity limits read from the URDF, the collision shapes, the pair filter and the reach bounds.

Pair filter (derived here, not taken from the project): two links with collision geometry are checked
unless (a) they are one rigid body (joined by fixed joints), (b) they are adjacent in the kinematic tree
(their rigid bodies are joined by one joint), (c) no controlled joint changes their relative pose, or (d)
their geometry touches at the zero pose (every joint at 0, clipped into its limits).

Reach bounds: a point of link L moves, when controlled joint j turns by Δq_j, by at most R[j, L] |Δq_j|,
where R[j, L] = the lengths of the joint origins from j down to L plus the largest distance of L's geometry
from L's frame (a revolute joint moves a point along a circle about its axis, whose radius is at most the
point's distance from the joint's origin; a prismatic joint moves it by |Δq_j|). Along a straight line in
joint space the distance of a checked pair then changes by at most Σ_j C[pair, j] |Δq_j|, C taking R of the
joints on either branch below the two links' common ancestor (the joints above move both rigidly).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
import pinocchio as pin

from lwl2_ros.core.robot.robot_spec import load_robot

from .errors import JudgeError
from .geometry import Shape, build_shape
from .urdf import MOVING, Urdf, read

LIMIT_TOLERANCE = 1e-9
"""[rad] a joint is within its limits when lower - 1e-9 <= q <= upper + 1e-9 (float64 round trips only)."""


@dataclass
class PairFilter:
    """Which link pairs are checked, and why the others are not."""

    checked: list[tuple[str, str]]
    skipped: dict[tuple[str, str], str] = field(default_factory=dict)  # pair → reason

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {"checked": len(self.checked)}
        for reason in self.skipped.values():
            out[reason] = out.get(reason, 0) + 1
        return out


class JudgeModel:
    """Kinematics, limits, shapes and pairs of one robot, built from its URDF alone."""

    def __init__(self, robot: str | Path):
        spec = load_robot(robot)
        self.name = spec.name
        self.control_period_s = float(spec.control_period_s)
        self.urdf: Urdf = read(spec.urdf_path)
        self.joint_names: tuple[str, ...] = tuple(spec.controlled_joints)
        self.n = len(self.joint_names)
        joints = [self.urdf.joint_named(j) for j in self.joint_names]
        bad = [j.name for j in joints if j.type not in ("revolute", "prismatic")]
        if bad:
            raise JudgeError(f"robot {self.name!r}: controlled joints {bad} are not revolute or prismatic")
        self.lower = np.array([j.lower for j in joints])  # (n,)
        self.upper = np.array([j.upper for j in joints])  # (n,)
        self.velocity_limit = np.array([j.velocity for j in joints])  # (n,) rad/s
        if not (np.isfinite(self.velocity_limit).all() and (self.velocity_limit > 0).all()):
            raise JudgeError(f"robot {self.name!r}: every controlled joint needs a velocity limit > 0, got "
                             f"{dict(zip(self.joint_names, self.velocity_limit.tolist()))}")
        self._build_pinocchio(spec.urdf_path, {k: float(v) for k, v in spec.locked_joint_values.items()})
        self.shapes: list[Shape] = [build_shape(g) for g in self.urdf.geometry]
        self.links = sorted({s.geometry.link for s in self.shapes}, key=self.urdf.links.index)
        self.frame_of = {link: self._frame(link) for link in self.links}
        self.reach = self._reach()  # (n, n_links)
        self.zero = np.clip(np.zeros(self.n), self.lower, self.upper)

    # ------------------------------------------------------------------ kinematics
    def _build_pinocchio(self, urdf_path: Path, locked_values: dict[str, float]) -> None:
        try:
            full = pin.buildModelFromUrdf(str(urdf_path))
        except (ValueError, RuntimeError) as err:
            raise JudgeError(f"Pinocchio cannot read {urdf_path}: {err}") from None
        q_ref = pin.neutral(full)
        lock = []
        for jid in range(1, full.njoints):
            name, joint = full.names[jid], full.joints[jid]
            if name in self.joint_names:
                if joint.nq != 1:
                    raise JudgeError(f"controlled joint {name!r} has {joint.nq} coordinates")
                continue
            lock.append(jid)
            value = locked_values.get(name, 0.0)
            if joint.nq == 1:
                q_ref[joint.idx_q] = value
            elif joint.nq == 2:  # continuous: (cos, sin)
                q_ref[joint.idx_q:joint.idx_q + 2] = (np.cos(value), np.sin(value))
        self.pin_model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        self.pin_data = self.pin_model.createData()
        missing = [j for j in self.joint_names if not self.pin_model.existJointName(j)]
        if missing:
            raise JudgeError(f"Pinocchio's model of {urdf_path} lacks the controlled joints {missing}")
        self._q_index = np.array([self.pin_model.joints[self.pin_model.getJointId(j)].idx_q
                                  for j in self.joint_names])  # (n,)

    def _frame(self, link: str) -> int:
        fid = self.pin_model.getFrameId(link, pin.BODY)
        if fid >= self.pin_model.nframes:
            raise JudgeError(f"Pinocchio's model has no body frame {link!r}")
        return fid

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """link → (4, 4) root ← link at pose q (n,) of the controlled joints."""
        qp = np.empty(self.pin_model.nq)
        qp[self._q_index] = q
        pin.framesForwardKinematics(self.pin_model, self.pin_data, qp)
        return {link: self.pin_data.oMf[fid].homogeneous for link, fid in self.frame_of.items()}

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """(n,) bool: each joint within its limits (LIMIT_TOLERANCE)."""
        return (q >= self.lower - LIMIT_TOLERANCE) & (q <= self.upper + LIMIT_TOLERANCE)

    # ------------------------------------------------------------------ tree facts
    def _controlled_path(self, link: str) -> list[str]:
        """Names of the controlled joints from the root down to `link`."""
        return [j.name for j in self.urdf.chain(link) if j.name in self.joint_names]

    def _reach(self) -> np.ndarray:
        """(n, n_links): R[j, L] as in the module docstring (0 where L is not below joint j)."""
        radius = {link: max(s.radius for s in self.shapes if s.geometry.link == link) for link in self.links}
        out = np.zeros((self.n, len(self.links)))
        for li, link in enumerate(self.links):
            chain = self.urdf.chain(link)
            for depth, joint in enumerate(chain):
                if joint.name not in self.joint_names:
                    continue
                j = self.joint_names.index(joint.name)
                if joint.type == "prismatic":
                    out[j, li] = 1.0
                    continue
                below = sum(float(np.linalg.norm(k.origin[:3, 3])) for k in chain[depth + 1:])
                out[j, li] = below + radius[link]
        return out

    def travel_row(self, a: str, b: str) -> np.ndarray:
        """(n,) C[pair, :] of link pair (a, b): the reach of each joint on one branch only."""
        pa, pb = set(self._controlled_path(a)), set(self._controlled_path(b))
        row = np.zeros(self.n)
        ia, ib = self.links.index(a), self.links.index(b)
        for j, name in enumerate(self.joint_names):
            if name in pa and name not in pb:
                row[j] = self.reach[j, ia]
            elif name in pb and name not in pa:
                row[j] = self.reach[j, ib]
        return row

    def _body(self, link: str) -> str:
        """The top link of `link`'s rigid body (climbing fixed joints)."""
        while link in self.urdf.joints and self.urdf.joints[link].type not in MOVING:
            link = self.urdf.joints[link].parent
        return link

    def _adjacent(self, a: str, b: str) -> bool:
        ba, bb = self._body(a), self._body(b)
        for top, other in ((ba, bb), (bb, ba)):
            joint = self.urdf.joints.get(top)
            if joint is not None and self._body(joint.parent) == other:
                return True
        return False

    def pair_filter(self, touching_at_zero) -> PairFilter:
        """The checked link pairs; `touching_at_zero(a, b) -> bool` tells whether two links' geometry touches
        at the zero pose (the scene answers it with both libraries)."""
        out = PairFilter([])
        for a, b in combinations(self.links, 2):
            if self._body(a) == self._body(b):
                out.skipped[(a, b)] = "same_body"
            elif self._adjacent(a, b):
                out.skipped[(a, b)] = "adjacent"
            elif not self.travel_row(a, b).any():
                out.skipped[(a, b)] = "constant"
            elif touching_at_zero(a, b):
                out.skipped[(a, b)] = "touching_at_zero"
            else:
                out.checked.append((a, b))
        return out
