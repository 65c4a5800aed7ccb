"""How many messages each stream keeps (reliable, keep last), without rclpy: the nodes' QoS profiles
(`topics.py`) and `lwl2 bench pipeline`'s relay chain, which gives each hop the depth of the nodes' hop."""

STREAM_DEPTH = 10
"""Forwarded commands and joint states."""
PIPELINE_DEPTH = 32
"""Skeletons and targets (133 ms at 240 Hz)."""
PLANNED_DEPTH = 4 * PIPELINE_DEPTH
"""Planned commands: the planner emits one on each target and one each control period, so after a stall, when
the retargeter's backlog of up to two queues of targets comes at once, it emits a burst of up to about twice
that many small commands (each moving as far as the time since the last allows); the guard must see every one
of them (a missing one leaves a step it refuses)."""
