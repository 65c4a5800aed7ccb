"""Is the straight joint-space line between two poses feasible? Checked at a resolution finer than the
largest joint step of one control period, so every command that follows the line has been checked."""

from __future__ import annotations

import numpy as np

from .feasibility import FeasibilityChecker


def steps_needed(q0: np.ndarray, q1: np.ndarray, max_step: np.ndarray) -> int:
    """Control periods to go from q0 to q1 when joint i moves at most max_step[i] per period."""
    return max(1, int(np.ceil(float(np.max(np.abs(q1 - q0) / max_step)) - 1e-12)))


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
