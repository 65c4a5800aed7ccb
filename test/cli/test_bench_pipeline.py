"""`lwl2 bench pipeline`'s summary of what the node processes report about themselves."""

from __future__ import annotations

from lwl2_ros.cli.bench_pipeline import _stages_text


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
