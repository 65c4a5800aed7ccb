"""Constants the fault injector and `lwl2 bench faults` share, without rclpy (the bench process takes no part
in the DDS graph): the tags of injected skeletons and what counts as a moving command."""

from __future__ import annotations

SKELETON_TAGS = {"nan": 101, "inf": 102, "short": 103, "long": 104, "empty": 105, "huge": 106, "offset": 107,
                 "scale": 108, "random": 109, "frame_id": 110, "garbage": 111, "future": 901, "past": 902}
"""Kind of an injected skeleton → the last three digits of its stamp's nanoseconds (genuine frames: 000)."""

MOVING_RAD = 1e-6
"""[rad] a command moves when one joint differs from the command before it by more than this."""
