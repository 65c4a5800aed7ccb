"""nodes/params.py: the parameters' cross-check over start-up overrides."""

from __future__ import annotations

import pytest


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
