"""One node's own robot models: kinematics, capsules, exact checkers and the feasibility check."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


@dataclass
class RobotModels:
    """One node's own kinematics, capsules, exact checkers and feasibility check (never shared between nodes,
    so each gate is independent and Pinocchio data is not shared across callbacks)."""

    kin: RobotKinematics
    caps: CapsuleModel
    exact: CoalExactChecker
    checker: FeasibilityChecker

    @classmethod
    def load(cls, robot: str, second_opinion: bool = False) -> RobotModels:
        kin = RobotKinematics(robot)
        caps = CapsuleModel(kin)
        exact = CoalExactChecker(kin, caps.urdf)
        return cls(kin, caps, exact, FeasibilityChecker(kin, caps, exact, second_opinion=second_opinion))

    def period(self, value: float) -> float:
        """A `control_period_s` parameter: 0 means the robot's own."""
        return float(value) if value > 0 else float(self.kin.spec.control_period_s)

    def pose_check(self, what: str) -> Callable[[Any], str | None]:
        """Validator of a double_array pose parameter: empty (default) or n values within the limits, feasible."""
        def check(value: Any) -> str | None:
            q = np.asarray(list(value), dtype=float)
            if q.size == 0:
                return None
            if q.shape != (self.kin.n,):
                return f"{what} needs {self.kin.n} values ({', '.join(self.kin.joint_names)}), got {q.size}"
            report = self.checker.check(q)
            return None if report.ok else f"{what} is not safe: {'; '.join(report.reasons[:3])}"
        return check
