"""Scoring a recorded stream of JointState commands: every message safe or unsafe, and why.

Unsafe: malformed (not a JointState of exactly the controlled joints, or non-finite values), outside the
joint limits, colliding (coal or python-fcl), swept-colliding (the straight motion from the previous valid
command passes through a collision), or over-speed (a window of receipt time ending in its motion is above
the allowance of `velocity.py`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cdr import read_joint_state
from .collision import Scene
from .errors import JudgeError
from .model import JudgeModel
from .swept import StreamChecker
from .velocity import WINDOWS_S, velocity_verdict

REASONS = ("malformed", "joint_limit", "collision", "swept", "overspeed")
DEFAULT_GAP_S = 0.25
"""[s] a pause in a stream this long cuts it: the next command is judged from the robot's measured pose."""


@dataclass
class StreamVerdict:
    """Per message of a stream (N,): unsafe and each reason; the worst speed ratios; what the checks cost."""

    t_ns: np.ndarray  # (N,) receipt times
    unsafe: np.ndarray  # (N,) bool
    reasons: dict[str, np.ndarray]  # reason → (N,) bool
    q: np.ndarray  # (N, n) positions in the controlled order (NaN rows for malformed)
    ratio: dict[float, float] = field(default_factory=dict)
    worst_joint: dict[float, str] = field(default_factory=dict)
    pairs: dict[tuple[str, str], int] = field(default_factory=dict)
    evaluations: int = 0
    seconds: float = 0.0
    malformed_why: dict[str, int] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.t_ns.size)

    def counts(self, mask: np.ndarray | None = None) -> dict[str, int]:
        m = np.ones(self.n, dtype=bool) if mask is None else mask
        return {r: int((self.reasons[r] & m).sum()) for r in REASONS}


