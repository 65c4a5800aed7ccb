"""nodes/common.py helpers: freezing start-up objects, and the parameters' cross-check over start-up overrides.
(The velocity gate is tested in test/core/test_velocity_gate.py.)"""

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
