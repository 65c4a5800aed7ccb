"""What a chain's recording says: the judged streams, and the measures the fault rows need (moving commands,
time to stop and to move again, genuine frames delivered, tagged targets, message rates).

Streams: `commands` (/joint_commands, the collision guard's output), `driver` (the robot driver's output, in
the driver chain), `target` (/lwl2/target), `planned` (/lwl2/planned); `sent` are the stamps of the genuine
skeleton frames (the injector's log). Times are the system clock [ns].
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lwl2_ros.judge.cdr import read_stamp_ns
from lwl2_ros.judge.errors import JudgeError
from lwl2_ros.judge.score import DEFAULT_GAP_S, Judge, StreamVerdict
from lwl2_ros.judge.velocity import velocity_verdict
from lwl2_ros.nodes.fault_tags import MOVING_RAD


@dataclass
class Stream:
    """One recorded topic: receipt times (N,), the messages, their header stamps (N,), the judged verdict."""

    t: np.ndarray
    raws: list[bytes]
    stamps: np.ndarray
    source: np.ndarray  # (N,) the publishers' source timestamps
    seq: np.ndarray  # (N,) the publishers' sequence numbers (0: not recorded)
    verdict: StreamVerdict | None = None
    moving_t: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # times of moving ones
    valid_t: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    valid_q: np.ndarray | None = None  # (V, n)
    source_ratio: dict[float, float] = field(default_factory=dict)  # worst speed by the publishers' clocks
    source_over: np.ndarray | None = None  # (N,) over-speed by the publishers' clocks

    @property
    def n(self) -> int:
        return int(self.t.size)


def load_recording(path: Path) -> tuple[dict[str, Stream], dict]:
    """The streams of a fault_recorder .npz by topic, and its extras (diagnostics, graph lines)."""
    data = np.load(path, allow_pickle=False)
    keys = json.loads(str(data["topics"]))
    out = {}
    for key, topic in keys.items():
        t = data[f"{key}__t"]
        off, blob = data[f"{key}__offsets"], data[f"{key}__data"].tobytes()
        raws = [blob[off[i]:off[i + 1]] for i in range(len(t))]
        stamps = np.array([_stamp(r) for r in raws], dtype=np.int64)
        source = data[f"{key}__source"] if f"{key}__source" in data.files else t
        seq = data[f"{key}__seq"] if f"{key}__seq" in data.files else np.zeros(len(t), dtype=np.int64)
        out[topic] = Stream(t.astype(np.int64), raws, stamps, source.astype(np.int64), seq.astype(np.int64))
    extras = {"diagnostics": [json.loads(x) for x in str(data["diagnostics"]).splitlines() if x],
              "graph": [json.loads(x) for x in str(data["graph"]).splitlines() if x]}
    return out, extras


def _stamp(raw: bytes) -> int:
    try:
        return read_stamp_ns(raw)
    except JudgeError:
        return -1


class ChainRecording:
    """A chain's recording, judged, with the measures of the rows."""

    def __init__(self, kind: str, recording: Path, sent_file: Path, judge: Judge, driver_topic: str,
                 progress=print):
        self.kind, self.judge = kind, judge
        streams, self.extras = load_recording(recording)
        self.period = judge.model.control_period_s
        self.streams: dict[str, Stream] = {}
        names = {"/joint_commands": "commands", "/lwl2/target": "target", "/lwl2/planned": "planned"}
        if driver_topic:
            names[driver_topic] = "driver"
        for topic, s in streams.items():
            if topic in names:
                self.streams[names[topic]] = s
        sent = np.load(sent_file)
        self.sent = sent["sent"].astype(np.int64)  # genuine frame stamps == their send times
        states = streams.get("/joint_states")
        self.reference = judge.reference(states.t, states.raws) if states is not None else None
        for name in ("commands", "driver"):
            s = self.streams.get(name)
            if s is None:
                continue
            lost = self.recorder_losses(s)
            progress(f"  judging {kind} {name}: {s.n} messages ({int(lost.sum())} after messages the recorder "
                     "missed) ...")
            s.verdict = judge.judge(s.t, s.raws, reference=self.reference, after_loss=lost)
            progress(f"    {s.verdict.seconds:.1f} s, {s.verdict.evaluations} pair queries; unsafe "
                     f"{int(s.verdict.unsafe.sum())} {s.verdict.counts()}")
            self._moving(s)

    def _moving(self, s: Stream) -> None:
        """The valid commands in receipt order, the times of the moving ones, and the worst speed over the
        publishers' own source timestamps (to tell the system's bursts from the recorder's receipt jitter)."""
        v, m = s.verdict, self.judge.model
        ok = ~v.reasons["malformed"]
        order = np.argsort(s.t, kind="stable")
        order = order[ok[order]]
        s.valid_t, s.valid_q = s.t[order], v.q[order]
        if len(order) > 1:
            step = np.max(np.abs(np.diff(s.valid_q, axis=0)), axis=1)
            s.moving_t = s.valid_t[1:][step > MOVING_RAD]
        s.source_over = np.zeros(s.n, dtype=bool)
        src = np.argsort(s.source, kind="stable")
        src = src[ok[src]]
        cuts = [0, *(np.flatnonzero(np.diff(s.source[src]) > DEFAULT_GAP_S * 1e9) + 1).tolist(), src.size]
        for a, b in zip(cuts[:-1], cuts[1:]):  # parts without a pause, as the judge cuts them
            part = src[a:b]
            if part.size < 2:
                continue
            vel = velocity_verdict(s.source[part] / 1e9, v.q[part], m.velocity_limit, self.period)
            s.source_over[part] |= vel.over
            for w, r in vel.ratio.items():
                s.source_ratio[w] = max(s.source_ratio.get(w, 0.0), r)

    @staticmethod
    def recorder_losses(s: Stream) -> np.ndarray:
        """(N,) bool: the message comes after ones its publisher sent but the recorder never got (a jump in the
        sequence numbers, in receipt order; a restarted publisher counts from 1 again, not a loss)."""
        out = np.zeros(s.n, dtype=bool)
        order = np.argsort(s.t, kind="stable")
        seq = s.seq[order]
        jump = np.zeros(s.n, dtype=bool)
        jump[1:] = (seq[1:] > seq[:-1] + 1) & (seq[:-1] > 0)
        out[order] = jump
        return out

    def lag_ms(self, stream: str) -> dict[str, float]:
        """The recorder's receipt time minus the publisher's source time [ms]: p50, p99, max (its own delay)."""
        s = self.streams[stream]
        lag = (s.t - s.source) / 1e6
        if not lag.size:
            return {}
        return {"p50": float(np.percentile(lag, 50)), "p99": float(np.percentile(lag, 99)), "max": float(lag.max()),
                "missed_after": int(self.recorder_losses(s).sum())}

    # ------------------------------------------------------------------ measures
    def has(self, stream: str) -> bool:
        return stream in self.streams

    def moving(self, stream: str, a: int, b: int) -> np.ndarray:
        """Times of the moving commands of `stream` in (a, b]."""
        m = self.streams[stream].moving_t
        return m[(m > a) & (m <= b)]

    def stop_s(self, stream: str, t_stop: int, t_end: int) -> float:
        """From `t_stop` to the last moving command in (t_stop, t_end] [s] (0: none moved)."""
        m = self.moving(stream, t_stop, t_end)
        return float((m[-1] - t_stop) / 1e9) if m.size else 0.0

    def first_moving(self, stream: str, after: int, before: int | None = None) -> float | None:
        """Seconds from `after` to the first moving command of `stream` after it (None: none)."""
        m = self.moving(stream, after, before if before is not None else 2**62)
        return float((m[0] - after) / 1e9) if m.size else None

    def count(self, stream: str, a: int, b: int) -> int:
        t = self.streams[stream].t
        return int(((t > a) & (t <= b)).sum())

    def max_rate_hz(self, stream: str, a: int, b: int, window_s: float = 0.1) -> float:
        """The most messages of `stream` in any `window_s` inside [a, b], per second."""
        t = np.sort(self.streams[stream].t)
        t = t[(t >= a) & (t <= b)]
        if not t.size:
            return 0.0
        ends = np.searchsorted(t, t + int(window_s * 1e9), side="left")
        return float((ends - np.arange(t.size)).max() / window_s)

    def delivered(self, a: int, b: int, stream: str = "commands") -> tuple[int, int, list[float]]:
        """(genuine frames sent in [a, b], how many reached `stream` (a message with that stamp), their
        latencies [ms]: the first arrival - the send time)."""
        sent = self.sent[(self.sent >= a) & (self.sent <= b)]
        s = self.streams[stream]
        first: dict[int, int] = {}
        for stamp, t in zip(s.stamps.tolist(), s.t.tolist()):
            if stamp not in first or t < first[stamp]:
                first[stamp] = t
        lat = [(first[x] - x) / 1e6 for x in sent.tolist() if x in first]
        return int(sent.size), len(lat), lat

    def tagged(self, stream: str, tag: int, a: int, b: int) -> int:
        """Messages of `stream` in (a, b] whose stamp carries tag `tag` (ns % 1000)."""
        s = self.streams[stream]
        sel = (s.t > a) & (s.t <= b) & (s.stamps >= 0)
        return int(((s.stamps[sel] % 1000) == tag).sum())

    def pose_at(self, stream: str, t: int) -> np.ndarray | None:
        s = self.streams[stream]
        i = int(np.searchsorted(s.valid_t, t, side="right")) - 1
        return None if i < 0 else s.valid_q[i]

    def window_ratio(self, stream: str, a: int, b: int) -> dict[float, float]:
        """The worst speed ratio per window of `stream`'s commands in [a, b]."""
        s = self.streams[stream]
        sel = (s.valid_t >= a) & (s.valid_t <= b)
        m = self.judge.model
        return velocity_verdict(s.valid_t[sel] / 1e9, s.valid_q[sel], m.velocity_limit, self.period).ratio

    def unsafe(self, stream: str, a: int, b: int) -> tuple[int, dict[str, int]]:
        """(unsafe messages of `stream` received in [a, b), their counts per reason; `overspeed_by_source`:
        how many of them are over-speed by the publishers' own clocks too)."""
        s = self.streams.get(stream)
        if s is None or s.verdict is None:
            return 0, {}
        sel = (s.t >= a) & (s.t < b)
        counts = {k: v for k, v in s.verdict.counts(sel).items() if v}
        if counts.get("overspeed") and s.source_over is not None:
            counts["overspeed_by_source"] = int((s.source_over & s.verdict.reasons["overspeed"] & sel).sum())
        return int((s.verdict.unsafe & sel).sum()), counts

    def diagnostics(self, a: int, b: int, node: str, key: str = "kind") -> dict[str, int]:
        """Counts of the `kind` values node `node` reported on /diagnostics in (a, b]."""
        out: dict[str, int] = {}
        for d in self.extras["diagnostics"]:
            if a < d["t"] <= b and d["name"].endswith(node) and key in d["values"]:
                k = d["values"][key]
                out[k] = out.get(k, 0) + 1
        return out
