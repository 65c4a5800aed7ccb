"""nodes/spin.py: freezing the start-up objects out of the garbage collector."""

from __future__ import annotations


def test_freeze_startup_objects_takes_the_live_objects_out_of_the_collector():
    import gc

    from lwl2_ros.nodes.spin import freeze_startup_objects

    try:
        kept = [[i] for i in range(1000)]  # containers the collector would otherwise scan
        frozen = freeze_startup_objects()
        assert frozen >= 1000 and gc.get_freeze_count() == frozen
        scanned = {id(o) for o in gc.get_objects()}  # what a collection would look at: not the frozen ones
        assert not any(id(x) in scanned for x in kept)
    finally:
        gc.unfreeze()
