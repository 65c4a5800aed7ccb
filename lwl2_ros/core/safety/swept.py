"""Is the motion between two commands collision free? A certificate for the straight joint-space segment
q0 → q1, not a sample of it.

Along the segment q(t) = q0 + t (q1 − q0), t ∈ [0, 1], the signed distance d_p of capsule pair p changes at
most at the rate L_p = B_p · |q1 − q0| (`motion_bounds`: B (n_pairs, n), whatever the pose). On a piece
[ta, tb] whose end distances are d_p(ta), d_p(tb) ≥ threshold, d_p(t) − threshold ≥ 0 everywhere on it when

    (d_p(ta) − threshold) + (d_p(tb) − threshold) ≥ L_p · (tb − ta)

(d_p(t) stays above both cones d_p(ta) − L_p (t − ta) and d_p(tb) − L_p (tb − t), whose upper envelope is
nowhere below half of the left side minus the right). A piece that fails the test for some pairs is split at
its middle and only those pairs are computed there, down to a finite depth and a finite number of evaluated
poses: what cannot be certified within them is refused, never assumed free. A pair below the threshold at an
evaluated pose is a collision.

With `threshold` 0 (the `SweptChecker` default) it certifies that no two checked capsules interpenetrate
anywhere on the segment: the robot is physically free along the whole motion, not only at the commands. The
commands themselves must still be feasible with the clearance margin (`FeasibilityChecker`), as every
command is checked anyway. Capsule-certified implies free for the real shape: each robot's exact collision
geometry lies inside its capsules, and Theo's capsules enclose the real robot's meshes (every vertex of
ROBOTIS' THORMANG3 meshes inside its rigid body's capsules, held by the robot folder's enclosure test;
COMAN's geometry is authored, there are no real meshes to hold it against). The pairs certified are the
checked ones (`pair_filter`: the same pairs as every pose check). The joint limits are a box, so the segment
is within them when both ends are (checked here too).

The check runs in the native extension when the checker runs natively (`lwl2_native.cpp` `Swept`, the same
rule and order of work in one call); this Python implementation is the reference the tests compare it with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.collision.motion_bounds import capsule_motion_bounds
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.native import native_swept
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.refusal import Reason, Refusal

DEFAULT_MAX_DEPTH = 12
"""Bisections of a piece at most: the finest piece is 2⁻¹² of the segment."""

DEFAULT_MAX_EVALUATIONS = 256
"""Poses whose capsule distances are computed per call at most (ends and midpoints): bounds the work of one
call in the worst case (a segment that grazes a contact)."""

STATUSES = ("free", "collision", "uncertified", "limits", "malformed")  # the native codes 0..4 in this order


@dataclass(frozen=True)
class SweptResult:
    """The verdict on one segment and what decided it."""

    status: str  # one of STATUSES
    pair: int = -1  # the capsule pair that decided a refusal (index into `pairs`), -1 when none
    t: float = math.nan  # where on the segment (0 = q0, 1 = q1)
    distance: float = math.nan  # that pair's signed distance there [m] (uncertified: the smaller end's)
    evaluations: int = 0  # poses whose capsule distances were computed

    @property
    def free(self) -> bool:
        return self.status == "free"


class SweptChecker:
    """Certifies the capsules' signed distance stays ≥ `threshold` on straight joint-space segments.

    Cheap to build once per node (the motion bounds, one native object); one call per command. Not
    thread-safe (it shares the checker's Pinocchio data).

    Args:
        checker: the robot's feasibility checker (its capsules, pairs, limits and native robot).
        threshold: the signed distance to keep [m] (0: physically free; the planner's line check uses the margin).
        max_depth: bisections of a piece at most (0: the ends' distances alone must certify the segment).
        max_evaluations: poses computed per call at most (the ends included).
        native: run in the native extension (None: when the checker runs natively; True: required).
    """

    def __init__(self, checker: FeasibilityChecker, threshold: float = 0.0, max_depth: int = DEFAULT_MAX_DEPTH,
                 max_evaluations: int = DEFAULT_MAX_EVALUATIONS, native: bool | None = None):
        if not (math.isfinite(threshold) and threshold >= 0.0):
            raise ConfigError(f"swept threshold must be a finite distance >= 0 m, got {threshold}")
        if not 0 <= int(max_depth) <= 40:
            raise ConfigError(f"swept max_depth must be in [0, 40], got {max_depth}")
        if int(max_evaluations) < 2:
            raise ConfigError(f"swept max_evaluations must be >= 2 (the two ends), got {max_evaluations}")
        if native and checker.native is None:
            raise ConfigError("native swept check requested but the checker does not run natively")
        self.checker = checker
        self.n = checker.kin.n
        self.threshold = float(threshold)
        self.max_depth = int(max_depth)
        self.max_evaluations = int(max_evaluations)
        self.bounds = capsule_motion_bounds(checker)  # (n_pairs, n)
        self.pair_names = checker.capsules.pair_names
        robot = checker.native if native is None or native else None  # (native=True without it raised above)
        self._native = (native_swept(robot, self.bounds, self.threshold, self.max_depth, self.max_evaluations)
                        if robot is not None else None)

    @property
    def native(self) -> bool:
        return self._native is not None

    def is_free(self, q0: np.ndarray, q1: np.ndarray, d0: float | None = None, d1: float | None = None) -> bool:
        """True when the segment q0 → q1 is certified: within the limits and every capsule pair's signed
        distance ≥ `threshold` at every t ∈ [0, 1]. d0, d1: the ends' smallest capsule signed distances [m]
        (or lower bounds of them, e.g. `feasible_clearance`) when the caller has them; they save work only."""
        if self._native is not None:  # (the one call per command: no result object)
            try:
                return self._native.is_free(q0, q1, math.nan if d0 is None else d0, math.nan if d1 is None else d1)
            except TypeError:  # not vectors of numbers
                return False
        return self.certify(q0, q1, d0, d1).free

    def why(self, q0: np.ndarray, q1: np.ndarray, d0: float | None = None, d1: float | None = None) -> Reason | None:
        """None when `is_free`, else why not (starting with `swept:`)."""
        return self.reason(self.certify(q0, q1, d0, d1))

    def reason(self, res: SweptResult) -> Reason | None:
        """The `why` of a result (None when free), code `swept`."""
        if res.free:
            return None
        if res.status == "malformed":
            text = f"swept: the segment's ends are not finite poses of {self.n} joints"
        elif res.status == "limits":
            text = "swept: an end of the segment is outside the joint limits"
        elif res.status == "collision":
            text = (f"swept: capsules {self.pair_names[res.pair]} at {res.distance * 1e3:.2f} mm (below "
                    f"{self.threshold * 1e3:.2f}) at t={res.t:.3f} of the step")
        else:
            text = (f"swept: capsules {self.pair_names[res.pair]} not certified clear near t={res.t:.3f} of the step "
                    f"({res.evaluations} poses, depth {self.max_depth}; closest known {res.distance * 1e3:.2f} mm)")
        return Reason(Refusal.SWEPT, text)

    def certify(self, q0: np.ndarray, q1: np.ndarray, d0: float | None = None, d1: float | None = None) -> SweptResult:
        """The verdict on q0 → q1 with what decided it (see the module docstring for the rule)."""
        d0 = math.nan if d0 is None else float(d0)
        d1 = math.nan if d1 is None else float(d1)
        if self._native is not None:
            try:
                return self.result_of(self._native.check(q0, q1, d0, d1))
            except TypeError:  # not vectors of numbers
                return SweptResult("malformed")
        try:
            a, b = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        except (TypeError, ValueError):
            return SweptResult("malformed")
        if a.shape != (self.n,) or b.shape != (self.n,) or not (np.isfinite(a).all() and np.isfinite(b).all()):
            return SweptResult("malformed")
        return self._certify(a, b, d0, d1)

    @staticmethod
    def result_of(native: tuple[int, int, float, float, int]) -> SweptResult:
        """The result of a native check's (status, pair, t, distance, evaluations), e.g. from the native limiter's
        step."""
        code, pair, t, distance, evaluations = native
        return SweptResult(STATUSES[code], pair, t, distance, evaluations)

    def _certify(self, q0: np.ndarray, q1: np.ndarray, d0: float, d1: float) -> SweptResult:
        checker, thr = self.checker, self.threshold
        if not (checker.within_limits(q0) and checker.within_limits(q1)):
            return SweptResult("limits")
        delta = q1 - q0  # (n,)
        rate = self.bounds @ np.abs(delta)  # (n_pairs,) L_p: the most pair p's distance changes per unit of t
        open_ = np.arange(len(rate))
        if d0 - thr >= 0.0 and d1 - thr >= 0.0:  # (False for NaN) every pair is at least that far at both ends
            open_ = open_[(d0 - thr) + (d1 - thr) < rate]
            if not open_.size:
                return SweptResult("free")
        distances = checker.capsules.distances  # (n_pairs,) at one pose; coal, FK included
        evaluations = 2
        ends = []
        for t, q in ((0.0, q0), (1.0, q1)):
            d = distances(q)[open_] - thr
            k = int(np.argmin(d))
            if d[k] < 0.0:
                return SweptResult("collision", int(open_[k]), t, float(d[k]) + thr, evaluations)
            ends.append(d)
        stack = [(0.0, 1.0, ends[0], ends[1], open_, 0)]  # (ta, tb, slack at ta, slack at tb, pairs, depth)
        while stack:
            ta, tb, da, db, pairs, depth = stack.pop()
            left = da + db < rate[pairs] * (tb - ta)  # the pairs this piece does not certify
            if not left.any():
                continue
            pairs, da, db = pairs[left], da[left], db[left]
            if depth >= self.max_depth or evaluations >= self.max_evaluations:
                k = int(np.argmin(da + db - rate[pairs] * (tb - ta)))
                return SweptResult("uncertified", int(pairs[k]), 0.5 * (ta + tb), float(min(da[k], db[k])) + thr,
                                   evaluations)
            tm = 0.5 * (ta + tb)
            dm = distances(q0 + tm * delta)[pairs] - thr
            evaluations += 1
            k = int(np.argmin(dm))
            if dm[k] < 0.0:
                return SweptResult("collision", int(pairs[k]), tm, float(dm[k]) + thr, evaluations)
            stack.append((tm, tb, dm, db, pairs, depth + 1))
            stack.append((ta, tm, da, dm, pairs, depth + 1))
        return SweptResult("free", evaluations=evaluations)
