"""The one tolerance of every joint-limit and velocity-step test in lwl2_ros.

Every verdict (the fast feasibility check, the full report, the native extension, the planner's last-line
check, the collision guard, the driver) compares against the same numbers, so two paths never disagree on
a pose that sits on a limit. The tolerance only absorbs floating-point round trips (float32 pose banks,
CDR messages); it is far below any physical effect (1e-9 rad is 1 nm at 1 m).
"""

from __future__ import annotations

LIMIT_TOLERANCE = 1e-9
"""[rad] a joint is within its limits when lower - LIMIT_TOLERANCE <= q <= upper + LIMIT_TOLERANCE."""

STEP_TOLERANCE = 1e-9
"""[rad] a step is within the velocity limits when |Δq| <= vmax · Δt + STEP_TOLERANCE."""
