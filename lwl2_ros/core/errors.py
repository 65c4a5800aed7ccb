"""The one root exception of lwl2_ros and its subclasses. Messages name the bad value and the choices."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


class Lwl2Error(Exception):
    """Root of every error raised on purpose by lwl2_ros."""


class RobotNotFoundError(Lwl2Error):
    """A robot name or folder that does not resolve to a robot model folder."""


class RobotModelError(Lwl2Error):
    """A robot folder whose files are missing or malformed (robot.yaml, URDF, capsule file)."""


class CapsuleFileError(RobotModelError):
    """A missing or malformed capsule file."""


class UrdfError(RobotModelError):
    """A URDF that does not parse or that lacks what the robot configuration names."""


class PoseError(Lwl2Error):
    """A joint pose of the wrong size, with NaN/inf values, or outside the joint limits."""


class ConfigError(Lwl2Error):
    """A configuration value out of range or of the wrong kind."""


class ResolveError(Lwl2Error):
    """Collision resolution could not reach a collision-free pose within joint limits.

    Attributes:
        q: the last pose reached (n,), in controlled-joint order (None when unknown).
        pairs: names of the capsule pairs still in collision.
        penetration: sum of the negative signed distances left [m].
    """

    def __init__(self, message: str, q: np.ndarray | None = None, pairs: list[str] | None = None,
                 penetration: float = 0.0):
        super().__init__(message)
        self.q = q
        self.pairs = pairs or []
        self.penetration = penetration
