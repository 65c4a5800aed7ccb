"""bench pipeline --source natnet: the matching of captured frames to bridge stamps and commands, and the skeleton
error of the simulator's float32 bone poses through the bridge's conversion."""

from __future__ import annotations

from types import SimpleNamespace

from lwl2_ros.cli.bench_pipeline import natnet_summary, skeleton_error_mm


def test_captures_are_matched_to_bridge_stamps_and_commands():
    captures = [1_000_000_000 + i * 8_333_333 for i in range(6)]
    server = SimpleNamespace(captures={i + 1: (c, 0.0) for i, c in enumerate(captures)}, frames=6, sent=6, skipped=0)
    bridged = [c + 300_000 for c in captures[:5]]  # the last capture never left the bridge
    raw = {"sent_ns": [captures[0] - 1, captures[-1] + 1], "send_late_ms": [0.1, 0.2],
           "tap_arrivals": {"/mocap/skeleton": [(s, s + 100_000) for s in bridged]},
           "reply_arrivals": [(s, s + 4_000_000) for s in bridged[:4]] + [(bridged[0], bridged[0] + 9_000_000)]}
    out = natnet_summary(raw, server)
    assert (out["sent"], out["received"], out["lost"], out["natnet_lost"]) == (6, 4, 2, 1)
    assert abs(out["p50_ms"] - 4.0) < 1e-9 and abs(out["p99_ms"] - 4.0) < 1e-9  # first arrivals only


def test_the_streamed_skeleton_is_the_clip_to_a_micrometre():
    assert skeleton_error_mm("walk", 120.0) < 1e-3
