"""The full feasibility check of a joint command: joint limits, velocity limits over a control period,
capsules, and the exact URDF geometry (coal), with python-fcl as an optional second opinion.

The fast verdicts (`feasible_clearance`, `capsule_distance`) run in the native extension (`native.py`: the same coal
checks on the same models in one call), which is required unless LWL2_NATIVE=0 selects the Python path;
`native=False` keeps one checker in Python."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lwl2_ros.core import native as native_ext
from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker, FclExactChecker
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE, STEP_TOLERANCE
from lwl2_ros.core.safety.refusal import Reason, Refusal


@dataclass(frozen=True)
class FeasibilityReport:
    """Why a pose is or is not safe to command."""

    ok: bool
    min_distance: float  # smallest capsule signed distance [m]
    reasons: list[Reason] = field(default_factory=list)


class FeasibilityChecker:
    """Limits + capsules + exact geometry for one robot.

    Args:
        kin: robot kinematics.
        capsules: capsule model (built from the robot folder if omitted).
        exact: coal check of the URDF geometry (built if omitted).
        second_opinion: build the python-fcl check too and require it to agree (slower).
        native: run the fast verdicts in the native extension (None: the process's verdict path,
            `native.use_native()`, which raises when the extension is missing unless LWL2_NATIVE=0; True: required).
    """

    def __init__(self, kin: RobotKinematics, capsules: CapsuleModel | None = None,
                 exact: CoalExactChecker | None = None, second_opinion: bool = False, native: bool | None = None):
        self.kin = kin
        self.capsules = capsules or CapsuleModel(kin)
        self.exact = exact or CoalExactChecker(kin, self.capsules.urdf)
        self.fcl = FclExactChecker(kin, self.exact) if second_opinion else None
        self._lower, self._upper = kin.lower - LIMIT_TOLERANCE, kin.upper + LIMIT_TOLERANCE  # (n,) the tested box
        self._limits = list(zip(self._lower.tolist(), self._upper.tolist()))  # [(lower, upper)] as floats
        use_native = native_ext.use_native() if native is None else native
        self.native = native_ext.native_robot(self) if use_native else None  # the extension's Robot, or None

    def within_limits(self, q: np.ndarray) -> bool:
        """The verdict's limits test: every joint within [lower - LIMIT_TOLERANCE, upper + LIMIT_TOLERANCE] (NaN is
        outside), the same test as the full report's and the native extension's.

        Plain float comparisons: a dozen of them cost less than four numpy calls, most of all right after
        the CPU idled (see the README on the cold penalty)."""
        values = q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]
        if len(values) != len(self._limits):
            return False
        for x, (lo, hi) in zip(values, self._limits):
            if not lo <= x <= hi:
                return False
        return True

    def is_feasible(self, q: np.ndarray) -> bool:
        """Fast verdict: within limits, capsules at least `margin` apart, exact geometry free."""
        return self.feasible_clearance(q) is not None

    def feasible_clearance(self, q: np.ndarray) -> float | None:
        """The smallest capsule signed distance [m] of a feasible pose (the `is_feasible` verdict with one
        capsule evaluation), None when it is not feasible."""
        if self.native is not None:
            try:
                d = self.native.feasible_clearance(q, self.capsules.margin)
            except TypeError:  # not a vector of numbers
                return None
            return d if d is None or self.fcl is None or not self.fcl.in_collision(q) else None
        if not self.within_limits(q):
            return None
        d = self.capsules.min_distance(q)[0]
        if d < self.capsules.margin or self.exact.in_collision(q):
            return None
        return d if self.fcl is None or not self.fcl.in_collision(q) else None

    def capsule_distance(self, q: np.ndarray) -> float:
        """The smallest capsule signed distance [m] over the checked pairs (`CapsuleModel.min_distance`)."""
        if self.native is not None:
            return self.native.min_distance(q)[0]
        return self.capsules.min_distance(q)[0]

    def check(self, q: np.ndarray, q_prev: np.ndarray | None = None, dt: float | None = None,
              velocity_scale: float = 1.0) -> FeasibilityReport:
        """Full report; with `q_prev` and `dt` the step must also respect the velocity limits."""
        reasons: list[Reason] = []
        q = np.asarray(q, dtype=float)
        if q.shape != (self.kin.n,) or not np.all(np.isfinite(q)):
            return FeasibilityReport(False, float("nan"), [Reason(
                Refusal.MALFORMED, f"pose of shape {q.shape} with non-finite values" if q.shape == (self.kin.n,) else
                f"pose has shape {q.shape}, expected ({self.kin.n},)")])
        out = np.flatnonzero(~((self._lower <= q) & (q <= self._upper)))  # the `within_limits` test
        reasons += [Reason(Refusal.JOINT_LIMIT, f"joint limit: {self.kin.joint_names[i]}={q[i]:.4f}") for i in out]
        if q_prev is not None and dt is not None:
            # the limiter's test: (velocity limit · scale) · dt + STEP_TOLERANCE, in that order of operations
            step_limit = (self.kin.velocity_limit * velocity_scale) * dt + STEP_TOLERANCE
            fast = np.flatnonzero(np.abs(q - q_prev) > step_limit)
            reasons += [Reason(Refusal.VELOCITY, f"velocity limit: {self.kin.joint_names[i]} moves "
                               f"{abs(q[i] - q_prev[i]):.4f} rad in {dt * 1e3:.1f} ms (max {step_limit[i]:.4f})")
                        for i in fast]
        report = self.capsules.check(q)
        reasons += [Reason(Refusal.COLLISION, f"capsules: {p}") for p in report.colliding]
        reasons += [Reason(Refusal.COLLISION, f"exact (coal): {p}") for p in self.exact.colliding_pairs(q)]
        if self.fcl is not None:
            reasons += [Reason(Refusal.COLLISION, f"exact (python-fcl): {p}") for p in self.fcl.colliding_pairs(q)]
        return FeasibilityReport(not reasons, report.min_distance, reasons)
