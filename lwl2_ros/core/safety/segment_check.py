"""Is the straight joint-space line between two poses feasible? `line_is_free` samples it at a resolution finer
than the largest joint step of one control period (every pose feasible, exact geometry included: the pose
graph's edges); `LineChecker` certifies the capsules' clearance along all of it (the planner's transitions)."""

from __future__ import annotations

import math

import numpy as np

from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.swept import SweptChecker

LINE_MAX_DEPTH = 16
"""Bisections of a transition line's pieces at most (lines span many control steps)."""

LINE_MAX_EVALUATIONS = 512
"""Poses computed per line check at most: bounds the planner's work on a line that grazes a contact."""


def steps_needed(q0: np.ndarray, q1: np.ndarray, max_step: np.ndarray) -> int:
    """Control periods to go from q0 to q1 when joint i moves at most max_step[i] per period."""
    return max(1, math.ceil(float((np.abs(q1 - q0) / max_step).max()) - 1e-12))


def line_is_free(checker: FeasibilityChecker, q0: np.ndarray, q1: np.ndarray, max_step: np.ndarray,
                 include_ends: bool = False) -> bool:
    """True when every pose on q0 → q1 sampled at `max_step` (n,) spacing or finer is feasible.

    Samples are visited coarse-to-fine (midpoints first), so a collision is usually found early.
    """
    n = steps_needed(q0, q1, max_step)
    ts = np.arange(0, n + 1) / n
    if not include_ends:
        ts = ts[1:-1]
    if ts.size == 0:
        return True
    order = _coarse_to_fine(len(ts))
    delta = q1 - q0
    for k in order:
        if not checker.is_feasible(q0 + ts[k] * delta):
            return False
    return True


def _coarse_to_fine(n: int) -> list[int]:
    """Indices 0..n-1 in bisection order (middle first)."""
    out, seen = [], set()
    step = 1 << max(0, (n - 1).bit_length())
    while step >= 1:
        for k in range(step // 2 if step > 1 else 0, n, step):
            if k not in seen:
                seen.add(k)
                out.append(k)
        step //= 2
    return out


class LineChecker:
    """The straight-line check of a transition for planning: certifies that every capsule pair keeps at least the
    clearance margin along the whole line (`SweptChecker` with the margin as its threshold: the ends' clearances,
    the pairs' motion bounds, bisection where they do not suffice, refused where a depth or work limit is
    reached), so every pose on the line is capsule-feasible, between the control-period samples too. The exact
    geometry is left to the per-command check, which every emitted command gets anyway (and the limiter
    certifies each command's own motion).

    Args:
        checker: the robot's feasibility checker.
        max_step: (n,) the largest joint step of one control period (for `steps_needed`).
        max_depth, max_evaluations: the certificate's limits (`SweptChecker`).
    """

    def __init__(self, checker: FeasibilityChecker, max_step: np.ndarray, max_depth: int = LINE_MAX_DEPTH,
                 max_evaluations: int = LINE_MAX_EVALUATIONS):
        self.checker = checker
        self.max_step = np.asarray(max_step, dtype=float)
        self.margin = checker.capsules.margin
        self.swept = SweptChecker(checker, self.margin, max_depth, max_evaluations)
        self.bounds = self.swept.bounds  # (n_pairs, n)

    def clearance(self, q: np.ndarray) -> float:
        return self.checker.capsule_distance(q) - self.margin

    def is_free(self, q0: np.ndarray, q1: np.ndarray, d0: float | None = None, d1: float | None = None) -> bool:
        """True when the capsules are certified at least `margin` apart along q0 → q1 (ends within limits;
        limits are a box, so the whole line is). d0, d1: the ends' clearances above the margin when already
        known."""
        return self.swept.is_free(q0, q1, None if d0 is None else d0 + self.margin,
                                  None if d1 is None else d1 + self.margin)
