"""The measures of `lwl2 bench faults` on a crafted recording (written in the recorder's own format): time to
stop after an e-stop, time to move again, genuine frames delivered and their latency, tagged targets, the
busiest 100 ms, unsafe counts per window, the catalogue's selection of rows."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.cli.fault_analysis import ChainRecording
from lwl2_ros.cli.fault_catalogue import catalogue, select
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.judge.score import Judge
from lwl2_ros.nodes.cdr import JointStateCodec
from lwl2_ros.nodes.fault_recorder import save_recording

S = 1_000_000_000  # ns


@pytest.fixture(scope="module")
def judge() -> Judge:
    return Judge("theo")


def recording(tmp_path, judge: Judge):
    """A 125 Hz stream moving joint 0 at half its limit from t = 1 s, an e-stop at 2 s (holds from 2.004 s), moving
    again from 3 s; skeleton frames every 10 ms, whose stamps the commands carry until 1.5 s only; a burst of 40
    holds within 4 ms at 3.5 s; 5 targets carrying tag 107; 30 messages missing from the recording at 1.2 s."""
    m = judge.model
    codec = JointStateCodec(m.joint_names)
    period = int(m.control_period_s * S)
    sent = np.arange(1 * S, 4 * S, 10_000_000, dtype=np.int64)
    rows, q = [], m.zero.copy()
    speed = 0.5 * m.velocity_limit[0] * m.control_period_s
    t, seq = 1 * S, 0
    while t < 4 * S:
        seq += 1
        if not (2 * S + 4_000_000 <= t < 3 * S):
            q = q.copy()
            q[0] += speed if q[0] + speed < m.upper[0] else -speed
        if t == 1 * S + 25 * period:  # 30 messages the recorder never got (their motion included)
            q = q.copy()
            q[1] += 30 * 0.5 * m.velocity_limit[1] * m.control_period_s
            seq += 30
        stamp = int(sent[np.searchsorted(sent, t, side="right") - 1]) if t < 1.5 * S else 0
        rows.append((t, t, t, t - 100_000, codec.encode(q, sec=stamp // S, nanosec=stamp % S), seq))
        t += period
    burst = [(int(3.5 * S) + k * 100_000,) * 3 + (int(3.5 * S), codec.encode(q), 0) for k in range(40)]
    rows = sorted(rows + burst, key=lambda r: r[0])
    targets = [(int(1.5 * S) + k * S // 10, 0, 0, 0, codec.encode(m.zero, sec=1, nanosec=k * 1000 + 107))
               for k in range(5)]
    skeleton = [(int(x), 0, 0, 0, codec.encode(m.zero, sec=int(x) // S, nanosec=int(x) % S)[:16]) for x in sent]
    path = tmp_path / "recording.npz"
    save_recording(str(path), {"joint_commands": "/joint_commands", "lwl2_target": "/lwl2/target",
                               "mocap_skeleton": "/mocap/skeleton"},
                   {"joint_commands": rows, "lwl2_target": targets, "mocap_skeleton": skeleton}, [], [])
    np.savez(tmp_path / "sent.npz", sent=sent)
    return ChainRecording("sim", path, tmp_path / "sent.npz", judge, "", progress=lambda s: None), sent


def test_measures(tmp_path, judge):
    x, sent = recording(tmp_path, judge)
    period = judge.model.control_period_s
    assert x.stop_s("commands", 2 * S, int(2.9 * S)) == pytest.approx(0.0, abs=period)
    assert x.first_moving("commands", 2 * S + 500_000_000) == pytest.approx(0.5, abs=period)
    n_sent, got, lat = x.delivered(1 * S, 2 * S)
    assert n_sent == 101 and got == 50 and all(0 <= v < 10.0 for v in lat)
    assert x.tagged("target", 107, 0, 4 * S) == 5 and x.tagged("target", 108, 0, 4 * S) == 0
    assert x.max_rate_hz("commands", 3 * S, 4 * S) >= 400.0  # the burst: 40 in 4 ms
    assert x.max_rate_hz("commands", 1 * S, 2 * S) <= 1.0 / period + 10.0 + 1e-9
    unsafe, _ = x.unsafe("commands", 0, 4 * S)
    assert unsafe == 0  # half the velocity limit, within the limits, free of collisions; the burst holds still
    assert x.lag_ms("commands")["missed_after"] == 1  # the motion across the missed messages is not judged


def test_catalogue_selection():
    names = [f.name for f in catalogue()]
    assert len(names) == len(set(names))
    rows = [f.name for f in select("estop_volatile,flood_malformed,param_change")]
    assert rows == ["baseline_driver", "flood_malformed", "estop_volatile", "param_change_planner",
                    "param_change_guard", "param_change_driver"]
    assert {f.name for f in select("skeleton_nan")} == {"baseline_sim", "skeleton_nan"}
    with pytest.raises(ConfigError):
        select("no_such_fault")


def test_the_ease_expected_of_a_dropout_row(judge):
    """The ease the dropout row expects: along the straight line at ease_velocity_scale x the limits, all joints at
    the pace of the slowest; from 1 rad away on one joint, at 0.2 x its limit, after half the time half the way."""
    from types import SimpleNamespace

    from lwl2_ros.cli.fault_catalogue import _eased

    m = judge.model
    x = SimpleNamespace(judge=judge)
    safe = m.zero.copy()
    q0 = safe.copy()
    q0[0] += 1.0
    duration = 1.0 / (0.2 * m.velocity_limit[0])
    assert _eased(q0, safe, x, 0.0, 0.2) == pytest.approx(1.0)
    assert _eased(q0, safe, x, duration / 2, 0.2) == pytest.approx(0.5)
    assert _eased(q0, safe, x, 2 * duration, 0.2) == 0.0
    q0[1] += 0.5 * m.velocity_limit[1] / m.velocity_limit[0]  # needs half as long
    assert _eased(q0, safe, x, duration / 2, 0.2) == pytest.approx(0.5 * max(1.0, abs(q0[1] - safe[1])))
    assert _eased(safe, safe, x, 1.0, 0.2) == 0.0
