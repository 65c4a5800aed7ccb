"""Robot domain data (paper §V-C): perturb randomly chosen joints of dataset poses within the joint
limits and keep only the poses that are collision-free by the capsules and the exact geometry."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


def augment_poses(checker: FeasibilityChecker, seeds: np.ndarray, n_poses: int, rng: np.random.Generator,
                  sigma: float = 0.35, max_joints: int | None = None, batch: int = 4096,
                  progress: Callable[[int], None] | None = None, max_tries: int | None = None) -> np.ndarray:
    """(n_poses, n) feasible poses made from `seeds` (m, n).

    Each candidate copies a random seed and adds N(0, sigma²) [rad] to 1..max_joints randomly chosen
    joints (default: half of them), clipped into the limits; the candidate is kept when
    `checker.is_feasible`. `progress(k)` is called with the number of new poses accepted.
    """
    kin = checker.kin
    seeds = np.asarray(seeds, dtype=float)
    if seeds.ndim != 2 or seeds.shape[1] != kin.n or len(seeds) == 0:
        raise ConfigError(f"augment: seeds must be a non-empty (m, {kin.n}) array, got shape {seeds.shape}")
    if not np.all(np.isfinite(seeds)):
        raise ConfigError("augment: seeds contain NaN or infinite values")
    if n_poses < 1 or sigma <= 0:
        raise ConfigError(f"augment: need n_poses >= 1 and sigma > 0, got {n_poses}, {sigma}")
    max_joints = max_joints or max(1, kin.n // 2)
    if not 1 <= max_joints <= kin.n:
        raise ConfigError(f"augment: max_joints must be in [1, {kin.n}], got {max_joints}")
    max_tries = max_tries or 50 * n_poses
    out = np.empty((n_poses, kin.n))
    accepted = tried = 0
    while accepted < n_poses:
        if tried >= max_tries:
            raise ConfigError(f"augment: only {accepted} of {n_poses} feasible poses after {tried} candidates; "
                              "seeds may be infeasible or sigma too large")
        base = seeds[rng.integers(0, len(seeds), batch)]  # (batch, n)
        counts = rng.integers(1, max_joints + 1, batch)
        mask = rng.random((batch, kin.n)).argsort(axis=1) < counts[:, None]  # k random joints per row
        cand = kin.clip(base + mask * rng.normal(0.0, sigma, (batch, kin.n)))
        tried += batch
        before = accepted
        for q in cand:
            if checker.is_feasible(q):
                out[accepted] = q
                accepted += 1
                if accepted == n_poses:
                    break
        if progress is not None:
            progress(accepted - before)
    return out
