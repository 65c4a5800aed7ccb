"""Refinement of a retargeted pose towards the frame's joint-of-interest targets (DESIGN §4): a few
damped Gauss–Newton steps on the weighted JOI position error, pulled back towards the starting pose
(the LWL² answer) by a posture term, clipped to the joint limits; the steps stop early once the mean JOI
error improves by less than the IK baseline's tolerance.

LWL² maps human poses to robot poses the autoencoder has seen; for mocap unlike its training data the
answer is a nearby, human-like, feasible pose whose hands may be some centimetres off. The refinement
keeps that pose's redundancy (the posture term) and moves the joints of interest onto the targets.
`for_frame` gives the refinement towards one skeleton frame's targets for `Lwl2Lookup.query(refine=...)`,
which checks the refined pose (limits, capsules, exact geometry) and keeps the unrefined one when it is
infeasible.

The Python code of this module is the reference the tests compare the native extension with (`native.py`);
production runs the native path, and `LWL2_NATIVE=0` selects this one explicitly (reported as `verdict_path`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from lwl2_ros.core import native as native_ext
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.robot.ik import IkConfig
from lwl2_ros.core.robot.robot_spec import JOI_NAMES
from lwl2_ros.core.robot.targets import TargetBuilder
from lwl2_ros.core.safety.feasibility import FeasibilityChecker

if TYPE_CHECKING:
    from lwl2_ros.core import _native

DEFAULT_REFINE_ITERATIONS = 2  # at most; measured choice, see the README (LWL² retargeting)
DEFAULT_REFINE_POSTURE = 0.03
DEFAULT_REFINE_BOX = 0.8  # × velocity limits × frame interval (measured choice, see the README)
_IK = IkConfig()  # the IK baseline's solver settings: the same objective, damping and step bound
JOI_WEIGHTS = _IK.weights  # r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand
DAMPING = _IK.damping
MAX_STEP_RAD = _IK.max_step_rad  # largest joint change of one step
TOLERANCE_M = _IK.tolerance_m  # stop when a step improved the mean JOI error by less than this


class JoiRefiner:
    """Up to `iterations` damped Gauss–Newton steps of the joints of interest towards their targets.

    Args:
        checker: the robot's feasibility check (its kinematics' Pinocchio data is used as scratch space).
        iterations: most steps per call (0 = return the pose unchanged); a step that improved the mean JOI
            error by less than `TOLERANCE_M` is the last.
        posture: weight of ‖q − q_start‖² (q_start: the pose given to `refine`) against the weighted
            squared JOI error [m²/rad²]; larger keeps more of the starting pose.
        box: in `for_frame` with the previous target, each joint stays within box × its velocity limit × the
            time since that target's frame of it (0 = no bound).
    """

    def __init__(self, checker: FeasibilityChecker, iterations: int = DEFAULT_REFINE_ITERATIONS,
                 posture: float = DEFAULT_REFINE_POSTURE, box: float = DEFAULT_REFINE_BOX):
        if int(iterations) != iterations or iterations < 0:
            raise ConfigError(f"refine iterations must be an integer >= 0, got {iterations}")
        if not (np.isfinite(posture) and posture >= 0):
            raise ConfigError(f"refine posture weight must be a finite value >= 0, got {posture}")
        if not (np.isfinite(box) and box >= 0):
            raise ConfigError(f"refine box must be a finite value >= 0 (0 = no bound), got {box}")
        kin = checker.kin
        self.checker, self.kin, self.iterations, self.posture = checker, kin, int(iterations), float(posture)
        self.box = float(box)
        self.targets = TargetBuilder(kin)
        self._ids = [kin.joi_frames[name] for name in JOI_NAMES]
        self._lower, self._upper = kin.to_pin(kin.lower).copy(), kin.to_pin(kin.upper).copy()  # (n,) Pinocchio order
        self._sqrt_w = np.repeat(np.sqrt(np.asarray(JOI_WEIGHTS)), 3)  # (18,)
        self._sqrt_w_col = self._sqrt_w[:, None].copy()  # (18, 1)
        self._diag = (DAMPING + self.posture) * np.eye(kin.n)  # (n, n), Pinocchio order (same size)
        self._native_config: _native.RefineConfig | None = None  # made on first use

    @property
    def native_config(self) -> _native.RefineConfig:
        """These settings for the native look-up (`native.refine_config`; like `_diag`, made from the settings
        given at construction)."""
        if self._native_config is None:
            self._native_config = native_ext.refine_config(self.iterations, self.posture, DAMPING, MAX_STEP_RAD,
                                                           TOLERANCE_M, self._ids, self._sqrt_w)
        return self._native_config

    def refine(self, q: np.ndarray, targets: np.ndarray, lower: np.ndarray | None = None,
               upper: np.ndarray | None = None) -> np.ndarray:
        """(n,) pose within the limits (and within [lower, upper] (n,) when given), up to `iterations` steps from q
        (n,) (clipped into those bounds) towards targets (6, 3) in the robot's base frame (`TargetBuilder`
        order: JOI_NAMES)."""
        kin = self.kin
        lo = self._lower if lower is None else kin.to_pin(np.asarray(lower, dtype=float))  # (n,) Pinocchio order
        hi = self._upper if upper is None else kin.to_pin(np.asarray(upper, dtype=float))
        model, data, ids, sw = kin.model, kin.data, self._ids, self._sqrt_w
        goal = np.asarray(targets, dtype=float).reshape(18)
        start = np.minimum(np.maximum(kin.to_pin(np.asarray(q, dtype=float)), lo), hi)  # (n,) Pinocchio order
        qp = start
        last = math.inf  # mean JOI error before the previous step [m]
        # (lists of Pinocchio results with one concatenate each and the mean in plain floats: −25% per call
        # hot against slice assignments and numpy reductions on these 18 numbers)
        for _ in range(self.iterations):
            pin.computeJointJacobians(model, data, qp)  # (with the joint placements)
            # only the six frames' placements, not all ~45 (−25%)
            pos = np.concatenate([pin.updateFramePlacement(model, data, f).translation for f in ids])  # (18,)
            jac = np.concatenate([pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:3] for f in ids])
            err = goal - pos  # (18,)
            mean = _mean_norm3(err.tolist())
            if last - mean < TOLERANCE_M:  # the previous step did (almost) nothing: converged
                break
            last = mean
            a = jac * self._sqrt_w_col  # (18, n), Pinocchio column order
            at = a.T
            rhs = at @ (err * sw)  # (n,)
            if self.posture:
                rhs += self.posture * (start - qp)
            _, dq, info = dposv(at @ a + self._diag, rhs, overwrite_a=True, overwrite_b=True)
            if info:  # (positive definite by the damping; checked anyway)
                break
            biggest = max(float(dq.max()), -float(dq.min()))
            if biggest > MAX_STEP_RAD:
                dq *= MAX_STEP_RAD / biggest
            qp = np.minimum(np.maximum(qp + dq, lo), hi)
        return kin.from_pin(qp)

    def for_frame(self, keypoints: np.ndarray, hip_line: np.ndarray | None = None, near: np.ndarray | None = None,
                  dt: float | None = None, goal: np.ndarray | None = None) -> FrameRefinement | None:
        """The refinement q ↦ refine(q, targets) towards one skeleton frame's targets ((7, 3) keypoints,
        optional (2, 3) hips; `TargetBuilder`), or None with no iterations or a frame without finite targets.

        With `near` (n,), the previous target, and `dt`, the seconds since its frame, the refined pose stays
        within box × velocity limits × dt of near: the targets then form a sequence the robot can follow,
        as the IK baseline's per-frame solutions do (README, *LWL² retargeting*). `goal` (6, 3): the frame's
        targets when already made (`TargetBuilder.frame_targets`, or the native frame step)."""
        if not self.iterations:
            return None
        if goal is None:  # (given: the frame's targets, already made by the native frame step)
            goal = self.targets.frame_targets(keypoints, hip_line)  # (6, 3); None: a degenerate frame
        if goal is None:
            goal = self.targets.targets(keypoints[None], None if hip_line is None else hip_line[None])[0]
            if not np.isfinite(goal).all():
                return None
        kin = self.kin
        if near is None or dt is None or not self.box or not dt > 0:
            return FrameRefinement(self, goal, kin.lower, kin.upper)
        reach = kin.velocity_limit * (self.box * float(dt))  # (n,)
        upper = np.minimum(kin.upper, near + reach)  # (n,)
        lower = np.minimum(np.maximum(kin.lower, near - reach), upper)
        return FrameRefinement(self, goal, lower, upper)


class FrameRefinement:
    """q ↦ `refiner.refine(q, goal, lower, upper)`: the refinement towards one frame's targets (6, 3) within
    [lower, upper] (n,); `native` gives the same to the native look-up."""

    __slots__ = ("refiner", "goal", "lower", "upper")

    def __init__(self, refiner: JoiRefiner, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray):
        self.refiner, self.goal, self.lower, self.upper = refiner, goal, lower, upper

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return self.refiner.refine(q, self.goal, self.lower, self.upper)

    @property
    def native(self) -> tuple[_native.RefineConfig, np.ndarray, np.ndarray, np.ndarray]:
        """(RefineConfig, goal (18,), lower (n,), upper (n,)) for `native.Lookup.query`."""
        return self.refiner.native_config, self.goal.reshape(18), self.lower, self.upper


def _mean_norm3(e: list[float]) -> float:
    """Mean length of the six 3-vectors in e (18 floats)."""
    h = math.hypot
    return (h(e[0], e[1], e[2]) + h(e[3], e[4], e[5]) + h(e[6], e[7], e[8]) + h(e[9], e[10], e[11])
            + h(e[12], e[13], e[14]) + h(e[15], e[16], e[17])) / 6.0
