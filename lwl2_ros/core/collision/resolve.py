"""Collision resolution (paper §III): push colliding capsules apart through the augmented Jacobian
of their witness points until the sum of negative signed distances is zero, within joint limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.errors import ResolveError


@dataclass(frozen=True)
class ResolveResult:
    """A collision-free pose near the input."""

    q: np.ndarray  # (n,)
    iterations: int
    min_distance: float  # capsule clearance reached [m]
    moved: float  # |q - q_in| [rad]


def _pair_rows(caps: CapsuleModel, q: np.ndarray, active: np.ndarray, d: np.ndarray, c1: np.ndarray,
               c2: np.ndarray) -> np.ndarray:
    """(len(active), n) rows n_kᵀ (J_a(c1) − J_b(c2)): the rate of change of each pair's distance."""
    kin = caps.kin
    model, data = kin.model, kin.data
    pin.computeJointJacobians(model, data, kin.to_pin(q))
    pin.updateFramePlacements(model, data)
    segs = None
    rows = np.empty((len(active), kin.n))
    for r, k in enumerate(active):
        i, j = caps.pairs[k]
        direction = c1[k] - c2[k]
        norm = float(np.linalg.norm(direction))
        if norm < 1e-9:  # segments cross: fall back to the paper's centre-to-centre direction
            if segs is None:
                segs = caps.segments(q)
            direction = segs[i].mean(axis=0) - segs[j].mean(axis=0)
            norm = float(np.linalg.norm(direction))
            if norm < 1e-9:
                direction, norm = np.array([0.0, 0.0, 1.0]), 1.0
        normal = direction / norm
        jac = []
        for body, point in ((i, c1[k]), (j, c2[k])):
            fid = caps.frame_ids[body]
            full = kin.from_pin(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED))
            offset = point - data.oMf[fid].translation
            jac.append(full[:3] + np.cross(full[3:].T, offset).T)
        rows[r] = normal @ (jac[0] - jac[1])
    return rows


def resolve(caps: CapsuleModel, q_in: np.ndarray, exact: CoalExactChecker | None = None,
            clearance: float = 2e-3, max_iterations: int = 200, max_step: float = 0.15,
            damping: float = 1e-4) -> ResolveResult:
    """A collision-free pose near `q_in` (clipped into the joint limits first).

    Each iteration stacks one row per pair closer than `margin + clearance` and solves the damped least
    squares step that moves every such pair out to that distance, with joints at a limit frozen when
    the step would push them further out. Raises ResolveError when it cannot finish.
    """
    kin = caps.kin
    q0 = kin.check_pose(q_in, "pose to resolve", limits=False)
    q = kin.clip(q0)
    target = caps.margin + clearance
    lower, upper = kin.lower, kin.upper
    for it in range(max_iterations + 1):
        d, c1, c2 = caps.witness(q)
        active = np.flatnonzero(d < target)
        exact_ok = exact is None or not exact.in_collision(q)
        if np.all(d >= caps.margin + 0.5 * clearance) and exact_ok:
            return ResolveResult(q, it, float(d.min()), float(np.linalg.norm(q - q0)))
        if it == max_iterations:
            break
        if active.size == 0:  # capsules clear but the exact geometry still touches: widen the target
            target += clearance
            continue
        rows = _pair_rows(caps, q, active, d, c1, c2)  # (m, n)
        want = target - d[active] + 0.25 * clearance  # (m,) distance to gain
        free = np.ones(kin.n, dtype=bool)
        for _ in range(3):  # freeze joints at a limit that the step pushes outwards
            a = rows * free
            dq = a.T @ np.linalg.solve(a @ a.T + damping * np.eye(len(active)), want)
            blocked = ((q <= lower + 1e-9) & (dq < 0)) | ((q >= upper - 1e-9) & (dq > 0))
            if not np.any(blocked & free):
                break
            free &= ~blocked
        scale = max(1.0, float(np.max(np.abs(dq))) / max_step)
        q = kin.clip(q + dq / scale)
    still = [caps.pair_names[k] for k in np.flatnonzero(d < caps.margin)]
    penetration = float(-np.minimum(d - caps.margin, 0.0).sum())
    raise ResolveError(f"resolve: no collision-free pose within limits after {max_iterations} iterations; "
                       f"pairs still colliding: {still or 'exact geometry only'}, "
                       f"penetration left {penetration * 1e3:.1f} mm", q=q, pairs=still, penetration=penetration)
