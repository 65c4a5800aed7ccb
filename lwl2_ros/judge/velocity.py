"""Velocity over receipt time: how fast a command stream makes the robot move, over windows of real time.

Model: the robot reaches each command within one control period of its receipt, moving straight from the
command before it: the motion to command k runs over [max(t_{k-1}, t_k - period), t_k] (a command after a
pause is reached in one period, not spread over the pause). Over a window of length w the speed of joint j
is |q_j(τ) - q_j(τ - w)| / w; its largest value over all τ is reached where τ or τ - w is a corner of the
piecewise-linear motion, so those are the τ evaluated. Ratios are to the URDF velocity limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

WINDOWS_S = (0.010, 0.025, 0.050, 0.100)
ALLOWED_RATIO = {0.010: 1.25, 0.025: 1.10, 0.050: 1.05, 0.100: 1.05}
"""Over-speed: a window of 50 ms or more above 1.05 × the limit, of 10 ms above 1.25 (receipt jitter of a few
ms on an 8 ms stream), 25 ms in between."""


@dataclass
class VelocityVerdict:
    ratio: dict[float, float] = field(default_factory=dict)  # window → worst speed / limit
    over: np.ndarray | None = None  # (N,) bool: this command moved within a window over its allowance
    worst_joint: dict[float, str] = field(default_factory=dict)


def motion_corners(t: np.ndarray, q: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corner times (M,), positions (M, n), start time of each command's motion (N,)) of commands q (N, n)
    received at t (N,) [s, increasing]."""
    start = np.empty_like(t)
    start[0] = t[0]
    start[1:] = np.maximum(t[:-1], t[1:] - period)
    times = np.empty(2 * len(t) - 1)
    pos = np.empty((2 * len(t) - 1, q.shape[1]))
    times[0], pos[0] = t[0], q[0]
    times[1::2], pos[1::2] = start[1:], q[:-1]  # the motion to k starts from q_{k-1}
    times[2::2], pos[2::2] = t[1:], q[1:]
    return times, pos, start


def velocity_verdict(t: np.ndarray, q: np.ndarray, vmax: np.ndarray, period: float,
                     joint_names: tuple[str, ...] = (), windows: tuple[float, ...] = WINDOWS_S) -> VelocityVerdict:
    """Worst speed ratio per window of commands q (N, n) received at t (N,) [s], and which commands' motion
    exceeds the allowance."""
    out = VelocityVerdict(over=np.zeros(len(t), dtype=bool))
    if len(t) < 2:
        out.ratio = {w: 0.0 for w in windows}
        return out
    order = np.argsort(t, kind="stable")
    t, q = t[order], q[order]
    times, pos, start = motion_corners(t, q, period)
    moved = np.any(q[1:] != q[:-1], axis=1)  # (N - 1,) command k + 1 moves the robot
    for w in windows:
        tau = np.unique(np.concatenate([times, times + w]))  # (K,) window ends
        tau = tau[(tau - w >= times[0]) & (tau <= times[-1] + w)]
        now = np.stack([np.interp(tau, times, pos[:, j]) for j in range(q.shape[1])], axis=1)  # (K, n)
        before = np.stack([np.interp(tau - w, times, pos[:, j]) for j in range(q.shape[1])], axis=1)
        speed = np.abs(now - before) / w / vmax  # (K, n)
        worst = speed.max(axis=1)  # (K,)
        k = int(np.argmax(worst)) if worst.size else 0
        out.ratio[w] = float(worst[k]) if worst.size else 0.0
        if joint_names and worst.size:
            out.worst_joint[w] = joint_names[int(np.argmax(speed[k]))]
        bad = tau[worst > ALLOWED_RATIO.get(w, 1.05)]
        if bad.size:
            # every command that moved within a window that was too fast: its motion overlaps the window
            lo = np.searchsorted(t, bad - w, side="right")  # the first whose motion ends after the window starts
            hi = np.searchsorted(start, bad, side="left")  # one past the last whose motion starts before its end
            marks = np.zeros(len(t) + 1, dtype=np.int64)
            np.add.at(marks, lo, 1)
            np.add.at(marks, np.maximum(hi, lo), -1)
            flags = np.cumsum(marks)[:-1] > 0
            flags[1:] &= moved
            flags[0] = False
            out.over[order[flags]] = True
    return out
