"""nodes/diagnostics.py: the Reporter."""

from __future__ import annotations


def test_reporter_puts_the_verdict_path_in_every_status_and_counts_notes_apart(ros, monkeypatch):
    """Every node's /diagnostics carries `verdict_path`; `note` (odd input used anyway) is counted apart from the
    refusals of `problem`."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node

    from lwl2_ros.core import native
    from lwl2_ros.nodes.diagnostics import OK, Reporter
    from lwl2_ros.nodes.topics import DIAG_QOS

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
