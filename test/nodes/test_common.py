"""nodes/common.py helpers: the real-time velocity gate (StepGate, against its rule in numpy), freezing
start-up objects, and the parameters' cross-check over start-up overrides."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.nodes.common import StepGate

VMAX = np.array([1.0, 2.0])
PERIOD = 0.008
STEP = VMAX * PERIOD  # (2,) one period at full speed


def gate() -> StepGate:
    g = StepGate(("a", "b"), VMAX, PERIOD, max_periods=1.0)
    g.accept(np.zeros(2), 0.0)
    return g


def test_a_stream_at_the_control_rate_passes_and_a_big_step_does_not():
    g = gate()
    for k in range(1, 20):
        q = k * STEP
        assert g.violations(q, k * PERIOD) == []
        g.accept(q, k * PERIOD)
    assert g.violations(g.q + 1.5 * STEP, 20 * PERIOD)  # one and a half periods in one
    assert g.violations(g.q + 1.5 * STEP, 30 * PERIOD)  # after a pause: still at most max_periods


def test_commands_faster_than_the_control_rate_must_not_add_up():
    """Half-period steps every half period pass; full-period steps every half period (twice the velocity
    limit) are refused once they add up, though each alone is within one period's step."""
    g = gate()
    for k in range(1, 40):
        now, q = k * PERIOD / 2, k * STEP / 2
        assert g.violations(q, now) == [], k
        g.accept(q, now)
    g = gate()
    refused = []
    for k in range(1, 10):
        now, q = k * PERIOD / 2, k * STEP
        why = g.violations(q, now)
        if why:
            refused.append(k)
            assert "over several commands" in why[0]
            break
        g.accept(q, now)
    assert refused == [2]


def test_a_burst_after_a_pause_is_bounded():
    g = gate()
    t = 1.0  # a second later, commands arrive 1 ms apart, each a full step from the last
    total = np.zeros(2)
    accepted = 0
    for k in range(10):
        q = total + STEP
        if g.violations(q, t + k * 0.001):
            break
        g.accept(q, t + k * 0.001)
        total, accepted = q, accepted + 1
    assert accepted == 2  # at most two periods (plus the jitter allowance) in one burst
    assert np.all(total <= VMAX * (2 * PERIOD + g.jitter) + 1e-12)



def test_a_burst_refused_only_by_the_sum_passes_a_period_after_the_last_command():
    """`split_violations` tells a burst (bound 2 only) from a step too big (bound 1); the burst's command
    passes once the last accepted command has been in force for a period, a step too big never does."""
    g = gate()
    t = 1.0
    for k in range(2):  # after a pause, two full steps 1 ms apart: within bound (2)'s allowance
        g.accept((k + 1) * STEP, t + k * 0.001)
    third = 3 * STEP
    steps, bursts = g.split_violations(third, t + 0.002)
    assert steps == [] and bursts and all("over several commands" in b for b in bursts)
    in_force = t + 0.001 + PERIOD  # the second one has been in force for a period
    assert g.violations(third, in_force - 0.0005)  # not before (times only go forward: the gate trims)
    assert g.violations(third, in_force) == []
    steps, _ = g.split_violations(2 * STEP + 1.5 * STEP, in_force)
    assert steps and g.split_violations(2 * STEP + 1.5 * STEP, in_force + 1.0)[0]


def _reference_violations(g: StepGate, history: list, q: np.ndarray, now: float) -> list[str]:
    """The gate's rule in numpy (its earlier implementation): the float version must agree."""
    if g.q is None:
        return []
    dt = min(max(now - g.t, g.period), g.max_periods * g.period)
    limit = g.vmax * dt + g.tolerance
    step = np.abs(q - g.q)
    out = [f"velocity limit: {g.names[i]} moves {step[i]:.4f} rad, at most {limit[i]:.4f} in "
           f"{(now - g.t) * 1e3:.1f} ms" for i in np.flatnonzero(step > limit)]
    past = [h for h in history if h[0] <= now - g.period]
    t_ref, q_ref = past[-1] if past else history[0]
    if t_ref < g.t:
        window = g.vmax * (min(now - t_ref, 2 * g.period) + g.jitter) + g.tolerance
        moved = np.abs(q - q_ref)
        out += [f"velocity limit: {g.names[i]} moves {moved[i]:.4f} rad in {(now - t_ref) * 1e3:.1f} ms over "
                f"several commands, at most {window[i]:.4f}" for i in np.flatnonzero(moved > window)
                if step[i] <= limit[i]]
    return out


