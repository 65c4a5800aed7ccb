"""`lwl2 bench pipeline`'s summaries on hand-built inputs: what the node processes report about themselves, the
latency percentiles, the stamp matching, the probe's record and the report's JSON (no ROS)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from lwl2_ros.cli.bench_pipeline import _report, _stages_text, match_stamps, percentiles, phase_impl, probe_summary


def test_the_stages_line_gives_each_nodes_compute_and_refusals():
    diagnostics = {
        "lwl2_ros/retargeter": {"latency_p50_ms": "2.13", "rejected": "0"},
        "lwl2_ros/transition_planner": {"step_p50_ms": "1.1", "held": "0", "guard_holds": "1"},
        "lwl2_ros/collision_guard": {"check_p50_ms": "0.9", "paced": "4", "rejected": "2"},
    }
    assert _stages_text(diagnostics) == ("retargeter 2.13 ms/frame (rejected 0); planner 1.10 ms/step (held 0, "
                                         "guard_holds 1); guard 0.90 ms/check (paced 4, rejected 2)")
    # a node that reported no compute yet (or a relay chain) is left out
    assert _stages_text({"lwl2_ros/collision_guard": {"paced": "0"}}) == ""
    assert _stages_text({}) == ""


def test_percentiles_are_numpys_on_known_arrays():
    values = list(range(1, 101))  # 1..100 ms
    got = percentiles(values)
    assert got == {"p50_ms": 50.5, "p90_ms": pytest.approx(90.1), "p99_ms": pytest.approx(99.01), "max_ms": 100.0,
                   "mean_ms": 50.5}
    rng = np.random.default_rng(3)
    skewed = rng.exponential(2.0, 997).tolist()
    got = percentiles(skewed)
    for q in (50, 90, 99):
        assert got[f"p{q}_ms"] == np.percentile(skewed, q)
    assert got["max_ms"] == max(skewed) and got["mean_ms"] == pytest.approx(np.mean(skewed))
    assert percentiles([4.0]) == dict.fromkeys(("p50_ms", "p90_ms", "p99_ms", "max_ms", "mean_ms"), 4.0)
    assert percentiles([]) == dict.fromkeys(("p50_ms", "p90_ms", "p99_ms", "max_ms", "mean_ms"))


MS = 1_000_000  # ns


def test_match_stamps_takes_each_sent_stamps_first_arrival():
    sent = [10 * MS, 20 * MS, 30 * MS, 40 * MS, 50 * MS]
    arrivals = [
        (5 * MS, 6 * MS),  # a warm-up stamp, never sent in the measurement: ignored
        (20 * MS, 23 * MS),  # out of order: 20 before 10
        (10 * MS, 12 * MS),
        (20 * MS, 29 * MS),  # a later copy of 20: ignored
        (50 * MS, 51 * MS),
        (30 * MS, 38 * MS),  # 30 after 50
        (10 * MS, 60 * MS),  # another late copy
    ]  # 40 never came back
    got = match_stamps(sent, arrivals)
    assert got["latencies_ms"] == [2.0, 3.0, 8.0, 1.0]  # in send order
    assert (got["sent"], got["received"], got["lost"]) == (5, 4, 1)
    assert got["p50_ms"] == 2.5 and got["max_ms"] == 8.0 and got["mean_ms"] == 3.5
    assert match_stamps(sent, []) == {"sent": 5, "received": 0, "lost": 5, "latencies_ms": [],
                                      **percentiles([])}
    assert match_stamps([], arrivals)["received"] == 0


def test_probe_summary_from_the_probes_record():
    raw = {"sent_ns": [10 * MS, 20 * MS, 30 * MS], "reply_arrivals": [[20 * MS, 21 * MS], [10 * MS, 14 * MS]],
           "tap_arrivals": {"/lwl2/target": [[10 * MS, 11 * MS], [20 * MS, 20 * MS + 500_000],
                                             [30 * MS, 33 * MS], [30 * MS, 34 * MS]]},
           "send_late_ms": [0.0, 0.5, 2.0], "rate_hz": 240.0, "replies": 7, "diagnostics": {}}
    got = probe_summary(raw)
    assert not set(got) & {"sent_ns", "reply_arrivals", "tap_arrivals", "send_late_ms"}
    assert (got["sent"], got["received"], got["lost"], got["latencies_ms"]) == (3, 2, 1, [4.0, 1.0])
    assert got["p50_ms"] == 2.5 and got["rate_hz"] == 240.0 and got["replies"] == 7
    assert got["hops"] == {"/lwl2/target": {"received": 3, **percentiles([1.0, 0.5, 3.0])}}
    assert got["send_late_p99_ms"] == pytest.approx(np.percentile([0.0, 0.5, 2.0], 99))
    error = {"error": "no message on /joint_commands within 90 s", "sent": 0, "received": 0}
    assert probe_summary(error) == error


def test_every_phase_names_its_code_and_the_json_carries_the_speed_reference(capsys, tmp_path):
    from lwl2_ros.cli.common import console
    from lwl2_ros.cli.speed_ref import SpeedRef

    args = argparse.Namespace(robot="theo", rate=240.0, seconds=2.0, method="lwl2", executor="events",
                              raw_relay=False, latencies=False, json=True, source="probe")
    results = {}
    for phase, p50 in (("nodes", 1.5), ("relay", 1.0), ("inprocess", 0.8)):
        back = [[s, s + int(p50 * MS)] for s in (MS, 2 * MS)]
        record = {"sent_ns": [MS, 2 * MS], "reply_arrivals": back, "send_late_ms": [0.1, 0.2], "tap_arrivals": {}}
        results[phase] = {**probe_summary(record), "impl": phase_impl(phase, args, "native")}
    speed = SpeedRef(12.5, 13.0)
    _report(args, results, console(), 7, tmp_path, 0.5, None, speed)
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    assert data["speed_ref_us"] == 12.5 and data["speed_ref_us_both"] == [12.5, 13.0]
    assert "speed reference: sum(range(1000)) 12.5 µs" in out
    assert data["impl"] == {p: r["impl"] for p, r in results.items()}
    assert all(data["phases"][p]["impl"] == data["impl"][p] for p in results)
    assert data["impl"]["nodes"] == ("retargeter, transition_planner, collision_guard (one process each, rclpy), "
                                     "events executor, native verdicts, method lwl2")
    assert data["impl"]["relay"] == "3 relay processes (rclpy, deserialise + publish), events executor"
    assert "one suite process" in data["impl"]["inprocess"]
    assert (data["p50_ms"], data["relay_p50_ms"], data["inprocess_p50_ms"]) == (1.5, 1.0, 0.8)
    assert data["p50_ratio"] == 1.5 and data["lost"] == 0
    raw = phase_impl("relay", argparse.Namespace(raw_relay=True, executor="single"), "python")
    assert raw == "3 relay processes (rclpy, forwarding CDR bytes), single executor"
