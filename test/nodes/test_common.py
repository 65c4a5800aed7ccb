"""nodes/common.py helpers: freezing start-up objects, and the parameters' cross-check over start-up overrides.
(The velocity gate is tested in test/core/safety/test_velocity_gate.py.)"""

from __future__ import annotations

import pytest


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
