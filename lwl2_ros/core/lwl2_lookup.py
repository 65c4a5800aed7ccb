"""The LWL² lookup (paper §IV-B): k nearest neighbours of a latent code among the pose bank's codes,
a locally weighted average of their joint poses, and the largest k (K..1) whose pose is feasible.
k = 1 returns a bank pose, which is feasible by construction, so a feasible answer always exists."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .errors import ConfigError, Lwl2Error
from .feasibility import FeasibilityChecker

KERNELS = ("inverse_distance", "gaussian", "uniform")
DEFAULT_K_MAX = 3  # K of the paper
DEFAULT_KNN_EPS = 1.0  # measured choice, see the README (LWL² retargeting)


class PoseBankError(Lwl2Error):
    """A pose bank or query that the lookup cannot use."""


@dataclass(frozen=True)
class LookupResult:
    """One lookup: the pose, the k used, its capsule clearance and the time it took."""

    q: np.ndarray  # (n,)
    k: int
    min_distance: float
    seconds: float
    neighbours: np.ndarray  # (K,) bank indices, nearest first


class PoseBank:
    """Feasible robot poses (M, n) with their latent codes (M, z) and a k-d tree over the codes."""

    def __init__(self, poses: np.ndarray, codes: np.ndarray, checker: FeasibilityChecker | None = None,
                 verify: bool = False):
        poses = np.asarray(poses, dtype=float)
        codes = np.asarray(codes, dtype=float)
        if poses.ndim != 2 or codes.ndim != 2 or len(poses) != len(codes) or len(poses) == 0:
            raise PoseBankError(f"pose bank needs (M, n) poses and (M, z) codes with M > 0, got {poses.shape} "
                               f"and {codes.shape}")
        if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(codes))):
            raise PoseBankError("pose bank has NaN or infinite values")
        if checker is not None and poses.shape[1] != checker.kin.n:
            raise PoseBankError(f"pose bank poses have {poses.shape[1]} joints, robot "
                               f"{checker.kin.spec.name!r} has {checker.kin.n}")
        if verify and checker is not None:
            bad = [i for i, q in enumerate(poses) if not checker.is_feasible(q)]
            if bad:
                raise PoseBankError(f"pose bank has {len(bad)} infeasible poses (first: {bad[:5]})")
        self.poses, self.codes = poses, codes
        self.tree = cKDTree(codes)

    @property
    def size(self) -> int:
        return len(self.poses)

    @property
    def latent_dim(self) -> int:
        return self.codes.shape[1]

    def add_poses(self, poses: np.ndarray, codes: np.ndarray, checker: FeasibilityChecker) -> int:
        """Add feasible poses (and their codes) after training; infeasible ones are refused. Returns the
        number added."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        codes = np.atleast_2d(np.asarray(codes, dtype=float))
        if poses.shape[1] != self.poses.shape[1] or codes.shape[1] != self.latent_dim or len(poses) != len(codes):
            raise PoseBankError(f"add_poses needs (m, {self.poses.shape[1]}) poses and (m, {self.latent_dim}) "
                               f"codes, got {poses.shape} and {codes.shape}")
        keep = np.array([np.all(np.isfinite(c)) and checker.is_feasible(q) for q, c in zip(poses, codes)], bool)
        if keep.any():
            self.poses = np.vstack([self.poses, poses[keep]])
            self.codes = np.vstack([self.codes, codes[keep]])
            self.tree = cKDTree(self.codes)
        return int(keep.sum())


class Lwl2Lookup:
    """k-NN locally weighted regression in latent space with the largest feasible k.

    Args:
        bank: the pose bank.
        checker: feasibility check of the blended poses (capsules, exact geometry, limits).
        k_max: K, the largest k tried (default 3).
        kernel: weights from latent distances: "inverse_distance" (1/(d+eps)), "gaussian"
            (exp(−d²/2h²) with h the K-th neighbour distance) or "uniform".
        knn_eps: approximate neighbour search: the i-th neighbour returned is at most (1 + knn_eps)
            times farther than the true i-th nearest (scipy's `eps`). 0 is exact. In 8-D latent spaces
            the k-d tree visits many leaves for codes between the bank's clusters; a small eps cuts that
            several-fold while the neighbours found stay near (every bank pose is feasible, so the
            guarantees do not depend on which neighbours are found).
    """

    def __init__(self, bank: PoseBank, checker: FeasibilityChecker, k_max: int = DEFAULT_K_MAX,
                 kernel: str = "inverse_distance", knn_eps: float = DEFAULT_KNN_EPS):
        if not 1 <= k_max <= bank.size:
            raise ConfigError(f"k_max must be in [1, {bank.size}], got {k_max}")
        if kernel not in KERNELS:
            raise ConfigError(f"unknown kernel {kernel!r}; choices: {list(KERNELS)}")
        if not (np.isfinite(knn_eps) and knn_eps >= 0):
            raise ConfigError(f"knn_eps must be a finite value >= 0, got {knn_eps}")
        if bank.poses.shape[1] != checker.kin.n:
            raise PoseBankError(f"pose bank has {bank.poses.shape[1]} joints, robot {checker.kin.spec.name!r} "
                               f"has {checker.kin.n}")
        self.bank, self.checker, self.k_max, self.kernel = bank, checker, k_max, kernel
        self.knn_eps = float(knn_eps)

    def weights(self, dist: np.ndarray) -> np.ndarray:
        """(k,) normalised weights from (k,) latent distances, nearest first."""
        if self.kernel == "uniform":
            w = np.ones_like(dist)
        elif self.kernel == "gaussian":
            h = max(float(dist[-1]), 1e-9)
            w = np.exp(-0.5 * (dist / h) ** 2)
        else:
            w = 1.0 / (dist + 1e-9)
        return w / w.sum()

    def query(self, z: np.ndarray) -> LookupResult:
        """The blended pose of the largest feasible k for latent code z (z,)."""
        t0 = time.perf_counter()
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self.bank.latent_dim,) or not np.isfinite(z).all():
            raise PoseBankError(f"latent code must be {self.bank.latent_dim} finite values, got {z}")
        dist, idx = self.bank.tree.query(z, k=self.k_max, eps=self.knn_eps)
        if self.k_max == 1:  # (scalars then)
            dist, idx = np.atleast_1d(dist), np.atleast_1d(idx)
        poses = self.bank.poses[idx]  # (K, n)
        for k in range(self.k_max, 1, -1):
            q = self.weights(dist[:k]) @ poses[:k]
            clearance = self.checker.feasible_clearance(q)
            if clearance is not None:
                return LookupResult(q, k, clearance, time.perf_counter() - t0, idx)
        q = poses[0].copy()  # k = 1: a bank pose
        return LookupResult(q, 1, self.checker.capsules.min_distance(q)[0], time.perf_counter() - t0, idx)
