"""The one safety verdict: joint limits and their tolerance, pose feasibility, the motion between commands (swept
and line checks), the velocity gate and pacer, command streams, and the safety model's digest."""