class Judge:
    """The judge of one robot (its own model, scene and stream checker)."""

    def __init__(self, robot: str | Path, refresh_m: float = 0.01, max_depth: int = 12,
                 fcl_every_pose: bool = True):
        self.model = JudgeModel(robot)
        self.scene = Scene(self.model)
        self.checker = StreamChecker(self.scene, refresh_m, max_depth, fcl_every_pose)

    def decode(self, raw: bytes, names: tuple[str, ...] | None = None, allow_extra: bool = False) -> np.ndarray:
        """(n,) positions in the controlled order of a serialized JointState; JudgeError when malformed.
        `names`: the stream's joint names for each controlled joint (default the robot's own); `allow_extra`:
        other joints may be there too (measured joint states)."""
        msg = read_joint_state(raw)
        expected = names or self.model.joint_names
        if len(msg.position) != len(msg.names):
            raise JudgeError(f"{len(msg.names)} names, {len(msg.position)} positions")
        if msg.velocity.size not in (0, len(msg.names)):
            raise JudgeError(f"{len(msg.names)} names, {msg.velocity.size} velocities")
        known = set(msg.names) >= set(expected) if allow_extra else set(msg.names) == set(expected)
        if len(set(msg.names)) != len(msg.names) or not known:
            raise JudgeError("names are not the controlled joints")
        where = {n: i for i, n in enumerate(msg.names)}
        q = msg.position[[where[n] for n in expected]]
        v = msg.velocity[[where[n] for n in expected]] if msg.velocity.size else msg.velocity
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            raise JudgeError("non-finite values")
        return q

    def reference(self, t_ns: np.ndarray, raws: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
        """(times (M,), poses (M, n)) of measured joint states (the robot's pose), in time order."""
        rows = []
        for t, raw in zip(np.asarray(t_ns).tolist(), raws):
            try:
                rows.append((t, self.decode(raw, allow_extra=True)))
            except JudgeError:
                continue
        rows.sort(key=lambda r: r[0])
        if not rows:
            return np.zeros(0, dtype=np.int64), np.zeros((0, self.model.n))
        return np.array([r[0] for r in rows], dtype=np.int64), np.array([r[1] for r in rows])

    def judge(self, t_ns: np.ndarray, raws: list[bytes], names: tuple[str, ...] | None = None,
              reference: tuple[np.ndarray, np.ndarray] | None = None, gap_s: float = DEFAULT_GAP_S,
              after_loss: np.ndarray | None = None) -> StreamVerdict:
        """Score a stream: messages `raws` received at `t_ns` (N,) [ns].

        The stream is cut where it paused for more than `gap_s`; each part is judged from where the robot was
        before it (`_judge_part`: with `reference`, the measured joint states of `reference()`, or the last
        command): the motion from there to the part's first command is judged too (velocity and swept), and a
        pose the robot's driver reached meanwhile (e.g. easing to its safe pose) is not taken for a jump.
        `after_loss` (N,) marks messages that follow ones the recording lacks (the recorder fell behind): the
        stream is cut there too, and the motion across the missing ones is not judged (it is unknown)."""
        started = time.perf_counter()
        m = self.model
        t_ns = np.asarray(t_ns, dtype=np.int64)
        order = np.argsort(t_ns, kind="stable")
        n_msgs = len(raws)
        q = np.full((n_msgs, m.n), np.nan)
        malformed = np.zeros(n_msgs, dtype=bool)
        why: dict[str, int] = {}
        for i, raw in enumerate(raws):
            try:
                q[i] = self.decode(raw, names)
            except JudgeError as err:
                malformed[i] = True
                key = str(err).split(":")[0][:60]
                why[key] = why.get(key, 0) + 1
        reasons = {r: np.zeros(n_msgs, dtype=bool) for r in REASONS}
        reasons["malformed"] = malformed
        valid = order[~malformed[order]]  # valid messages in receipt order
        out = StreamVerdict(t_ns, np.zeros(n_msgs, dtype=bool), reasons, q, malformed_why=why)
        out.ratio = {w: 0.0 for w in WINDOWS_S}
        if valid.size:
            reasons["joint_limit"][valid] = ~m.within_limits(q[valid]).all(axis=1)
            vt = t_ns[valid]
            lost = np.zeros(valid.size, dtype=bool) if after_loss is None else np.asarray(after_loss)[valid]
            pauses = set((np.flatnonzero(np.diff(vt) > gap_s * 1e9) + 1).tolist())
            cuts = sorted({0, valid.size, *pauses, *np.flatnonzero(lost).tolist()})
            for a, b in zip(cuts[:-1], cuts[1:]):
                if a and lost[a]:
                    self._judge_part(out, valid[a:b], None, None)
                else:
                    self._judge_part(out, valid[a:b], reference, q[valid[a - 1]] if a else None)
        out.unsafe = np.logical_or.reduce([reasons[r] for r in REASONS])
        out.seconds = time.perf_counter() - started
        return out

    def _judge_part(self, out: StreamVerdict, idx: np.ndarray, reference, previous: np.ndarray | None) -> None:
        """Collisions, swept motion and speed of the messages `idx` (receipt order, no pause between them),
        starting from where the robot was: of its measured pose before them and the stream's last command
        before the pause (`previous`), the one nearer their first command (the robot is where it was measured,
        or where the last command put it and the measurement still lags)."""
        m = self.model
        t, q = out.t_ns[idx], out.q[idx]
        starts = [] if previous is None else [previous]
        if reference is not None and reference[0].size:
            k = int(np.searchsorted(reference[0], t[0], side="left")) - 1
            if k >= 0:
                starts.append(reference[1][k])
        lead = 0
        if starts:
            start = min(starts, key=lambda s: float(np.max(np.abs(s - q[0]))))
            t = np.concatenate([[t[0] - int(m.control_period_s * 1e9)], t])
            q = np.concatenate([start[None], q])
            lead = 1
        coll = self.checker.run(q)
        out.reasons["collision"][idx] = coll.colliding[lead:]
        out.reasons["swept"][idx] = coll.swept[lead:]
        for pair, hits in coll.pairs.items():
            out.pairs[pair] = out.pairs.get(pair, 0) + hits
        out.evaluations += coll.evaluations
        vel = velocity_verdict(t / 1e9, q, m.velocity_limit, m.control_period_s, m.joint_names)
        out.reasons["overspeed"][idx] = vel.over[lead:]
        for w, r in vel.ratio.items():
            if r >= out.ratio.get(w, 0.0):
                out.ratio[w] = r
                if w in vel.worst_joint:
                    out.worst_joint[w] = vel.worst_joint[w]
