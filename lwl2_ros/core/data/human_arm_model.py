"""Random human upper-body poses from a kinematic arm model with human joint limits: domain-specific
mocap data, so the mocap domain is not only the frames of the paired clips.

Model (z up, x forward, y left, metres; proportions of the DeepMimic character): hips at the origin;
a torso with lean (flexion/extension, lateral bend) and twist; shoulders at ±half the shoulder width;
per arm a 3-dof shoulder (flexion, abduction, humeral rotation) and a 1-dof elbow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lwl2_ros.core.errors import ConfigError


@dataclass(frozen=True)
class HumanArmModel:
    """Segment lengths [m] and joint ranges [deg] (after standard clinical ranges of motion)."""

    hip_to_neck: float = 0.45
    hip_width: float = 0.17
    shoulder_width: float = 0.366
    upper_arm: float = 0.275
    forearm: float = 0.259
    torso_flexion: tuple[float, float] = (-15.0, 45.0)
    torso_lateral: tuple[float, float] = (-20.0, 20.0)
    torso_twist: tuple[float, float] = (-35.0, 35.0)
    shoulder_flexion: tuple[float, float] = (-50.0, 170.0)
    shoulder_abduction: tuple[float, float] = (-20.0, 170.0)
    shoulder_rotation: tuple[float, float] = (-80.0, 80.0)
    elbow_flexion: tuple[float, float] = (0.0, 145.0)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, 7, 3) keypoints (hips, r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand)."""
        if n < 1:
            raise ConfigError(f"HumanArmModel.sample: n must be >= 1, got {n}")

        def u(rng_deg: tuple[float, float], size: int = n) -> np.ndarray:
            return np.radians(rng.uniform(*rng_deg, size))

        # torso: twist about z, then lean forward (about y) and sideways (about x)
        torso = Rotation.from_euler("zyx", np.stack([u(self.torso_twist), u(self.torso_flexion),
                                                     u(self.torso_lateral)], axis=1))
        kp = np.zeros((n, 7, 3))
        neck = torso.apply([0.0, 0.0, self.hip_to_neck])  # (n, 3)
        for sign, first in ((-1.0, 1), (1.0, 4)):
            shoulder = neck + torso.apply([0.0, sign * self.shoulder_width / 2, 0.0])
            # from the arm hanging down (fixed axes, in this order): humeral rotation about z (the arm),
            # abduction about x (away from the body) and flexion about y (forwards)
            flex, abd, rot = u(self.shoulder_flexion), u(self.shoulder_abduction), u(self.shoulder_rotation)
            arm = torso * Rotation.from_euler("zxy", np.stack([sign * rot, sign * abd, -flex], axis=1))
            elbow = shoulder + arm.apply([0.0, 0.0, -self.upper_arm])
            bend = Rotation.from_euler("y", -u(self.elbow_flexion)[:, None])  # forearm forwards
            hand = elbow + (arm * bend).apply([0.0, 0.0, -self.forearm])
            kp[:, first], kp[:, first + 1], kp[:, first + 2] = shoulder, elbow, hand
        return kp

    def hip_line(self, n: int) -> np.ndarray:
        """(n, 2, 3) right and left hip joints (the pelvis does not turn in this model)."""
        return np.broadcast_to([[0.0, -self.hip_width / 2, 0.0], [0.0, self.hip_width / 2, 0.0]], (n, 2, 3)).copy()
