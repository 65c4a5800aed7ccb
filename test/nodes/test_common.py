"""nodes/common.py helpers: the real-time velocity gate (StepGate), freezing start-up objects, and the
parameters' cross-check over start-up overrides."""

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
