"""IK retargeter: joint poses whose joints of interest follow per-frame targets (DESIGN §4), solved by
warm-started damped least squares within joint limits, then made collision-free with `resolve`.

It is the paired-data source for training and the `ik` method of the evaluation.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.collision.resolve import resolve
from lwl2_ros.core.errors import ConfigError, ResolveError
from lwl2_ros.core.robot.kinematics import RobotKinematics

Progress = Callable[[int, int], None]
"""`progress(done, total)`, called after each pose or frame."""


@dataclass(frozen=True)
class IkConfig:
    """Solver settings. Weights are per joint of interest (r_shoulder, r_elbow, r_hand, l_...)."""

    iterations: int = 12
    tolerance_m: float = 1e-4  # stop when the mean target error improves by less than this
    damping: float = 1e-3
    max_step_rad: float = 0.4
    weights: tuple[float, ...] = (0.5, 1.0, 1.0, 0.5, 1.0, 1.0)
    posture_weight: float = 1e-2  # pull towards the previous frame's solution (smoothness)

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ConfigError(f"IkConfig.iterations must be >= 1, got {self.iterations}")
        if self.damping <= 0 or self.max_step_rad <= 0:
            raise ConfigError("IkConfig.damping and max_step_rad must be > 0")
        if len(self.weights) != 6 or min(self.weights) < 0:
            raise ConfigError(f"IkConfig.weights needs 6 values >= 0, got {self.weights}")


@dataclass(frozen=True)
class IkClipResult:
    """IK of a whole clip."""

    q: np.ndarray  # (T, n) collision-free poses within limits
    error_m: np.ndarray  # (T,) mean distance of the 6 joints of interest to their targets after resolve
    resolved: np.ndarray  # (T,) bool: resolve had to move the IK solution
    seconds_per_frame: float


class IkRetargeter:
    """Per-frame IK on the six joints of interest, warm-started from the previous frame."""

    def __init__(self, kin: RobotKinematics, caps: CapsuleModel | None = None,
                 exact: CoalExactChecker | None = None, config: IkConfig | None = None):
        self.kin = kin
        self.caps = caps or CapsuleModel(kin)
        self.exact = exact or CoalExactChecker(kin, self.caps.urdf)
        self.config = config or IkConfig()
        self._sqrt_w = np.repeat(np.sqrt(np.asarray(self.config.weights)), 3)  # (18,)
        self._ids = [kin.joi_frames[k] for k in ("r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow",
                                                 "l_hand")]

    def solve(self, targets: np.ndarray, q_init: np.ndarray, max_move: np.ndarray | None = None) -> np.ndarray:
        """Joint pose within limits minimising the weighted squared JOI errors. targets: (6, 3).

        `max_move` (n,) bounds |q − q_init| per joint (velocity limits over one mocap frame).
        """
        kin, cfg = self.kin, self.config
        model, data = kin.model, kin.data
        q = kin.clip(np.asarray(q_init, dtype=float))
        q_prev = q.copy()
        lower, upper = kin.lower, kin.upper
        if max_move is not None:
            lower, upper = np.maximum(lower, q - max_move), np.minimum(upper, q + max_move)
        goal = targets.reshape(-1)  # (18,)
        last = np.inf
        n = kin.n
        jac = np.empty((18, n))
        for _ in range(cfg.iterations):
            qp = kin.to_pin(q)
            pin.computeJointJacobians(model, data, qp)
            pin.updateFramePlacements(model, data)
            pos = np.concatenate([data.oMf[i].translation for i in self._ids])  # (18,)
            err = goal - pos
            mean = float(np.linalg.norm(err.reshape(6, 3), axis=1).mean())
            if last - mean < cfg.tolerance_m:
                break
            last = mean
            for r, fid in enumerate(self._ids):
                jac[3 * r: 3 * r + 3] = kin.from_pin(pin.getFrameJacobian(model, data, fid,
                                                                         pin.LOCAL_WORLD_ALIGNED)[:3])
            a = jac * self._sqrt_w[:, None]
            b = err * self._sqrt_w
            free = np.ones(n, dtype=bool)
            for _ in range(3):  # freeze joints at a limit that the step pushes outwards
                af = a * free
                h = af.T @ af + (cfg.damping + cfg.posture_weight) * np.eye(n)
                dq = np.linalg.solve(h, af.T @ b + cfg.posture_weight * (q_prev - q)) * free
                blocked = ((q <= lower + 1e-9) & (dq < 0)) | ((q >= upper - 1e-9) & (dq > 0))
                if not np.any(blocked & free):
                    break
                free &= ~blocked
            scale = max(1.0, float(np.abs(dq).max()) / cfg.max_step_rad)
            q = np.clip(q + dq / scale, lower, upper)
        return q

    def retarget_poses(self, targets: np.ndarray, progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
        """IK for unrelated poses (no clip order): each from the neutral pose, then `resolve` on collision.

        targets: (N, 6, 3). Returns q (N, n) collision-free and within limits, or NaN rows where the
        collision could not be resolved, and their errors (N,) [m] (NaN there too).
        """
        targets = np.asarray(targets, dtype=float)
        if targets.ndim != 3 or targets.shape[1:] != (6, 3):
            raise ConfigError(f"IK targets have shape {targets.shape}, expected (N, 6, 3)")
        neutral = self.kin.neutral()
        out = np.full((len(targets), self.kin.n), np.nan)
        errors = np.full(len(targets), np.nan)
        for i, target in enumerate(targets):
            if np.all(np.isfinite(target)):
                solved = self.solve(target, neutral)
                q = solved if self._free(solved) else self._resolved(solved)
                if q is not None:
                    out[i], errors[i] = q, self.error(q, target)
            if progress is not None:
                progress(i + 1, len(targets))
        return out, errors

    def _resolved(self, q: np.ndarray) -> np.ndarray | None:
        """The colliding pose q pushed out of collision by `resolve`, None when that fails."""
        try:
            return resolve(self.caps, q, self.exact).q
        except ResolveError:
            return None

    def _free(self, q: np.ndarray) -> bool:
        return self.caps.min_distance(q)[0] >= self.caps.margin and not self.exact.in_collision(q)

    def error(self, q: np.ndarray, targets: np.ndarray) -> float:
        """Mean distance [m] of the six joints of interest to their targets."""
        return float(np.linalg.norm(self.kin.joi_positions(q) - targets, axis=1).mean())

    def retarget(self, targets: np.ndarray, q_init: np.ndarray | None = None, fps: float | None = None,
                 progress: Progress | None = None) -> IkClipResult:
        """IK for every frame of a clip, then `resolve` where a solution collides. targets: (T, 6, 3).

        With `fps`, each frame moves at most the velocity limits × 1/fps from the previous one, so the
        result can be followed by the robot. A frame whose collision cannot be resolved keeps the
        previous frame's collision-free pose.
        """
        max_move = None if fps is None else self.kin.velocity_limit / float(fps)
        targets = np.asarray(targets, dtype=float)
        if targets.ndim != 3 or targets.shape[1:] != (6, 3):
            raise ConfigError(f"IK targets have shape {targets.shape}, expected (T, 6, 3)")
        n_frames = len(targets)
        out = np.empty((n_frames, self.kin.n))
        errors = np.empty(n_frames)
        resolved = np.zeros(n_frames, dtype=bool)
        q = self.kin.neutral() if q_init is None else self.kin.check_pose(q_init, "IK initial pose")
        safe = self.kin.neutral()
        t0 = time.perf_counter()
        for t in range(n_frames):
            if not np.all(np.isfinite(targets[t])):
                out[t], errors[t] = safe, np.nan  # NaN frame: hold the last safe pose
                continue
            bound = max_move if t else None
            q = self.solve(targets[t], q, bound)
            candidate = q
            if not self._free(q):
                resolved[t] = True
                pushed = self._resolved(q)
                candidate = safe if pushed is None else pushed
                if bound is not None and np.any(np.abs(candidate - safe) > bound):
                    # the push-out moved too far for one frame: go as far as allowed, or hold
                    clipped = safe + np.clip(candidate - safe, -bound, bound)
                    candidate = clipped if self._free(clipped) else safe
            safe = q = candidate  # the next frame starts from what was emitted
            out[t] = candidate
            errors[t] = self.error(candidate, targets[t])
            if progress is not None:
                progress(t + 1, n_frames)
        seconds = (time.perf_counter() - t0) / max(n_frames, 1)
        return IkClipResult(out, errors, resolved, seconds)
