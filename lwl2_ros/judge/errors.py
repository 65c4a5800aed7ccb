"""The judge's errors (subclasses of the project's one root exception)."""

from __future__ import annotations

from lwl2_ros.core.errors import Lwl2Error


class JudgeError(Lwl2Error):
    """A robot description or recording the judge cannot score; the message names the bad value."""
