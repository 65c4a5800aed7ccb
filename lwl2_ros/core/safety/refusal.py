"""Why a command is refused, as a structured code (`Refusal`) with a text for humans (`Reason`).

Every verdict (feasibility report, velocity gate, swept check, the guard's and the driver's own tests) gives its
reasons as `Reason`s: a `str` (the text logged and published) that carries its `code`. Counting and
`/diagnostics`' `kind` read the codes, never the texts (`refusal_kind`)."""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum


class Refusal(StrEnum):
    """The kinds of refusal, as they appear in `/diagnostics` (`kind`) and in counters."""

    DISAGREEMENT = "disagreement"  # the fast verdict refused, the full report found no reason (fail closed)
    SWEPT = "swept"  # the motion from the last command is not certified collision free
    COLLISION = "collision"  # capsules or the exact geometry collide
    JOINT_LIMIT = "joint_limit"
    START_JUMP = "start_jump"  # a first command too far from the measured pose
    MALFORMED = "malformed"  # not a finite pose of the robot's joints
    VELOCITY = "velocity"  # a step faster than the velocity limits (or one that would wait too long for its turn)


PRIORITY: tuple[Refusal, ...] = tuple(Refusal)
"""The order in which one refusal with several reasons is named: the first code present wins."""


class Reason(str):
    """One reason a pose or step is refused: its text (this string) and its `code`."""

    code: Refusal

    def __new__(cls, code: Refusal, text: str) -> Reason:
        reason = super().__new__(cls, text)
        reason.code = Refusal(code)
        return reason

    def __reduce__(self) -> tuple[type[Reason], tuple[Refusal, str]]:
        return Reason, (self.code, str(self))

    def __repr__(self) -> str:
        return f"Reason({self.code.name}, {str.__repr__(self)})"


DISAGREEMENT = Reason(Refusal.DISAGREEMENT, "the verdicts disagree: the fast one refuses the pose, the full report "
                      "finds no reason (fail closed)")


def refusal_kind(reasons: Iterable[Reason]) -> Refusal:
    """The kind of a refusal with these reasons: the first of `PRIORITY` among their codes (`MALFORMED` for none:
    a refusal without a reason is itself malformed)."""
    codes = {r.code for r in reasons}
    return next((code for code in PRIORITY if code in codes), Refusal.MALFORMED)
