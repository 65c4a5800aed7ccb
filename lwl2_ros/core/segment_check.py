"""Is the straight joint-space line between two poses feasible? Checked at a resolution finer than the
largest joint step of one control period, so every command that follows the line has been checked."""

from __future__ import annotations

import math

import numpy as np

from .feasibility import FeasibilityChecker
from .motion_bounds import capsule_motion_bounds
from .native import native_line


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
    """A fast straight-line check for planning: the capsule clearance at both ends against a bound on how
    much any pair can approach along the line (no samples needed when the ends are clear enough), else
    bisection at control-period samples, each piece certified by the same bound or split further. The
    exact geometry is left to the per-command check, which every emitted command gets anyway."""

    def __init__(self, checker: FeasibilityChecker, max_step: np.ndarray):
        self.checker = checker
        self.max_step = np.asarray(max_step, dtype=float)
        self.bounds = capsule_motion_bounds(checker)  # (n_pairs, n)
        self.margin = checker.capsules.margin
        self._native = None if checker.native is None else native_line(checker.native, self.bounds, self.max_step)

    def clearance(self, q: np.ndarray) -> float:
        return self.checker.capsule_distance(q) - self.margin

    def is_free(self, q0: np.ndarray, q1: np.ndarray, d0: float | None = None, d1: float | None = None) -> bool:
        """True when the capsules stay clear along q0 → q1 (ends within limits; limits are a box, so the
        whole line is). d0, d1: the ends' clearances above the margin when already known."""
        if self._native is not None:  # the same steps in one native call
            return self._native.is_free(q0, q1, math.nan if d0 is None else d0, math.nan if d1 is None else d1,
                                        self.margin)
        d0 = self.clearance(q0) if d0 is None else d0
        d1 = self.clearance(q1) if d1 is None else d1
        if d0 < 0.0 or d1 < 0.0:
            return False
        delta = q1 - q0
        approach = float((self.bounds @ np.abs(delta)).max())  # largest distance change per unit of t
        n = steps_needed(q0, q1, self.max_step)
        distance = self.checker.capsule_distance
        # conservative bisection on t ∈ [0, 1]: a piece [ta, tb] whose end clearances outweigh the largest
        # possible approach over it is free everywhere; otherwise split it at its middle sample. Pieces no
        # longer than one control step with clear ends are as fine as sampling every step.
        stack = [(0, n, d0, d1)]  # (first step, last step, clearance there, clearance there)
        while stack:
            a, b, da, db = stack.pop()
            if da + db > approach * (b - a) / n or b - a <= 1:
                continue
            m = (a + b) // 2
            dm = distance(q0 + m / n * delta) - self.margin
            if dm < 0.0:
                return False
            stack.append((m, b, dm, db))
            stack.append((a, m, da, dm))
        return True
