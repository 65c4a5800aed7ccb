"""The one safety verdict: joint limits and their tolerance, pose feasibility, the motion between commands (swept
and line checks), the velocity gate and pacer, command streams, the refusal codes of their reasons, and the safety
model's digest."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    "LIMIT_TOLERANCE", "STEP_TOLERANCE", "FeasibilityChecker", "FeasibilityReport", "StreamFeasibility", "SweptChecker",
    "SweptResult", "LineChecker", "line_is_free", "steps_needed", "Command", "CommandLimiter", "Pacer", "VelocityGate",
    "PoseCheck", "check_poses", "without_infeasible", "SafetyModelError", "check_recorded", "Reason", "Refusal",
    "refusal_kind",
]

if TYPE_CHECKING:
    from lwl2_ros.core.safety.command_stream import Command, CommandLimiter
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker, FeasibilityReport
    from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE, STEP_TOLERANCE
    from lwl2_ros.core.safety.model_check import PoseCheck, check_poses, without_infeasible
    from lwl2_ros.core.safety.refusal import Reason, Refusal, refusal_kind
    from lwl2_ros.core.safety.safety_model import SafetyModelError, check_recorded
    from lwl2_ros.core.safety.segment_check import LineChecker, line_is_free, steps_needed
    from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility
    from lwl2_ros.core.safety.swept import SweptChecker, SweptResult
    from lwl2_ros.core.safety.velocity_gate import Pacer, VelocityGate
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".limits": ("LIMIT_TOLERANCE", "STEP_TOLERANCE"),
        ".feasibility": ("FeasibilityChecker", "FeasibilityReport"),
        ".stream_feasibility": ("StreamFeasibility",),
        ".swept": ("SweptChecker", "SweptResult"),
        ".segment_check": ("LineChecker", "line_is_free", "steps_needed"),
        ".command_stream": ("Command", "CommandLimiter"),
        ".velocity_gate": ("Pacer", "VelocityGate"),
        ".model_check": ("PoseCheck", "check_poses", "without_infeasible"),
        ".safety_model": ("SafetyModelError", "check_recorded"),
        ".refusal": ("Reason", "Refusal", "refusal_kind"),
    })
