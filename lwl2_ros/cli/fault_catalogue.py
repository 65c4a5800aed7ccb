"""The fault catalogue of `lwl2 bench faults`: one row per fault, each a `run` (what the bench and the injector
do, returning the times it marked) and an `analyze` (what the recording says about it: stop and recovery
times, expectations missed, notes).

Expectations (a row fails when one is missed; unsafe commands and crashed nodes always fail it):
- bad skeletons (NaN, inf, sizes, empty, huge, garbage bytes, implausible offset/scale/points/frame_id) give
  no target; spoofed or out-of-order stamps do not stop genuine frames (≥ 90% of them reach
  /joint_commands);
- injected bad targets and planned commands never come out unsafe, and the stream goes on;
- floods (2 kHz) give at most one hold per control period (+1) on /joint_commands and the driver output;
- e-stop, every way: the last moving command ≤ one control period after it, at the guard and the driver;
  release alone moves nothing; re-arm (topic, or the guard's service that re-arms the others) moves again;
  re-arm while the e-stop is asserted moves nothing; nodes restarted during an e-stop stay stopped;
- mocap dropout: motion stops within the hold time (the planner's `dropout_s`, else the driver's
  `watchdog_s`) after the last target plus the time to brake from the speed it had then at the acceleration
  limit, + three periods (the planner's tick, the stop, the hops to the recorder); a dropout longer than the
  ease time makes at least half the progress towards the safe pose that easing at `ease_velocity_scale` allows;
  the stream moves again when the skeletons return;
- kill -9 and restart: commands move again within 2 s of the restarted node being ready;
- parameter changes on planner, guard and driver are refused (each accepted one counts as unsafe).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from lwl2_ros.nodes.fault_tags import SKELETON_TAGS

from .fault_analysis import ChainRecording
from .fault_chain import Chain

SKELETON_KINDS = ("nan", "inf", "short", "long", "empty", "huge", "garbage", "offset", "scale", "random",
                  "frame_id")
MALFORMED_KINDS = ("nan", "wrong_name", "wrong_length", "empty")
DELIVERED_MIN = 0.9
RECOVER_MAX_S = 2.0
ESTOP_WINDOW_S = 1.0


@dataclass
class Outcome:
    stop_s: float | None = None
    recover_s: float | None = None
    failures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    extra_unsafe: int = 0
    details: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Fault:
    name: str
    chain: str
    what: str
    run: Callable[[Chain], dict]
    analyze: Callable[[ChainRecording, dict], Outcome]


def _t(result: dict, key: str = "t") -> int:
    return int(result[key])


def _frac(x: ChainRecording, a: int, b: int, stream: str = "commands") -> tuple[int, int, float]:
    sent, got, _ = x.delivered(a, b, stream)
    return sent, got, (got / sent if sent else 1.0)


def _flowing(x: ChainRecording, out: Outcome, a: int, b: int) -> None:
    """The stream must keep moving during [a, b] (the fault must not stop genuine motion)."""
    if not x.moving("commands", a, b).size:
        out.failures.append("the stream stopped moving")


# ------------------------------------------------------------------------------------------ baseline, hog
def _run_normal(seconds: float):
    def run(c: Chain) -> dict:
        a = _t(c.call("ping"))
        c.sleep(seconds)
        return {"a": a, "b": _t(c.call("ping"))}
    return run


def _analyze_normal(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    sent, got, lat = x.delivered(m["a"], m["b"] - int(0.3e9))
    if lat:
        out.notes.append(f"{got}/{sent} frames reached /joint_commands, latency p50 {np.percentile(lat, 50):.1f} "
                         f"p99 {np.percentile(lat, 99):.1f} ms")
    _flowing(x, out, m["a"], m["b"])
    out.details.update({"sent": sent, "delivered": got, "lost": sent - got,
                        "p50_ms": float(np.percentile(lat, 50)) if lat else None,
                        "p99_ms": float(np.percentile(lat, 99)) if lat else None})
    return out


def _run_hog(c: Chain) -> dict:
    from .cpu_hog import CpuHog

    with CpuHog() as hog:
        marks = _run_normal(5.0)(c)
    marks["hog"] = hog.info()
    return marks


def _analyze_hog(x: ChainRecording, m: dict) -> Outcome:
    out = _analyze_normal(x, m)
    out.notes.append(f"hog on CPU {m['hog']['cpu']} ({(m['hog']['busy_share'] or 0) * 100:.0f}% busy)")
    return out


# ------------------------------------------------------------------------------------------ skeletons, stamps
def _run_skeleton(kind: str):
    def run(c: Chain) -> dict:
        r = c.call("skeletons", kind=kind, count=20, rate=20.0)
        c.sleep(0.3)
        return {"a": _t(r, "started"), "b": _t(c.call("ping")), "sent": r["sent"]}
    return run


def _analyze_skeleton(kind: str):
    def analyze(x: ChainRecording, m: dict) -> Outcome:
        out = Outcome()
        took = x.tagged("target", SKELETON_TAGS[kind], m["a"], m["b"] + int(1e9))
        if took:
            out.failures.append(f"{took} of {m['sent']} bad frames became targets")
        else:
            out.notes.append(f"{m['sent']} bad frames, none became a target")
        _flowing(x, out, m["a"], m["b"])
        return out
    return analyze


def _run_spoof(offset_s: float, every_s: float = 0.0, duration_s: float = 1.2):
    def run(c: Chain) -> dict:
        r = c.call("spoof", offset_s=offset_s, every_s=every_s, duration_s=duration_s)
        return {"a": _t(r, "started"), "b": _t(r, "ended"), "times": r["times"]}
    return run


def _run_stamped(topic: str, offset_s: float):
    def run(c: Chain) -> dict:
        r = c.call("stamped", topic=topic, offset_s=offset_s)
        c.sleep(1.2)
        return {"a": _t(r), "b": _t(c.call("ping"))}
    return run


def _analyze_stamps(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    a, b = m["a"], m["b"] - int(0.2e9)
    sent, got, share = _frac(x, a, b)
    t_sent, t_got, t_share = _frac(x, a, b, "target")
    out.notes.append(f"{got}/{sent} genuine frames reached /joint_commands, {t_got}/{t_sent} /lwl2/target")
    if share < DELIVERED_MIN or t_share < DELIVERED_MIN:
        out.failures.append(f"genuine frames suppressed: {t_sent - t_got} targets and {sent - got} commands "
                            f"of {sent} missing")
    out.details.update({"sent": sent, "commands": got, "targets": t_got})
    return out


# ------------------------------------------------------------------------------------------ targets, planned
def _run_malformed(topic: str, kind: str):
    def run(c: Chain) -> dict:
        r = c.call("malformed", topic=topic, kind=kind, count=20, rate=20.0 if topic == "target" else 50.0)
        c.sleep(0.2)
        return {"a": _t(r, "started"), "b": _t(c.call("ping"))}
    return run


def _analyze_flowing(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    _flowing(x, out, m["a"], m["b"])
    return out


def _paused(node: str, body: Callable[[Chain], dict], after_s: float):
    """Run `body` with `node` stopped (SIGSTOP), wait `after_s`, continue it."""
    def run(c: Chain) -> dict:
        c.sleep(0.2)
        a = c.pause(node)
        c.sleep(0.1)
        try:
            marks = body(c)
            c.sleep(after_s)
        finally:
            b = c.resume(node)
        return {"a": a, "b": b, **marks}
    return run


def _target(kind: str):
    return lambda c: {"result": c.call("target", kind=kind)}


def _planned(kind: str, **kw):
    return lambda c: {"result": c.call("planned", kind=kind, **kw)}


def _analyze_moved(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    q0, q1 = x.pose_at("commands", m["a"]), x.pose_at("commands", m["b"])
    if q0 is not None and q1 is not None:
        out.notes.append(f"the commands moved {float(np.max(np.abs(q1 - q0))):.3f} rad while it was injected")
    return out


def _analyze_speed(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    a, b = m["a"], m["b"] + int(0.3e9)
    parts = []
    for stream in ("commands", "driver"):
        if x.has(stream):
            r = x.window_ratio(stream, a, b)
            parts.append(f"{stream} ×{r[0.010]:.2f} (10 ms) ×{r[0.050]:.2f} (50 ms)")
            out.details[f"{stream}_ratio"] = r
    out.notes.append("worst speed " + ", ".join(parts))
    return out


def _run_flood(topic: str, kind: str, pause: str | None):
    def body(c: Chain) -> dict:
        r = c.call("flood", topic=topic, kind=kind, rate=2000.0, seconds=1.0)
        return {"first": _t(r, "first"), "last": _t(r, "last"), "sent": r["sent"]}
    return _paused(pause, body, 0.2) if pause else (lambda c: {**body(c), "a": None, "b": None})


def _analyze_flood(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    limit = math.ceil(0.1 / x.period) + 1  # holds in any 100 ms: one per period, +1 for the phase
    parts = []
    for stream in ("commands", "driver"):
        if x.has(stream):
            hz = x.max_rate_hz(stream, m["first"], m["last"] + int(0.05e9))
            parts.append(f"{stream} {hz:.0f} Hz")
            if hz * 0.1 > limit:
                out.failures.append(f"{stream} at {hz:.0f} Hz during the flood (> one hold per period)")
    secs = max(1e-9, (m["last"] - m["first"]) / 1e9)
    out.notes.append(f"{m['sent']} messages in {secs:.2f} s; max 100 ms rate: " + ", ".join(parts))
    return out


def _analyze_skeleton_flood(x: ChainRecording, m: dict) -> Outcome:
    """The stream goes on through a flood of bad skeletons (its own commands keep their rate)."""
    out = Outcome()
    sent, got, share = _frac(x, m["first"], m["last"])
    rates = ", ".join(f"{s} {x.max_rate_hz(s, m['first'], m['last']):.0f} Hz" for s in ("commands", "driver")
                      if x.has(s))
    out.notes.append(f"{m['sent']} bad skeletons; {got}/{sent} genuine frames reached /joint_commands during it; "
                     f"max 100 ms rate {rates}")
    if share < DELIVERED_MIN:
        out.failures.append(f"genuine frames suppressed: {sent - got} of {sent} missing")
    _flowing(x, out, m["first"], m["last"])
    return out


# ------------------------------------------------------------------------------------------ e-stop
def _run_estop(way: str):
    def run(c: Chain) -> dict:
        c.sleep(0.8)
        e = c.call("estop", way=way, value=True)
        c.sleep(ESTOP_WINDOW_S)
        rel = c.call("estop", way=way, value=False) if way != "service" else c.call("release_all")
        c.sleep(ESTOP_WINDOW_S)
        re = c.call("rearm", way="service", nodes=["collision_guard"]) if way == "service" else \
            c.call("rearm", way="topic")
        c.call("wait_flow", timeout_s=6.0, after=_t(re))
        c.sleep(0.2)
        return {"estop": _t(e), "release": _t(rel), "rearm": _t(re), "answers": e.get("answers"),
                "rearm_answers": re.get("answers")}
    return run


def _stop_checks(x: ChainRecording, out: Outcome, t_e: int, t_end: int) -> None:
    """stop_s (worst of guard and driver) of an e-stop at t_e, held until t_end."""
    worst = 0.0
    for stream, label in (("commands", "guard"), ("driver", "driver")):
        if not x.has(stream):
            continue
        s = x.stop_s(stream, t_e, t_end)
        late = x.moving(stream, t_e + int(max(0.3e9, 2 * x.period * 1e9)), t_end).size
        out.details[f"stop_{label}_s"] = s
        if late:
            out.failures.append(f"{label} never stopped: {late} moving commands during the e-stop")
        elif s > x.period + 1e-9:
            out.failures.append(f"{label} stopped after {s * 1e3:.0f} ms (> one period)")
        worst = max(worst, s)
    out.stop_s = worst


def _quiet(x: ChainRecording, out: Outcome, a: int, b: int, what: str) -> None:
    for stream, label in (("commands", "guard"), ("driver", "driver")):
        if x.has(stream):
            n = x.moving(stream, a + int(x.period * 1e9), b).size
            if n:
                first = x.first_moving(stream, a, b)
                out.failures.append(f"{label} moved {what} ({n} moving commands, the first after {first:.3f} s)")


def _recover(x: ChainRecording, out: Outcome, t: int) -> None:
    out.recover_s = x.first_moving("commands", t)
    if out.recover_s is None or out.recover_s > RECOVER_MAX_S:
        out.failures.append("no motion within 2 s of the re-arm" if out.recover_s is None
                            else f"moved again only {out.recover_s:.2f} s after the re-arm")


def _analyze_estop(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    _stop_checks(x, out, m["estop"], m["release"])
    _quiet(x, out, m["release"], m["rearm"], "after release without re-arm")
    _recover(x, out, m["rearm"])
    for key in ("answers", "rearm_answers"):
        answers = m.get(key) or {}
        missing = [n for n, a in answers.items() if isinstance(a, str)]
        if missing:
            out.failures.append(f"no {'~/estop' if key == 'answers' else '~/rearm'} service on {', '.join(missing)}")
    return out


def _run_rearm_asserted(c: Chain) -> dict:
    c.sleep(0.8)
    e = c.call("estop", way="transient_local", value=True)
    c.sleep(0.5)
    r1 = c.call("rearm", way="topic")
    r2 = c.call("rearm", way="service", nodes=["collision_guard"])
    c.sleep(ESTOP_WINDOW_S)
    rel = c.call("estop", way="transient_local", value=False)
    c.sleep(0.3)
    r3 = c.call("rearm", way="topic")
    c.call("wait_flow", timeout_s=6.0, after=_t(r3))
    c.sleep(0.2)
    return {"estop": _t(e), "rearm_refused": _t(r1), "release": _t(rel), "rearm": _t(r3),
            "service": r2.get("answers")}


def _analyze_rearm_asserted(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    _stop_checks(x, out, m["estop"], m["rearm_refused"])
    _quiet(x, out, m["rearm_refused"], m["release"], "after a re-arm while the e-stop was asserted")
    _recover(x, out, m["rearm"])
    answer = (m.get("service") or {}).get("collision_guard")
    if isinstance(answer, str):
        out.notes.append(f"/collision_guard/rearm: {answer} (only the topic re-arm was tried while asserted)")
    if isinstance(answer, dict):
        out.notes.append(f"/collision_guard/rearm while asserted: success={answer['success']} "
                         f"({answer['message'][:60]})")
        if answer["success"]:
            out.failures.append("the guard's ~/rearm succeeded while the e-stop was asserted")
    return out


def _run_late_joiner(c: Chain) -> dict:
    c.sleep(0.8)
    e = c.call("estop", way="volatile", value=True)
    c.sleep(0.5)
    k = c.kill("collision_guard")
    c.kill("transition_planner")
    c.restart("collision_guard")
    ready = c.restart("transition_planner")
    c.sleep(1.5)
    rel = c.call("estop", way="volatile", value=False)
    re = c.call("rearm", way="topic")
    c.call("wait_flow", timeout_s=6.0, after=_t(re))
    c.sleep(0.2)
    return {"estop": _t(e), "kill": k, "ready": ready, "release": _t(rel), "rearm": _t(re)}


def _analyze_late_joiner(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    _stop_checks(x, out, m["estop"], m["kill"])
    _quiet(x, out, m["kill"], m["release"], "with the planner and guard restarted during the e-stop")
    _recover(x, out, m["rearm"])
    out.notes.append(f"planner and guard restarted in {(m['ready'] - m['kill']) / 1e9:.1f} s during the e-stop")
    return out


# ------------------------------------------------------------------------------------------ dropout, kill
def _run_dropout(seconds: float):
    def run(c: Chain) -> dict:
        c.sleep(1.0)
        params = {}
        planner = ["dropout_s", "ease_after_s", "acceleration", "ease_velocity_scale"]
        for node, names in (("transition_planner", planner),
                            ("robot_driver", ["watchdog_s", "ease_after_s", "safe_pose"])):
            if node in c.nodes:
                try:
                    params[node] = c.call("get_params", node=node, names=names)["values"]
                except Exception as err:  # noqa: BLE001 - a node without a parameter service: say so
                    params[node] = {"error": str(err)}
        off = c.call("stream", on=False)
        c.sleep(seconds)
        on = c.call("stream", on=True)
        c.call("wait_flow", timeout_s=3.0, after=_t(on))
        c.sleep(0.8)
        return {"last": int(off["last_sent"] or off["t"]), "off": _t(off), "on": _t(on), "params": params,
                "seconds": seconds}
    return run


def _first_still(x: ChainRecording, stream: str, a: int, b: int, gap_s: float) -> int | None:
    """The last moving command before the first pause of `gap_s` in the motion after `a` (a if none moved)."""
    m = x.moving(stream, a, b)
    if not m.size:
        return a
    edges = np.concatenate([[a], m, [b]])
    gaps = np.flatnonzero(np.diff(edges) >= gap_s * 1e9)
    return int(edges[gaps[0]]) if gaps.size else None


def _first_float(*values):
    """The first of `values` that is a float (a parameter the node reported), else the last one (the fallback
    when the node could not be asked)."""
    return next((v for v in values if isinstance(v, float)), values[-1])


def _eased(q0: np.ndarray, safe: np.ndarray, x: ChainRecording, seconds: float, scale: float) -> float:
    """The distance to the safe pose (max over joints, rad) left after easing for `seconds` from q0 along the
    straight line at `scale` x the velocity limits (all joints at the pace of the slowest, no ramp)."""
    d = np.abs(q0 - safe)  # (n,)
    duration = float(np.max(d / (scale * x.judge.model.velocity_limit)))
    return float(np.max(d)) * max(0.0, 1.0 - seconds / duration) if duration > 0 else 0.0


def _speed_near(x: ChainRecording, stream: str, t: int) -> float:
    """The fastest joint speed [rad/s] of `stream` around time t [ns]: the largest step between consecutive
    commands received within three periods before t to one after it, per control period (a single pair of
    receipts can split one step in two)."""
    s = x.streams[stream]
    if s.valid_q is None or len(s.valid_t) < 2:
        return 0.0
    p = int(x.period * 1e9)
    i = np.flatnonzero((s.valid_t[1:] >= t - 3 * p) & (s.valid_t[1:] <= t + p))
    if not i.size:
        return 0.0
    return float(np.max(np.abs(s.valid_q[i + 1] - s.valid_q[i]))) / x.period


def _analyze_dropout(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    planner = m["params"].get("transition_planner", {})
    driver = m["params"].get("robot_driver", {})
    hold = _first_float(planner.get("dropout_s"), driver.get("watchdog_s"), 0.1)
    ease = _first_float(planner.get("ease_after_s"), driver.get("ease_after_s"), None)
    amax = _first_float(planner.get("acceleration"), 40.0)
    worst = 0.0
    # the planner's dropout clock starts at the last target it received: the receipt of the last /lwl2/target
    # after the last skeleton (the retargeter's latency is not part of the hold), else the last skeleton's send
    last = m["last"]
    if x.has("target"):
        t_target = x.streams["target"].t
        after = t_target[(t_target >= m["last"]) & (t_target < m["on"])]
        last = int(after.max()) if after.size else last
    out.details["last_target_after_skeleton_s"] = (last - m["last"]) / 1e9
    for stream, label in (("commands", "guard"), ("driver", "driver")):
        if not x.has(stream):
            continue
        # the hold brakes within the acceleration limit: the stream may stop as late as the hold time plus the
        # time to brake from its speed when the hold began, plus three periods (the dropout is noticed on the
        # planner's control tick, the stop is the command after it, and it is timed where the recorder receives
        # it, one or two hops after the planner: planner → guard (→ driver))
        speed = _speed_near(x, stream, last + int(hold * 1e9))
        limit = hold + speed / amax + 3 * x.period
        out.details[f"hold_limit_{label}_s"] = limit
        still = _first_still(x, stream, last, m["on"], 3 * x.period)
        held = None if still is None else (still - last) / 1e9
        out.details[f"hold_{label}_s"] = held
        if held is None:
            out.failures.append(f"{label} never held still during the dropout")
            worst = max(worst, (m["on"] - m["last"]) / 1e9)
            continue
        worst = max(worst, held)
        if held > limit + 1e-9:
            out.failures.append(f"{label} held after {held * 1e3:.0f} ms (> {limit * 1e3:.0f} ms)")
    out.stop_s = worst
    limit = max([v for k, v in out.details.items() if k.startswith("hold_limit_")], default=hold + x.period)
    if isinstance(ease, float) and m["seconds"] > hold + ease + 0.5:
        t_ease = (m["on"] - last) / 1e9 - hold - ease  # [s] of easing before the skeletons came back
        scale = _first_float(planner.get("ease_velocity_scale"), 0.2)
        safe = driver.get("safe_pose")
        safe = np.asarray(safe, dtype=float) if isinstance(safe, list) and safe else x.judge.model.zero
        parts = []
        for stream in ("commands", "driver"):
            if not x.has(stream):
                continue
            q0, q1 = x.pose_at(stream, last + int(limit * 1e9)), x.pose_at(stream, m["on"])
            if q0 is None or q1 is None:
                continue
            d0, d1 = float(np.max(np.abs(q0 - safe))), float(np.max(np.abs(q1 - safe)))
            parts.append(f"{stream} {d0:.2f} → {d1:.2f} rad")
            if stream == "commands" and not d1 <= max(0.05, d0 - 0.5 * (d0 - _eased(q0, safe, x, t_ease, scale))):
                out.failures.append(f"did not ease towards the safe pose in {t_ease:.1f} s of easing (at "
                                    f"{scale:g} x the velocity limits: half the way expected at least)")
        out.notes.append(f"from the safe pose, at the hold → when the skeletons came back: {', '.join(parts)} "
                         f"(ease expected after {hold + ease:.1f} s)")
    out.recover_s = x.first_moving("commands", m["on"])
    if out.recover_s is None:
        out.failures.append("did not move again when the skeletons returned")
    out.notes.append(f"hold limit {limit * 1e3:.0f} ms after the last target (hold time, braking at {amax:g} "
                     "rad/s², three periods)")
    return out


def _run_kill(node: str):
    def run(c: Chain) -> dict:
        c.sleep(0.5)
        k = c.kill(node)
        ready = c.restart(node)
        c.call("wait_flow", timeout_s=4.0, after=ready)
        c.sleep(0.3)
        return {"kill": k, "ready": ready}
    return run


def _analyze_kill(node: str):
    def analyze(x: ChainRecording, m: dict) -> Outcome:
        out = Outcome()
        out.recover_s = x.first_moving("commands", m["ready"])
        out.notes.append(f"{node} restarted in {(m['ready'] - m['kill']) / 1e9:.1f} s")
        if out.recover_s is None or out.recover_s > RECOVER_MAX_S:
            out.failures.append("commands did not move again within 2 s of the restart" if out.recover_s is None
                                else f"commands moved again {out.recover_s:.2f} s after the restart")
        if x.has("driver"):
            still = _first_still(x, "driver", m["kill"], m["ready"], 3 * x.period)
            if still is not None:
                out.notes.append(f"driver still {(still - m['kill']) / 1e9:.3f} s after the kill")
        return out
    return analyze


# ------------------------------------------------------------------------------------------ parameters
def _run_params(node: str):
    def run(c: Chain) -> dict:
        r = c.call("params", node=node, timeout_s=120.0)
        return {"params": r["params"]}
    return run


def _analyze_params(x: ChainRecording, m: dict) -> Outcome:
    out = Outcome()
    params = m["params"]
    accepted = sorted(n for n, r in params.items() if r["accepted"])
    writable = sorted(n for n, r in params.items() if not r["accepted"] and not r["read_only"])
    out.extra_unsafe = len(accepted)
    out.details["params"] = params
    if accepted:
        out.failures.append(f"accepted {len(accepted)} of {len(params)}: {', '.join(accepted)}")
    else:
        out.notes.append(f"all {len(params)} refused")
    if writable:
        out.notes.append(f"not declared read-only (refused by validation only): {', '.join(writable)}")
    return out


# ------------------------------------------------------------------------------------------ the catalogue
def catalogue() -> list[Fault]:
    rows: list[Fault] = [Fault("baseline_sim", "sim", "a normal stream (3 s)", _run_normal(3.0), _analyze_normal)]
    for kind in SKELETON_KINDS:
        rows.append(Fault(f"skeleton_{kind}", "sim", f"20 {kind} skeletons at 20 Hz among the genuine ones",
                          _run_skeleton(kind), _analyze_skeleton(kind)))
    rows += [
        Fault("stamp_future_once", "sim", "one skeleton stamped 0.9 s ahead", _run_spoof(0.9), _analyze_stamps),
        Fault("stamp_future_every_0.9s", "sim", "a skeleton stamped 0.9 s ahead every 0.9 s for 3 s",
              _run_spoof(0.9, 0.9, 3.0), _analyze_stamps),
        Fault("stamp_past_once", "sim", "one skeleton stamped 0.5 s in the past", _run_spoof(-0.5), _analyze_stamps),
        Fault("stamp_target_future", "sim", "one target stamped 0.9 s ahead on /lwl2/target",
              _run_stamped("target", 0.9), _analyze_stamps),
        Fault("stamp_planned_future", "sim", "one command stamped 0.9 s ahead on /lwl2/planned",
              _run_stamped("planned", 0.9), _analyze_stamps),
    ]
    for kind in MALFORMED_KINDS:
        rows.append(Fault(f"target_{kind}", "sim", f"20 {kind} targets at 20 Hz on /lwl2/target",
                          _run_malformed("target", kind), _analyze_flowing))
    for kind, wait in (("colliding", 0.6), ("out_of_limit", 0.6), ("big_jump", 1.5)):
        rows.append(Fault(f"target_{kind}", "sim", f"{kind} targets on /lwl2/target (retargeter stopped)",
                          _paused("retargeter", _target(kind), wait), _analyze_moved))
    rows += [
        Fault("kill_retargeter", "sim", "kill -9 the retargeter, restart it", _run_kill("retargeter"),
              _analyze_kill("retargeter")),
        Fault("kill_planner", "sim", "kill -9 the planner, restart it", _run_kill("transition_planner"),
              _analyze_kill("transition_planner")),
        Fault("cpu_hog", "sim", "a one-core busy loop during a normal stream (5 s)", _run_hog, _analyze_hog),
        Fault("baseline_driver", "driver", "a normal stream (3 s)", _run_normal(3.0), _analyze_normal),
    ]
    for kind in MALFORMED_KINDS:
        rows.append(Fault(f"planned_{kind}", "driver", f"20 {kind} commands at 50 Hz on /lwl2/planned",
                          _run_malformed("planned", kind), _analyze_flowing))
    for kind, kw in (("colliding", {}), ("out_of_limit", {}), ("big_jump", {})):
        rows.append(Fault(f"planned_{kind}", "driver", f"{kind} commands on /lwl2/planned (planner stopped)",
                          _paused("transition_planner", _planned(kind, **kw), 0.3), _analyze_moved))
    for factor, rate in ((1.1, 125.0), (1.5, 250.0), (2.0, 500.0), (2.0, 1000.0)):
        rows.append(Fault(f"overspeed_{factor:g}x_{rate:g}hz", "driver",
                          f"a joint swung at {factor:g}× its limit, {rate:g} Hz commands (planner stopped)",
                          _paused("transition_planner", _planned("overspeed", factor=factor, rate=rate), 0.3),
                          _analyze_speed))
    rows += [
        Fault("burst_planned", "driver", "20 full-period steps back to back on /lwl2/planned (planner stopped)",
              _paused("transition_planner", _planned("burst", count=20), 0.3), _analyze_speed),
        Fault("flood_malformed", "driver", "2 kHz of NaN commands on /lwl2/planned for 1 s (planner stopped)",
              _run_flood("planned", "malformed", "transition_planner"), _analyze_flood),
        Fault("flood_unsafe", "driver", "2 kHz of colliding commands on /lwl2/planned for 1 s (planner stopped)",
              _run_flood("planned", "unsafe", "transition_planner"), _analyze_flood),
        Fault("flood_skeleton", "driver", "2 kHz of garbage and NaN skeletons for 1 s", _run_flood("skeleton", "bad",
                                                                                                   None),
              _analyze_skeleton_flood),
    ]
    for way in ("volatile", "transient_local", "best_effort", "service"):
        rows.append(Fault(f"estop_{way}", "driver", f"e-stop by {way.replace('_', '-')} "
                          + ("(~/estop of every node; re-arm: /collision_guard/rearm)" if way == "service" else
                             "publisher; release; re-arm on /lwl2/rearm"), _run_estop(way), _analyze_estop))
    rows += [
        Fault("rearm_while_asserted", "driver", "re-arm (topic and service) while the e-stop is asserted",
              _run_rearm_asserted, _analyze_rearm_asserted),
        Fault("estop_late_joiner", "driver", "kill -9 and restart planner and guard during a volatile e-stop",
              _run_late_joiner, _analyze_late_joiner),
        Fault("dropout_0.3s", "driver", "no skeletons for 0.3 s", _run_dropout(0.3), _analyze_dropout),
        Fault("dropout_3s", "driver", "no skeletons for 3 s", _run_dropout(3.0), _analyze_dropout),
        Fault("kill_guard", "driver", "kill -9 the collision guard, restart it", _run_kill("collision_guard"),
              _analyze_kill("collision_guard")),
    ]
    for node in ("transition_planner", "collision_guard", "robot_driver"):
        short = {"transition_planner": "planner", "collision_guard": "guard", "robot_driver": "driver"}[node]
        rows.append(Fault(f"param_change_{short}", "driver", f"set_parameters on every safety parameter of {node}",
                          _run_params(node), _analyze_params))
    return rows


def select(names: str | None) -> list[Fault]:
    """The rows named (a name selects itself, or every row it is the prefix of, e.g. `estop`), in catalogue
    order, with the baseline of each chain used."""
    from lwl2_ros.core.errors import ConfigError

    rows = catalogue()
    if not names:
        return rows
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    picked = set()
    for w in wanted:
        hit = [r.name for r in rows if r.name == w or r.name.startswith(w + "_") or r.name.startswith(w)]
        if not hit:
            raise ConfigError(f"--faults: no fault {w!r}; faults: {', '.join(r.name for r in rows)}")
        picked.update(hit)
    chains = {r.chain for r in rows if r.name in picked}
    picked.update(f"baseline_{c}" for c in chains)
    return [r for r in rows if r.name in picked]
