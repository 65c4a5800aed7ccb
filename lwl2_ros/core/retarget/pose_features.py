"""Robot pose features for LA-DPP (paper eq. 14): both hand positions plus a quaternion distance of both
hand orientations, as one Euclidean vector whose squared distance realises that metric.

Default embedding (`orientation="matrix"`, D = 24 per pose):

    [p_r (3), p_l (3), R_r / (2√2) (9), R_l / (2√2) (9)]    positions in metres, base frame; rotation matrices

‖R − R'‖_F² / 8 = 1 − ⟨q, q'⟩² = sin²(θ/2) for unit quaternions q, q' of R, R' and their relative angle θ: a
quaternion distance that is exactly invariant to q ≡ −q and continuous, so the squared feature distance is
Σ_hands ‖p − p'‖² + (1 − ⟨q, q'⟩²). R is a linear image of q q^T, hence "quaternion" distance.

`orientation="quat"` gives the compact [p_r, p_l, q_r, q_l] (D = 14) with each quaternion sign-canonicalised
(largest-magnitude component positive), where ‖q − q'‖² = 2 − 2|⟨q, q'⟩| unless the two canonical signs
disagree. Theo's hands cover most of SO(3), and on 200k feasible poses 6 % of the pairs of nearly equal hand
orientations (1 − |⟨q, q'⟩| < 0.02) came out on opposite signs, so a selection in that space keeps near
duplicates: selecting 10,000 of 200,000 poses in that space gave a minimum pairwise distance, measured in the
z-scored matrix space, of 1.17, against 3.21 when selecting in the matrix space and 0.99 for a random pick.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from lwl2_ros.core.errors import ConfigError, PoseError
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.feasibility import FeasibilityChecker

HANDS = ("r_hand", "l_hand")
ORIENTATIONS = ("quat", "matrix")


def canonical_quaternions(quats: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions with the sign chosen so that the largest-magnitude component is positive."""
    quats = np.asarray(quats, dtype=float)  # (N, 4)
    big = np.take_along_axis(quats, np.abs(quats).argmax(axis=1)[:, None], axis=1)  # (N, 1)
    return np.where(big < 0, -quats, quats)


def orientation_features(rotations: np.ndarray, orientation: str = "matrix") -> np.ndarray:
    """(N, 4) canonical quaternions or (N, 9) rotation matrices / (2√2) of (N, 3, 3) rotations."""
    if orientation == "quat":
        return canonical_quaternions(Rotation.from_matrix(rotations).as_quat())
    if orientation == "matrix":
        return rotations.reshape(len(rotations), 9) / np.sqrt(8.0)
    raise ConfigError(f"orientation must be one of {ORIENTATIONS}, got {orientation!r}")


def hand_pose_features(kin: RobotKinematics, qs: np.ndarray, orientation: str = "matrix") -> np.ndarray:
    """Eq. 14 features of robot poses: (N, n_joints) → (N, D), D = 24 (matrix) or 14 (quat); not z-scored."""
    if orientation not in ORIENTATIONS:
        raise ConfigError(f"orientation must be one of {ORIENTATIONS}, got {orientation!r}")
    qs = np.asarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[1] != kin.n:
        raise PoseError(f"poses must have shape (N, {kin.n}) for robot {kin.spec.name!r}, got {qs.shape}")
    if not np.all(np.isfinite(qs)):
        raise PoseError("poses contain NaN or inf values")
    fids = [kin.frame_id(kin.spec.joints_of_interest[h]) for h in HANDS]
    pos = np.empty((len(qs), 2, 3))  # (N, hands, xyz)
    rot = np.empty((len(qs), 2, 3, 3))  # (N, hands, 3, 3)
    data = kin.data
    for k, q in enumerate(qs):
        kin.forward(q)
        for h, fid in enumerate(fids):
            placement = data.oMf[fid]
            pos[k, h] = placement.translation
            rot[k, h] = placement.rotation
    parts = [pos.reshape(len(qs), 6)]
    parts += [orientation_features(rot[:, h], orientation) for h in range(2)]
    return np.concatenate(parts, axis=1)  # (N, D)


def feasible_random_poses(kin: RobotKinematics, n: int, seed: int = 0, checker: FeasibilityChecker | None = None,
                          progress: bool = False) -> np.ndarray:
    """(n, kin.n) uniform random poses within the joint limits kept only where `checker.is_feasible`."""
    if int(n) != n or n < 0:
        raise ConfigError(f"number of poses must be an integer >= 0, got {n!r}")
    n = int(n)
    checker = checker or FeasibilityChecker(kin)
    rng = np.random.default_rng(seed)
    out = np.empty((n, kin.n))  # (n, n_joints)
    have, drawn = 0, 0
    bar = None
    if progress:
        from rich.progress import Progress

        bar = Progress(transient=True)
        bar.start()
        task = bar.add_task(f"feasible {kin.spec.name} poses", total=n)
    try:
        while have < n:
            batch = kin.random_poses(max(256, min(65536, 2 * (n - have))), rng)  # (b, n_joints)
            drawn += len(batch)
            for q in batch:
                if checker.is_feasible(q):
                    out[have] = q
                    have += 1
                    if have == n:
                        break
            if bar is not None:
                bar.update(task, completed=have)
            if drawn > 1000 and have == 0:
                raise ConfigError(f"robot {kin.spec.name!r}: none of {drawn} random poses within the joint limits "
                                  "is feasible; check the capsule file and the collision filter")
    finally:
        if bar is not None:
            bar.stop()
    return out
