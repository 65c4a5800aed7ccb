"""The velocity limits of a command stream in real time, over any window (`VelocityGate`), and the pacing of
safe commands that come early (`Pacer`). Used by the collision guard and the robot driver on their own
steady clocks.

The rule. A command q at time t passes when, for every command (t_k, q_k) the stream accepted in the last
`horizon_s` and every joint i,

    |q_i - q_k,i| <= vmax_i * (t - t_k + allowance) + STEP_TOLERANCE,

and its step from the last accepted command is at most vmax * max_periods * period (after a pause the robot
stood still: a command cannot make up for the time it stood). So between any two accepted commands D <= horizon
seconds apart every joint moves at most vmax * (D + allowance): over any window of D seconds the stream's mean
speed is at most vmax * (1 + allowance / D), however closely its commands are spaced, bursts included; over a
longer window, chained through the commands in between, at most vmax * (1 + allowance / D + 2 allowance /
horizon). The allowance is a slack of the whole horizon, not of each command: it never adds up over commands.
A command that comes up to `allowance` early passes at once; one that comes earlier passes at `earliest(q)`,
which is what the `Pacer` waits for. A stream held back (a delay on the way, a late forward) catches up by at
most one allowance per horizon while it moves at the limits; below them it catches up as fast as it is below.

The rule against every command of the horizon costs O(n) per command: per joint it reads
q_i >= max_k(q_k,i + vmax_i t_k) - vmax_i (t + allowance) and q_i <= min_k(q_k,i - vmax_i t_k) + vmax_i (t +
allowance), so the gate keeps that sliding maximum and minimum (monotonic queues of (value, time), which also
say which command bounds the step, for the reasons). The per-command test runs on Python floats: on 13 numbers
a dozen numpy calls cost more.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.safety.limits import STEP_TOLERANCE
from lwl2_ros.core.safety.refusal import Reason, Refusal

DEFAULT_HORIZON_S = 0.2
"""[s] how far back the rule looks: windows up to this long are bounded by vmax (1 + allowance / D) directly."""

GO, WAIT, REFUSE = "go", "wait", "refuse"
"""`Pacer` verdicts: send it now; it waits for its turn; refused (with the reasons)."""


class VelocityGate:
    """The velocity check of one command stream (see the module docstring for the rule).

    Args:
        names: joint names, for the reasons.
        vmax: (n,) velocity limits [rad/s], > 0.
        period: control period [s].
        max_periods: a step from the last accepted command covers at most this many periods at vmax (>= 1).
        allowance_s: the stream's one timing slack per horizon [s] (receipt jitter), >= 0.
        horizon_s: how far back the rule looks [s] (>= period).
        tolerance: [rad] of every comparison (`core.limits.STEP_TOLERANCE`).
    """

    def __init__(self, names: Sequence[str], vmax: np.ndarray, period: float, max_periods: float = 1.0,
                 allowance_s: float = 0.001, horizon_s: float = DEFAULT_HORIZON_S,
                 tolerance: float = STEP_TOLERANCE):
        self.names = tuple(names)
        self.vmax = np.asarray(vmax, dtype=float).reshape(-1)  # (n,)
        if self.vmax.shape != (len(self.names),) or not np.all(np.isfinite(self.vmax)) or np.any(self.vmax <= 0):
            raise ConfigError(f"velocity gate: vmax needs {len(self.names)} finite values > 0, got {self.vmax}")
        if not (period > 0 and max_periods >= 1 and allowance_s >= 0 and horizon_s >= period):
            raise ConfigError(f"velocity gate: needs period > 0, max_periods >= 1, allowance_s >= 0, horizon_s >= "
                              f"period; got period={period}, max_periods={max_periods}, allowance_s={allowance_s}, "
                              f"horizon_s={horizon_s}")
        self.period, self.max_periods = float(period), float(max_periods)
        self.allowance, self.horizon, self.tolerance = float(allowance_s), float(horizon_s), float(tolerance)
        self._v = self.vmax.tolist()
        self._cap = [v * self.max_periods * self.period + self.tolerance for v in self._v]
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, q: np.ndarray | None = None, now: float = 0.0) -> None:
        """Forget the stream; with `q`, start a new one at (now, q) (e.g. the measured pose of a robot that
        stands still)."""
        self.q: np.ndarray | None = None  # (n,) the last accepted command
        self.t = 0.0  # its time [s]
        self._q: list[float] = []
        self._t0 = 0.0  # the time origin of the sliding bounds (the first accepted command)
        n = len(self._v)
        # per joint, over the horizon: (q_k + v s_k, s_k) with decreasing values (front = max), and
        # (q_k - v s_k, s_k) with increasing values (front = min); s_k = t_k - _t0
        self._lo: list[deque[tuple[float, float]]] = [deque() for _ in range(n)]
        self._hi: list[deque[tuple[float, float]]] = [deque() for _ in range(n)]
        if q is not None:
            self.accept(q, now)

    def accept(self, q: np.ndarray, now: float) -> None:
        """Add (now, q) to the stream: a command that was sent (held poses included)."""
        values = [float(x) for x in (q.tolist() if isinstance(q, np.ndarray) else q)]
        if len(values) != len(self._v) or not all(map(math.isfinite, values)):
            raise ConfigError(f"velocity gate: accept needs {len(self._v)} finite values, got {values}")
        if self.q is None:
            self._t0 = float(now)
        s = float(now) - self._t0
        for x, v, lo, hi in zip(values, self._v, self._lo, self._hi):
            up, down = x + v * s, x - v * s
            while lo and lo[-1][0] <= up:
                lo.pop()
            lo.append((up, s))
            while hi and hi[-1][0] >= down:
                hi.pop()
            hi.append((down, s))
        self.q, self.t, self._q = np.array(values), float(now), values

    def _bounds(self, s: float) -> list[tuple[tuple[float, float] | None, tuple[float, float] | None]]:
        """Per joint the (max, min) entries of the horizon before time s (from _t0); None when it is empty."""
        old = s - self.horizon
        out = []
        for lo, hi in zip(self._lo, self._hi):
            while lo and lo[0][1] < old:
                lo.popleft()
            while hi and hi[0][1] < old:
                hi.popleft()
            out.append((lo[0] if lo else None, hi[0] if hi else None))
        return out

    # ------------------------------------------------------------------ verdicts
    def _never(self, values: list[float]) -> list[Reason]:
        """Why `values` can never pass (until the stream accepts something else): size, NaN, the step cap."""
        if len(values) != len(self._v):
            return [Reason(Refusal.MALFORMED, f"velocity limit: {len(values)} joint values, the stream has "
                           f"{len(self._v)}")]
        out = []
        for i, (x, last, cap) in enumerate(zip(values, self._q, self._cap)):
            if not abs(x - last) <= cap:  # (NaN is a violation)
                out.append(Reason(Refusal.VELOCITY, f"velocity limit: {self.names[i]} moves {abs(x - last):.4f} rad in "
                                  f"one step, at most {cap:.4f} ({self.max_periods:g} period(s) at the limit)"))
        return out

    def _values(self, q: np.ndarray | Sequence[float]) -> list[float]:
        return q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]

    def split_violations(self, q: np.ndarray, now: float) -> tuple[list[Reason], list[Reason]]:
        """(why `q` never passes, why it does not pass yet at `now`): both empty when it passes (or the stream
        has no command yet). A command with only the second kind passes at `earliest(q)`. (Times only go
        forward: asking about `now` forgets the commands older than the horizon before it.)"""
        if self.q is None:
            return [], []
        values = self._values(q)
        never = self._never(values)
        if never:
            return never, []
        s, a, tol = float(now) - self._t0, self.allowance, self.tolerance
        early = []
        for i, ((x, v), (lo, hi)) in enumerate(zip(zip(values, self._v), self._bounds(s))):
            reach = v * (s + a) + tol
            if lo is not None and x < lo[0] - reach:
                early.append(self._why(i, x, lo[0] - v * lo[1], lo[1], s))
            elif hi is not None and x > hi[0] + reach:
                early.append(self._why(i, x, hi[0] + v * hi[1], hi[1], s))
        return [], early

    def _why(self, i: int, x: float, q_k: float, s_k: float, s: float) -> Reason:
        limit = self._v[i] * (s - s_k + self.allowance) + self.tolerance
        return Reason(Refusal.VELOCITY, f"velocity limit: {self.names[i]} is {abs(x - q_k):.4f} rad from the command "
                      f"of {(s - s_k) * 1e3:.1f} ms before, at most {limit:.4f}")

    def violations(self, q: np.ndarray, now: float) -> list[Reason]:
        """Why `q` does not pass at `now` (empty: it passes)."""
        never, early = self.split_violations(q, now)
        return never + early

    def earliest(self, q: np.ndarray, now: float) -> float:
        """The earliest time [s] from `now` on at which `q` passes by the commands accepted so far (an upper
        bound: commands leaving the horizon meanwhile only relax it): -inf with no command yet, inf when it
        never does."""
        if self.q is None:
            return -math.inf
        values = self._values(q)
        if self._never(values):
            return math.inf
        need = -math.inf
        tol = self.tolerance
        for (x, v), (lo, hi) in zip(zip(values, self._v), self._bounds(float(now) - self._t0)):
            if lo is not None:
                need = max(need, (lo[0] - x - tol) / v)
            if hi is not None:
                need = max(need, (x - hi[0] - tol) / v)
        return self._t0 + need - self.allowance


class Pacer:
    """Commands through a `VelocityGate` in arrival order: one that passes goes out now; a safe one that only
    comes early waits for its turn (`earliest`), and the ones after it queue behind it, in order; one that
    would wait longer than `max_wait_s` after it came is refused (0: every early one is refused). When its turn
    comes late (a busy CPU) and newer ones pass too, the newest of them goes out and the ones before it are
    left out (`skipped`): sending each would cost a wake-up's lateness per command, which a stream near the
    limits can make up only slowly; skipping costs it once.

    The caller sends each GO command and accepts it into the gate before it asks again (`next`), and asks
    again at `due()` (a one-shot timer)."""

    def __init__(self, gate: VelocityGate, max_wait_s: float):
        if not max_wait_s >= 0:
            raise ConfigError(f"pacer: max_wait_s must be >= 0, got {max_wait_s}")
        self.gate, self.max_wait = gate, float(max_wait_s)
        self._queue: deque[tuple[np.ndarray, Any, float]] = deque()  # (q, item, arrival time), oldest first
        self.skipped = 0  # waiting commands left out because a newer one passed at the same time

    def __len__(self) -> int:
        return len(self._queue)

    def clear(self) -> None:
        self._queue.clear()

    @property
    def newest(self) -> tuple[np.ndarray, Any] | None:
        """(q, item) of the newest waiting command, or None."""
        return self._queue[-1][:2] if self._queue else None

    def due(self, now: float) -> float | None:
        """When the oldest waiting command passes (an upper bound; None: nothing waits)."""
        if not self._queue:
            return None
        q, _, came = self._queue[0]
        due = self.gate.earliest(q, now)
        return now if due == math.inf or due - came > self.max_wait else max(now, due)

    def offer(self, q: np.ndarray, item: Any, now: float) -> tuple[str, list[Reason]]:
        """(GO, []) send it now; (WAIT, []) queued; (REFUSE, reasons)."""
        if self._queue:  # others wait: it goes after them (judged when its turn comes)
            self._queue.append((q, item, now))
            return WAIT, []
        verdict, reasons = self._judge(q, now, now)
        if verdict == WAIT:
            self._queue.append((q, item, now))
        return verdict, reasons

    def next(self, now: float) -> tuple[str, Any, list[Reason], float]:
        """The verdict on the oldest waiting command at `now`: (verdict, item, reasons, how long it waited [s]).
        GO takes it off the queue, with the waiting ones after it that pass now too (the newest of them is the
        one returned); REFUSE takes it off; (WAIT, None, [], 0) also when nothing waits."""
        if not self._queue:
            return WAIT, None, [], 0.0
        q, item, came = self._queue[0]
        verdict, reasons = self._judge(q, came, now)
        if verdict == WAIT:
            return verdict, item, reasons, now - came
        self._queue.popleft()
        if verdict == GO:
            while self._queue and not any(self.gate.split_violations(self._queue[0][0], now)):
                _, item, came = self._queue.popleft()
                self.skipped += 1
        return verdict, item, reasons, now - came

    def _judge(self, q: np.ndarray, came: float, now: float) -> tuple[str, list[Reason]]:
        never, early = self.gate.split_violations(q, now)
        if never:
            return REFUSE, never
        if not early:
            return GO, []
        due = self.gate.earliest(q, now)
        if due - came > self.max_wait:
            return REFUSE, [*early, Reason(Refusal.VELOCITY, f"it would wait {(due - came) * 1e3:.1f} ms for its "
                                                             f"turn (at most {self.max_wait * 1e3:.0f})")]
        return WAIT, []