def test_the_float_gate_agrees_with_the_array_rule(rng):
    vmax = rng.uniform(1.0, 4.0, 13)
    g = StepGate(tuple(f"j{i}" for i in range(13)), vmax, PERIOD, max_periods=1.0)
    q, t, history, refused = np.zeros(13), 0.0, [], 0
    g.accept(q, t)
    history.append((t, q.copy()))
    for _ in range(3000):
        t += rng.choice([0.001, PERIOD / 2, PERIOD, 3 * PERIOD])
        cand = q + rng.uniform(-1.3, 1.3, 13) * vmax * PERIOD
        why = g.violations(cand, t)
        assert why == _reference_violations(g, history, cand, t)
        if why:
            refused += 1
        else:
            g.accept(cand, t)
            q = cand
            history.append((t, cand.copy()))
    assert 100 < refused < 2900
    assert g.violations(np.full(13, np.nan), t + PERIOD)  # NaN is never within a limit
    assert "joint values" in g.violations(np.zeros(12), t + PERIOD)[-1]  # nor a wrong length

def test_freeze_startup_objects_takes_the_live_objects_out_of_the_collector():
    import gc

    from lwl2_ros.nodes.common import freeze_startup_objects

    try:
        kept = [[i] for i in range(1000)]  # containers the collector would otherwise scan
        frozen = freeze_startup_objects()
        assert frozen >= 1000 and gc.get_freeze_count() == frozen
        scanned = {id(o) for o in gc.get_objects()}  # what a collection would look at: not the frozen ones
        assert not any(id(x) in scanned for x in kept)
    finally:
        gc.unfreeze()


def test_the_cross_check_sees_every_start_up_override_at_once(ros, tmp_path):
    from lwl2_ros.nodes.errors import NodeConfigError
    from lwl2_ros.nodes.recorder import Recorder

    # topics and types must agree in length: overriding both is fine (each alone against the other's
    # default would not be)
    rec = ros.make(Recorder, output=str(tmp_path / "a"), topics=["/x"], types=["std_msgs/msg/String"])
    assert rec.params["topics"] == ["/x"] and rec.params["types"] == ["std_msgs/msg/String"]
    rec.close()
    with pytest.raises(NodeConfigError, match=r"topics \(2\) and types \(1\)"):
        ros.make(Recorder, output=str(tmp_path / "b"), topics=["/x", "/y"], types=["std_msgs/msg/String"])


def test_reporter_puts_the_verdict_path_in_every_status_and_counts_notes_apart(ros, monkeypatch):
    """Every node's /diagnostics carries `verdict_path`; `note` (odd input used anyway) is counted apart from the
    refusals of `problem`."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node

    from lwl2_ros.core import native
    from lwl2_ros.nodes.common import DIAG_QOS, OK, Reporter

    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    node = ros.add(Node("reporting", context=ros.context))
    report = Reporter(node)
    pub_ok = ros.wait_matched(report.pub)
    assert pub_ok
    report.status(OK, "fine", {"frames": 3})
    report.problem("bad_frame", "refused")
    report.note("stamp", "odd but used")
    assert ros.spin_until(lambda: len(diags) == 3)
    for arr in diags:
        values = {kv.key: kv.value for kv in arr.status[0].values}
        assert values["verdict_path"] == native.verdict_path()
    assert report.counts == {"bad_frame": 1} and report.noted == {"stamp": 1}
    monkeypatch.setenv("LWL2_NATIVE", "0")
    assert Reporter(ros.add(Node("python_path", context=ros.context))).verdict_path == "python"
