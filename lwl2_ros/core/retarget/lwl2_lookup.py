"""The LWL² lookup (paper §IV-B): k nearest neighbours of a latent code among the pose bank's codes,
a locally weighted average of their joint poses, and the largest k (K..1) whose pose is feasible.
k = 1 returns a bank pose, which is feasible by construction, so a feasible answer always exists.

Optionally (`fit="linear"`) the first candidate is a locally weighted *linear* regression over more
neighbours (`k_fit`): a ridge-regularised affine fit q ≈ q* + B (z' − z) of the neighbours' poses on their
codes, evaluated at the query (order-1 LWR; the paper's weighted average is order 0). The average cannot
leave the neighbours' convex hull, the fit can follow the map between them; if its pose (clipped to the
limits) is infeasible, the paper's K..1 averages follow as before.

`query(z, refine=...)` takes a refinement of the answer (e.g. `JoiRefiner` steps towards the frame's
joint-of-interest targets): the linear fit is refined and its refinement checked first (one feasibility
check per frame when that is feasible); when it is not, the fit itself, then the averages as before, and
an average found feasible is refined in turn (kept when feasible).

With the native extension built (and the checker using it), everything after the k-NN runs in one native
call (`native.py`: the same steps on the same neighbours).

The Python code of this module is the reference the tests compare the native extension with (`native.py`);
production runs the native path, and `LWL2_NATIVE=0` selects this one explicitly (reported as `verdict_path`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg.lapack import dposv
from scipy.spatial import cKDTree

from lwl2_ros.core import native as native_ext
from lwl2_ros.core.errors import ConfigError, Lwl2Error
from lwl2_ros.core.safety.feasibility import FeasibilityChecker

if TYPE_CHECKING:
    from lwl2_ros.core import _native

KERNELS = ("inverse_distance", "gaussian", "uniform")
FITS = ("average", "linear")
DEFAULT_FIT = "linear"  # measured choice, see the README (LWL² retargeting)
DEFAULT_K_FIT = 24  # neighbours of the linear fit (measured choice, see the README)
DEFAULT_RIDGE = 0.1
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
    neighbours: np.ndarray  # (max(K, k_fit),) bank indices, nearest first (k_fit only with the linear fit)
    refined: bool = False  # q is the refinement of the k-candidate (`query(refine=...)`)


Refinement = Callable[[np.ndarray], np.ndarray]  # (n,) feasible or not → (n,) within limits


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
        self._set(poses, codes)

    def _set(self, poses: np.ndarray, codes: np.ndarray) -> None:
        # one row per bank pose, [1, code, pose]: the linear fit gathers its neighbours' codes and poses at once
        self.rows = np.hstack([np.ones((len(codes), 1)), codes, poses])  # (M, 1 + z + n)
        z = codes.shape[1]
        self.codes, self.poses = self.rows[:, 1:1 + z], self.rows[:, 1 + z:]  # (M, z), (M, n) views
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
            self._set(np.vstack([self.poses, poses[keep]]), np.vstack([self.codes, codes[keep]]))
        return int(keep.sum())


class Lwl2Lookup:
    """k-NN locally weighted regression in latent space with the largest feasible k: the linear fit over
    k_fit neighbours when `fit="linear"` and feasible, else the weighted averages for k = K..1.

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
        fit: "average" (the paper: weighted averages for k = K..1) or "linear" (first the locally
            weighted linear fit over `k_fit` neighbours, then the averages).
        k_fit: neighbours of the linear fit (Gaussian weights, h = the farthest one's distance); at most
            the bank's size.
        ridge: regularisation of the fit's slope, relative to the summed weights (latent units⁻²).
        native: run `query` in the native extension (None: whenever the checker runs natively; False: Python).
    """

    def __init__(self, bank: PoseBank, checker: FeasibilityChecker, k_max: int = DEFAULT_K_MAX,
                 kernel: str = "inverse_distance", knn_eps: float = DEFAULT_KNN_EPS, fit: str = DEFAULT_FIT,
                 k_fit: int = DEFAULT_K_FIT, ridge: float = DEFAULT_RIDGE, native: bool | None = None):
        if not 1 <= k_max <= bank.size:
            raise ConfigError(f"k_max must be in [1, {bank.size}], got {k_max}")
        if kernel not in KERNELS:
            raise ConfigError(f"unknown kernel {kernel!r}; choices: {list(KERNELS)}")
        if not (np.isfinite(knn_eps) and knn_eps >= 0):
            raise ConfigError(f"knn_eps must be a finite value >= 0, got {knn_eps}")
        if bank.poses.shape[1] != checker.kin.n:
            raise PoseBankError(f"pose bank has {bank.poses.shape[1]} joints, robot {checker.kin.spec.name!r} "
                               f"has {checker.kin.n}")
        if fit not in FITS:
            raise ConfigError(f"unknown fit {fit!r}; choices: {list(FITS)}")
        if fit == "linear" and k_fit < 2:
            raise ConfigError(f"k_fit must be at least 2, got {k_fit}")
        if not (np.isfinite(ridge) and ridge > 0):
            raise ConfigError(f"ridge must be a finite value > 0, got {ridge}")
        self.bank, self.checker, self.k_max, self.kernel = bank, checker, k_max, kernel
        self.knn_eps = float(knn_eps)
        self.k_fit = min(int(k_fit), bank.size)  # a bank smaller than k_fit fits all its poses
        self.fit = fit if self.k_fit >= 2 else "average"  # (a one-pose bank has nothing to fit)
        self.ridge = float(ridge)
        self._k_query = max(k_max, self.k_fit) if self.fit == "linear" else k_max
        self._e0 = np.eye(bank.latent_dim + 1)[0]  # (d + 1,)
        self._query1 = np.zeros(bank.latent_dim + 1)  # (d + 1,): [0, z], reused
        self._ridge_unit = np.diag(np.r_[0.0, np.ones(bank.latent_dim)])  # (d + 1, d + 1): the slope's diagonal
        if native and checker.native is None:
            raise ConfigError("native look-up asked for, but the checker does not run natively")
        self.native = checker.native is not None and native is not False
        self._native: _native.Lookup | None = None  # the extension's Lookup
        self._native_rows: np.ndarray | None = None  # the bank rows it was built on
        if self.native:
            self._native_lookup()

    def _native_lookup(self) -> _native.Lookup:
        """The extension's Lookup over the bank (built again when `add_poses` replaced the bank's rows)."""
        if self._native is None or self._native_rows is not self.bank.rows:
            robot = self.checker.native
            if robot is None:
                raise ConfigError("native look-up asked for, but the checker does not run natively")
            self._native = native_ext.native_lookup(robot, self.bank.rows, self.bank.latent_dim, self.k_max,
                                                    self.kernel, self.fit == "linear", self.k_fit, self.ridge)
            self._native_rows = self.bank.rows
        return self._native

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

    def linear_fit(self, z: np.ndarray, dist: np.ndarray, idx: np.ndarray) -> np.ndarray | None:
        """The locally weighted linear regression of the neighbours' poses on their codes at z, clipped to
        the joint limits: (n,), or None if the fit's system is not positive definite (it always is with
        ridge > 0; checked anyway). dist, idx: (k,) neighbours of z, nearest first.

        Weighted ridge least squares of q_i ≈ c + B (z_i − z) (Gaussian weights, h = the farthest distance,
        so every weight is ≥ e^−½; the slope B penalised by ridge · Σw); the answer is the intercept c, i.e.
        g @ q_i with the fit's equivalent weights g = W X A⁻¹ e₀: one small Cholesky solve (LAPACK dposv, a
        fifth of `np.linalg.solve`'s call overhead) instead of one per joint."""
        self._query1[1:] = z
        rows = self.bank.rows[idx]  # (k, 1 + d + n)
        d1 = len(self._query1)
        x = rows[:, :d1] - self._query1  # (k, d + 1): [1, z_i − z]
        w = np.exp(dist * dist * (-0.5 / (float(dist[-1]) ** 2 + 1e-18)))  # (k,)
        xw = x.T * w  # (d + 1, k)
        a = xw @ x  # (d + 1, d + 1); a[0, 0] = Σw
        a += self._ridge_unit * (self.ridge * a[0, 0])
        _, u, info = dposv(a, self._e0, overwrite_a=True)  # u = A⁻¹ e₀, (d + 1,)
        if info:
            return None
        q = (u @ xw) @ rows[:, d1:]  # (n,): equivalent weights (k,) times the poses
        return self.checker.kin.clip(q)

    @property
    def possible_k(self) -> tuple[int, ...]:
        """The k a result can report, largest first: k_fit (with the linear fit), then K..1."""
        return ((self.k_fit,) if self.fit == "linear" else ()) + tuple(range(self.k_max, 0, -1))

    def query(self, z: np.ndarray, refine: Refinement | None = None) -> LookupResult:
        """The pose of the largest feasible k for latent code z (z,): the linear fit, or a blend; with
        `refine`, its refinement when that is feasible (see the module docstring)."""
        t0 = time.perf_counter()
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self.bank.latent_dim,) or not np.isfinite(z).all():
            raise PoseBankError(f"latent code must be {self.bank.latent_dim} finite values, got {z}")
        dist, idx = self.bank.tree.query(z, k=self._k_query, eps=self.knn_eps)
        if self._k_query == 1:  # (scalars then)
            dist, idx = np.atleast_1d(dist), np.atleast_1d(idx)
        if self.native and refine is None:
            return self._native_query(z, dist, idx, None, t0)
        if self.native and refine is not None and hasattr(refine, "native"):  # (e.g. `FrameRefinement`)
            return self._native_query(z, dist, idx, refine.native, t0)
        check = self.checker.feasible_clearance
        if self.fit == "linear":
            q = self.linear_fit(z, dist[:self.k_fit], idx[:self.k_fit])
            if q is not None:
                refined = None if refine is None else self._refined(q, self.k_fit, refine, t0, idx)
                if refined is not None:
                    return refined
                clearance = check(q)  # the fit itself (no refinement, or an infeasible one)
                if clearance is not None:
                    return LookupResult(q, self.k_fit, clearance, time.perf_counter() - t0, idx)
        poses = self.bank.poses[idx[:self.k_max]]  # (K, n)
        for k in range(self.k_max, 1, -1):
            q = self.weights(dist[:k]) @ poses[:k]
            clearance = check(q)
            if clearance is not None:
                return self._result(q, k, clearance, refine, t0, idx)
        q = poses[0].copy()  # k = 1: a bank pose
        return self._result(q, 1, self.checker.capsule_distance(q), refine, t0, idx)

    def _native_query(self, z: np.ndarray, dist: np.ndarray, idx: np.ndarray,
                      refinement: tuple[_native.RefineConfig, np.ndarray, np.ndarray, np.ndarray] | None,
                      t0: float) -> LookupResult:
        """`query` after the k-NN (dist, idx: (k,) nearest first) in one native call; `refinement`: a refinement's
        native form (`FrameRefinement.native`)."""
        native = self._native_lookup()
        margin = self.checker.capsules.margin
        q, k, clearance, refined = (native.query(z, dist, idx, margin) if refinement is None else
                                    native.query(z, dist, idx, margin, *refinement))
        return LookupResult(q, k, clearance, time.perf_counter() - t0, idx, refined)

    def _result(self, q: np.ndarray, k: int, clearance: float, refine: Refinement | None, t0: float,
                idx: np.ndarray) -> LookupResult:
        """The feasible pose q of k, or its refinement when that is feasible."""
        refined = None if refine is None else self._refined(q, k, refine, t0, idx)
        return refined if refined is not None else LookupResult(q, k, clearance, time.perf_counter() - t0, idx)

    def _refined(self, q: np.ndarray, k: int, refine: Refinement, t0: float, idx: np.ndarray) -> LookupResult | None:
        """The refinement of the k-candidate q when it is feasible, else None."""
        better = refine(q)
        clearance = self.checker.feasible_clearance(better)
        return None if clearance is None else LookupResult(better, k, clearance, time.perf_counter() - t0, idx, True)
