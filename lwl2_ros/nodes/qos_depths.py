"""How many messages each stream keeps (reliable, keep last), without rclpy: the nodes' QoS profiles
(`common.py`) and `lwl2 bench pipeline`'s relay chain, which gives each hop the depth of the nodes' hop."""

STREAM_DEPTH = 10
"""Forwarded commands and joint states."""
PIPELINE_DEPTH = 32
"""Skeletons, targets and planned commands, the hops before the collision guard (133 ms at 240 Hz)."""
