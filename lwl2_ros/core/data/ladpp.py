"""LA-DPP subset selection (paper §IV-D, eq. 6–13) without any N×N matrix.

The greedy rule: x_1 is drawn at random (from `seed`), then x_{k+1} = argmin_{x not selected} Σ_{i≤k} K(x, x_i)
with K(x, y) = exp(−β ‖x − y‖²) on z-scored features (β = 100 by default); ties go to the lowest index.

Scores are kept in the log domain, ℓ(x) = log Σ_i K(x, x_i), which has the same argmin as Σ K in exact
arithmetic. This matters: with β = 100 on z-scored data exp(−β d²) underflows to exactly 0 beyond d ≈ 2.73,
and z-scored eq. 14 robot pose features of 200k poses have nearest-neighbour distances of 1.2–2.5 (24-D), so a
linear-domain greedy sees all-zero scores for most of its steps and picks by index order instead of by the rule.
In the log domain the rule is well defined throughout; at large β it behaves like farthest-point sampling
with soft tie-breaking. `greedy_select_full(..., domain="linear")` keeps the literal Σ K version.

Why not the sparse push update (each new point updates its neighbours within the radius where K > 1e-6)? On
these features nearly every pair of points is farther apart than that radius (0.37), so all scores stay far
below 1e-6 and that update would almost never fire; the decisive contributions are the tiny ones. And metric
indexes prune badly at the radii that matter (≈ the covering radius, 2–3): k-d tree leaf bounds still sent
~60 % of the points to the exact update per step where < 1 % needed it.

Ours (`ladpp_select`), O(N) memory, lazy rounds (see its docstring): scores only increase, so a stale score
is a lower bound. Each round brings the `pool` lowest-bound points up to date against the centres they have
not seen (a float32 matrix product flags the few pairs that can matter, which are then applied exactly, in
selection order), runs the greedy on them while its pick stays below every other point's bound, and repeats.
Contributions below e^-50 of a point's score are skipped (float64 resolution is e^-36), so the selection is
the full-kernel greedy's: identical on every test input, and on 250 of 5000 robot poses in the bench (exact
duplicates are the exception: their scores differ below float64 resolution, so they may swap places).
Cost here: 10,000 of 200,000 poses in ~2.6 s with ~75 MB, with ~0.4·N·M point–centre pairs through the filter.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from lwl2_ros.core.errors import ConfigError

DEFAULT_BETA = 100.0
LOG_TOL = 50.0  # contributions below e^-LOG_TOL of a point's score are skipped (float64 eps is e^-36)


# ---------------------------------------------------------------- validation and shared pieces
def _check_features(features: ArrayLike) -> np.ndarray:
    x = np.asarray(features, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ConfigError(f"features must be a non-empty (N, D) array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x))[0]
        raise ConfigError(f"features must be finite; row {bad[0]}, column {bad[1]} is {x[bad[0], bad[1]]}")
    return x


def _check_args(features: ArrayLike, m: int, beta: float) -> tuple[np.ndarray, int, float]:
    x = _check_features(features)
    if isinstance(m, bool) or not isinstance(m, int | np.integer):
        raise ConfigError(f"m (number of points to select) must be an integer, got {m!r}")
    if m < 1 or m > len(x):
        raise ConfigError(f"m (number of points to select) must be in [1, N={len(x)}], got {m}")
    beta = float(beta)
    if not math.isfinite(beta) or beta <= 0:
        raise ConfigError(f"beta (kernel sharpness) must be a finite value > 0, got {beta}")
    return x, int(m), beta


def zscore(features: ArrayLike) -> np.ndarray:
    """(N, D) features with each column shifted to mean 0 and scaled to std 1 (constant columns become 0)."""
    x = _check_features(features)
    std = x.std(axis=0)  # (D,)
    out = x - x.mean(axis=0)  # (N, D)
    out /= np.where(std > 0, std, 1.0)
    return out


def _prepare(features: ArrayLike, m: int, beta: float, standardize: bool) -> tuple[np.ndarray, int, float]:
    x, m, beta = _check_args(features, m, beta)
    return (zscore(x) if standardize else x), m, beta


def _check_count(name: str, value: object, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not low <= value <= high:
        raise ConfigError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def first_index(n: int, seed: int) -> int:
    """The random first point shared by all schemes for a given seed (an integer >= 0)."""
    seed = _check_count("seed", seed, 0, np.iinfo(np.int64).max)
    return int(np.random.default_rng(seed).integers(n))


def _sq_dist(points: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(n,) squared distances of (n, D) points to c (D,); one formula for every scheme, so results agree bitwise."""
    return np.square(points - c).sum(axis=1)


# ---------------------------------------------------------------- references
def greedy_select_full(features: ArrayLike, m: int, beta: float = DEFAULT_BETA, seed: int = 0, *,
                       standardize: bool = True, domain: str = "log", max_n: int = 20000) -> np.ndarray:
    """The plain greedy on the full N×N kernel matrix (exactness reference for small N): (m,) indices.

    `domain="log"` holds log K = −β D² and accumulates scores with logaddexp (same argmin as Σ K, no underflow);
    `domain="linear"` holds K itself, as written in the paper (scores underflow to 0 at large distances, and then
    ties go to the lowest index). Memory is N²·8 bytes, so N is capped at `max_n`.
    """
    x, m, beta = _prepare(features, m, beta, standardize)
    if domain not in ("log", "linear"):
        raise ConfigError(f"domain must be 'log' or 'linear', got {domain!r}")
    n = len(x)
    if n > max_n:
        raise ConfigError(f"greedy_select_full holds an N×N matrix; N={n} is above max_n={max_n} "
                          f"({n * n * 8 / 2**30:.1f} GiB); use ladpp_select")
    kernel = _log_kernel(x, beta)  # (N, N): log K, or K
    if domain == "linear":
        np.exp(kernel, out=kernel)
    return _greedy_on_kernel(kernel, m, first_index(n, seed), domain == "log")


def _log_kernel(x: np.ndarray, beta: float) -> np.ndarray:
    """(N, N) log K = −β ‖x_i − x_j‖², built a few rows at a time (each block's temporary stays ~32 MB)."""
    n, dim = x.shape
    out = np.empty((n, n))
    rows = max(1, (1 << 22) // (n * dim))
    for i in range(0, n, rows):
        out[i:i + rows] = -beta * np.square(x[i:i + rows, None, :] - x[None, :, :]).sum(axis=2)
    return out


def _greedy_on_kernel(kernel: np.ndarray, m: int, first: int, log: bool) -> np.ndarray:
    n = len(kernel)
    score = np.full(n, -np.inf if log else 0.0)  # (N,)
    out = np.empty(m, dtype=np.int64)
    c = first
    for k in range(m):
        out[k] = c
        if k == m - 1:
            break
        score = np.logaddexp(score, kernel[:, c]) if log else score + kernel[:, c]
        score[out[:k + 1]] = np.inf
        c = int(np.argmin(score))
    return out


def _greedy_stream(x: np.ndarray, m: int, beta: float, first: int, block: int) -> np.ndarray:
    """Plain log-domain greedy that evaluates each new point's kernel column per block of rows: O(N·M) work.

    Squared distances come from ‖x‖² + ‖c‖² − 2 x·c (one matrix-vector product a block), the usual way to write
    this loop; they differ from the difference-based ones of the other schemes in the last bits only.
    """
    n = len(x)
    sq = np.einsum("ij,ij->i", x, x)  # (N,)
    score = np.full(n, -np.inf)  # (N,)
    out = np.empty(m, dtype=np.int64)
    c = first
    for k in range(m):
        out[k] = c
        if k == m - 1:
            break
        score[c] = np.inf
        xc = x[c].copy()
        for i in range(0, n, block):
            v = x[i:i + block] @ xc  # (block,)
            v *= 2.0 * beta
            v -= beta * (sq[i:i + block] + sq[c])  # log K = −β (‖x‖² + ‖c‖² − 2 x·c)
            np.minimum(v, 0.0, out=v)
            s = score[i:i + block]
            hit = v > s - LOG_TOL  # the others cannot change s (logaddexp returns s exactly)
            s[hit] = np.logaddexp(s[hit], v[hit])
        c = int(np.argmin(score))
    return out


def paper_block_select(features: ArrayLike, m: int, beta: float = DEFAULT_BETA, seed: int = 0, block: int = 10000,
                       split_above: int = 50000, *, oversample: float = 2.0, standardize: bool = True) -> np.ndarray:
    """The paper's scheme as we read §IV-D: (m,) indices.

    N ≤ block: plain greedy on the materialised N×N (log) kernel. block < N ≤ split_above: plain greedy whose
    kernel columns are computed per block of `block` rows (the N×N kernel, never held at once). N > split_above:
    divide into ceil(N / split_above) seeded random parts, select ceil(oversample·m·|part|/N) from each, then
    conquer by selecting m from the union with the same scheme. Work is O(N·M); the result approximates the
    global greedy (the parts do not see each other).
    """
    x, m, beta = _prepare(features, m, beta, standardize)
    for name, value in (("block", block), ("split_above", split_above)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 2:
            raise ConfigError(f"{name} must be an integer >= 2, got {value!r}")
    if not math.isfinite(oversample) or oversample < 1:
        raise ConfigError(f"oversample must be a finite value >= 1, got {oversample}")
    first = first_index(len(x), seed)
    rng = np.random.default_rng([seed, 1])
    return _paper(x, m, beta, first, int(block), int(split_above), float(oversample), rng)


def _paper(x: np.ndarray, m: int, beta: float, first: int, block: int, split_above: int, oversample: float,
           rng: np.random.Generator) -> np.ndarray:
    n = len(x)
    if n <= block:
        return _greedy_on_kernel(_log_kernel(x, beta), m, first, True)
    if n <= split_above:
        return _greedy_stream(x, m, beta, first, block)
    perm = rng.permutation(n)
    j = int(np.flatnonzero(perm == first)[0])
    perm[[0, j]] = perm[[j, 0]]  # the shared first point leads part 0, hence the union
    picked = []
    for part in np.array_split(perm, math.ceil(n / split_above)):
        m_part = min(len(part), math.ceil(oversample * m * len(part) / n))
        picked.append(part[_paper(x[part], m_part, beta, 0, block, split_above, oversample, rng)])
    union = np.concatenate(picked)  # union[0] == first
    return union[_paper(x[union], m, beta, 0, block, split_above, oversample, rng)]


# ---------------------------------------------------------------- ours
_BLAS_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads", "openblas_set_num_threads")


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run numpy's OpenBLAS on one thread: the many small products below lose time to thread hand-offs
    otherwise (2.5–3 s single-threaded against 5–17 s measured on a 2-core machine). The previous thread counts
    are restored on exit; a no-op where no OpenBLAS is loaded."""
    controls = []  # (set, get) of each OpenBLAS library loaded in this process
    try:
        with open("/proc/self/maps") as maps:
            libs = sorted({line.split()[-1] for line in maps if "openblas" in line and ".so" in line})
        for lib in libs:
            handle = ctypes.CDLL(lib)
            for name in _BLAS_SETTERS:
                getter = name.replace("set_", "get_")
                if hasattr(handle, name) and hasattr(handle, getter):
                    controls.append((getattr(handle, name), getattr(handle, getter)))
                    break
    except OSError:
        controls = []
    before = [int(get()) for _, get in controls]
    for set_threads, _ in controls:
        set_threads(1)
    try:
        yield
    finally:
        for (set_threads, _), value in zip(controls, before):
            set_threads(value)


def _apply_in_order(ell: np.ndarray, pts: np.ndarray, v: np.ndarray, log_tol: float) -> None:
    """ell[p] ← logaddexp(ell[p], v) for each (p, v) pair, pairs grouped by point and in selection order inside
    a group, skipping terms below e^-log_tol of the running score (they would not change it)."""
    if not len(pts):
        return
    new_group = np.empty(len(pts), dtype=bool)  # (h,)
    new_group[0] = True
    np.not_equal(pts[1:], pts[:-1], out=new_group[1:])
    starts = np.flatnonzero(new_group)
    rank = np.arange(len(pts)) - np.repeat(starts, np.diff(np.append(starts, len(pts))))  # (h,) order in group
    for r in range(int(rank.max()) + 1):
        at = np.flatnonzero(rank == r)
        p, vr = pts[at], v[at]
        s = ell[p]
        hit = vr > s - log_tol
        s[hit] = np.logaddexp(s[hit], vr[hit])
        ell[p] = s


def _positive_pairs(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the entries > 0 of a (b, n) matrix, in row-major order; fast when they are sparse."""
    flat = (g > 0).ravel()  # (b·n,) bool
    n_words = len(flat) // 8
    words = flat[:n_words * 8].view(np.uint64)  # 8 flags per word: skip the all-false words at once
    nz = np.flatnonzero(words)
    q, byte = np.nonzero(flat[:n_words * 8].reshape(-1, 8)[nz])
    pos = np.concatenate([nz[q] * 8 + byte, n_words * 8 + np.flatnonzero(flat[n_words * 8:])])
    return np.divmod(pos, g.shape[1])


class _LazyRounds:
    """State of one `ladpp_select` run (see its docstring)."""

    def __init__(self, x: np.ndarray, m: int, beta: float, log_tol: float):
        n, dim = x.shape
        self.x, self.m, self.beta, self.log_tol = x, m, beta, log_tol
        self.x32 = x.astype(np.float32)  # (N, D) for the filter only
        self.sq = np.einsum("ij,ij->i", x, x)  # (N,) ‖x‖², for the filter only
        self.margin = 1e-4 * (1.0 + self.sq.max())  # covers the float32 rounding of the filter
        self.centres = np.empty((m, dim))  # (m, D) selected points in order
        self.caug32 = np.empty((m, dim + 2), dtype=np.float32)  # (m, D + 2) [c, −1, −‖c‖²/2]
        self.out = np.empty(m, dtype=np.int64)  # (m,) selected indices
        self.ell = np.full(n, -np.inf)  # (N,) log scores, exact as of `last`; +inf once selected
        self.last = np.zeros(n, dtype=np.int64)  # (N,) number of centres applied to each point
        self.k = 0

    def select(self, i: int) -> None:
        k, dim = self.k, self.x.shape[1]
        self.out[k] = i
        self.centres[k] = self.x[i]
        self.caug32[k, :dim], self.caug32[k, dim], self.caug32[k, dim + 1] = self.x[i], -1.0, -0.5 * self.sq[i]
        self.ell[i] = np.inf
        self.k += 1

    def filter_rows(self, idx: np.ndarray, ell: np.ndarray) -> np.ndarray:
        """(b, D + 2) float32 rows [x, (‖x‖² − ρ²)/2, 1] whose product with a centre row is > 0 when
        ‖x − c‖² < ρ² = (log_tol − ℓ)/β (+ margin): the pairs that can change ℓ(x)."""
        thr = (self.log_tol - ell) / self.beta + self.margin  # (b,)
        aug = np.empty((len(idx), self.x.shape[1] + 2), dtype=np.float32)
        aug[:, :-2], aug[:, -2], aug[:, -1] = self.x32[idx], 0.5 * (self.sq[idx] - thr), 1.0
        return aug

    def run(self, first: int, pool: int) -> np.ndarray:
        ell, n = self.ell, len(self.x)
        self.select(first)
        if self.m == 1:
            return self.out
        for i in range(0, n, 8192):  # blocks keep the temporaries small
            ell[i:i + 8192] = -self.beta * _sq_dist(self.x[i:i + 8192], self.centres[0])
        ell[first] = np.inf
        self.last[:] = 1
        while self.k < self.m:
            n_left = n - self.k
            size = min(pool, n_left)
            if size < n_left:
                part = np.argpartition(ell, size)
                cand, bound = part[:size], ell[part[size]]
                if np.count_nonzero(ell == bound) > 1:  # ties at the boundary: take them all in
                    cand = np.flatnonzero(ell <= bound)
                    above = ell[ell > bound]
                    bound = above.min() if len(above) else np.inf
            else:
                cand, bound = np.flatnonzero(np.isfinite(ell)), np.inf
            stale = cand[self.last[cand] < self.k]
            if len(stale):
                self.refresh(stale)
            self.greedy_on(cand, bound)
        return self.out

    def refresh(self, stale: np.ndarray, block_pairs: int = 1 << 20) -> None:
        """Bring ell[stale] up to date with centres[last[p]:k], exactly and in selection order."""
        ell, last, k = self.ell, self.last, self.k
        stale = stale[np.argsort(last[stale], kind="stable")]
        i = 0
        while i < len(stale):
            rows = max(16, min(len(stale) - i, block_pairs // max(1, k - int(last[stale[i]]))))
            chunk = stale[i:i + rows]  # (b,)
            i += rows
            lo = int(last[chunk[0]])
            r, c = _positive_pairs(self.filter_rows(chunk, ell[chunk]) @ self.caug32[lo:k].T)  # by point, centre
            js = c + lo
            keep = js >= last[chunk][r]
            pts, js = chunk[r[keep]], js[keep]
            v = -self.beta * np.square(self.x[pts] - self.centres[js]).sum(axis=1)  # (h,) exact log K
            _apply_in_order(ell, pts, v, self.log_tol)
        last[stale] = k

    def greedy_on(self, cand: np.ndarray, bound: float) -> None:
        """Greedy on up-to-date candidates while its pick is provably the global argmin (every other point's
        score is at least `bound`)."""
        lc = self.ell[cand]  # (P,) exact scores
        xc = self.x[cand]  # (P, D)
        aug = self.filter_rows(cand, lc)  # (P, D + 2); ℓ only grows, so round-start radii stay valid
        tie_index = None
        while self.k < self.m:
            j = int(np.argmin(lc))
            val = lc[j]
            if val > bound or val == np.inf:
                break
            ties = np.flatnonzero(lc == val)
            if len(ties) > 1:
                j = int(ties[np.argmin(cand[ties])])
            if val == bound:  # a non-candidate with this lower bound and a lower index may come first
                if tie_index is None:
                    others = np.flatnonzero(self.ell == bound)
                    others = others[~np.isin(others, cand)]
                    tie_index = int(others.min()) if len(others) else len(self.x)
                if cand[j] > tie_index:
                    break
            self.select(int(cand[j]))
            lc[j] = np.inf
            if self.k == self.m:
                break
            near = np.flatnonzero(aug @ self.caug32[self.k - 1] > 0)  # (h,) candidates it can change
            v = -self.beta * _sq_dist(xc[near], self.centres[self.k - 1])
            s = lc[near]
            hit = v > s - self.log_tol
            s[hit] = np.logaddexp(s[hit], v[hit])
            lc[near] = s
        self.ell[cand] = lc
        self.last[cand] = self.k


def ladpp_select(features: ArrayLike, m: int, beta: float = DEFAULT_BETA, seed: int = 0, *, standardize: bool = True,
                 pool: int = 4096, log_tol: float = LOG_TOL) -> np.ndarray:
    """LA-DPP greedy selection of m of N points, O(N) memory: (m,) indices in selection order.

    Same rule, first point and result as `greedy_select_full` (log domain). Method (lazy rounds):
      * every point keeps a log score ℓ that is exact for the centres selected before `last` and therefore a
        lower bound of its current score (scores only increase);
      * a round takes the `pool` points of lowest ℓ as candidates and brings them up to date: one float32 matrix
        product per block of candidates against the centres they have not seen flags the pairs with
        ‖x − c‖² < (log_tol − ℓ(x))/β, the only ones that can change ℓ(x), which are then applied exactly;
      * the greedy then runs on the candidates alone (updating them with each new centre) for as long as its
        pick is below the lowest bound of the non-candidates, which makes that pick the global argmin;
      * points far above the frontier are not touched, so the work is well below N·M kernel evaluations.
    """
    x, m, beta = _prepare(features, m, beta, standardize)
    if isinstance(pool, bool) or not isinstance(pool, int | np.integer) or pool < 1:
        raise ConfigError(f"pool (candidates per round) must be an integer >= 1, got {pool!r}")
    if not math.isfinite(log_tol) or log_tol < 40:
        raise ConfigError(f"log_tol must be a finite value >= 40 (float64 resolution is ~36), got {log_tol}")
    with single_threaded_blas():
        return _LazyRounds(x, m, beta, float(log_tol)).run(first_index(len(x), seed), int(pool))


# ---------------------------------------------------------------- quality measures
def selection_log_scores(features: ArrayLike, idx: ArrayLike, beta: float = DEFAULT_BETA, *,
                         standardize: bool = True) -> np.ndarray:
    """(m,) per-step greedy log scores ℓ_k = log Σ_{i<k} K(x_k, x_i) of a selection (ℓ_0 = −inf)."""
    x = zscore(features) if standardize else _check_features(features)
    sel = x[np.asarray(idx, dtype=np.int64)]  # (m, D)
    out = np.full(len(sel), -np.inf)
    for k in range(1, len(sel)):
        out[k] = np.logaddexp.reduce(-beta * _sq_dist(sel[:k], sel[k]))
    return out


def ladpp_log_objective(features: ArrayLike, idx: ArrayLike, beta: float = DEFAULT_BETA, *,
                        standardize: bool = True) -> float:
    """log Σ_{i<j} K(x_i, x_j) over a selection (lower is more diverse); the log of the paper's objective."""
    scores = selection_log_scores(features, idx, beta, standardize=standardize)
    return float(np.logaddexp.reduce(scores))


def min_pairwise_distance(points: ArrayLike) -> float:
    """Smallest distance between two of the (m, D) points (k-d tree, k = 2)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return float("inf")
    dist, _ = cKDTree(points).query(points, k=2)
    return float(dist[:, 1].min())


# ---------------------------------------------------------------- training batches
class LadppBatchSampler:
    """Mini-batches of indices chosen by LA-DPP, for training on imbalanced data.

    Each batch is the greedy selection of `batch_size` points out of a fresh seeded random candidate set of
    `oversample · batch_size` points (drawn without replacement from the whole dataset, or from an LA-DPP pool
    of `pool_size` points selected once at construction with `ladpp_select`). Batches are therefore spread out
    and balanced while still random, and one costs O(oversample · B² · D) (a few ms for B = 256).
    Iterating yields `len(self)` batches per epoch; epoch e uses the generator seeded with (seed, e).

    Args:
        features: (N, D) features (z-scored here when `standardize`).
        batch_size: indices per batch (≤ the candidate pool).
        oversample: candidates per batch = ceil(oversample · batch_size), capped at the pool size.
        beta: kernel sharpness.
        seed: base seed.
        pool_size: size of the LA-DPP pool to draw candidates from; None draws from all N points.
        batches_per_epoch: default N // batch_size (at least 1).
    """

    def __init__(self, features: ArrayLike, batch_size: int, *, oversample: float = 4.0, beta: float = DEFAULT_BETA,
                 seed: int = 0, pool_size: int | None = None, batches_per_epoch: int | None = None,
                 standardize: bool = True):
        x = zscore(features) if standardize else _check_features(features)
        n = len(x)
        first_index(n, seed)  # validates the seed
        if pool_size is not None:
            pool_size = _check_count("pool_size", pool_size, 1, n)
            self.pool = np.sort(ladpp_select(x, pool_size, beta, seed, standardize=False))  # (P,)
        else:
            self.pool = np.arange(n)
        batch_size = _check_count("batch_size", batch_size, 1, len(self.pool))
        _, _, beta = _check_args(x, 1, beta)
        if not math.isfinite(oversample) or oversample < 1:
            raise ConfigError(f"oversample must be a finite value >= 1, got {oversample}")
        self.x, self.batch_size, self.beta, self.seed = x, batch_size, beta, int(seed)
        self.candidates = min(len(self.pool), math.ceil(oversample * batch_size))
        per_epoch = max(1, n // batch_size) if batches_per_epoch is None else batches_per_epoch
        if isinstance(per_epoch, bool) or not isinstance(per_epoch, int | np.integer) or per_epoch < 1:
            raise ConfigError(f"batches_per_epoch must be an integer >= 1, got {batches_per_epoch!r}")
        self.batches_per_epoch = int(per_epoch)
        self.epoch = 0

    def __len__(self) -> int:
        return self.batches_per_epoch

    def batch(self, rng: np.random.Generator) -> np.ndarray:
        """(batch_size,) unique dataset indices: LA-DPP over a random candidate set drawn with `rng`."""
        cand = self.pool[rng.choice(len(self.pool), self.candidates, replace=False)]  # (C,)
        pick = _greedy_stream(self.x[cand], self.batch_size, self.beta, 0, len(cand))
        return cand[pick]

    def __iter__(self) -> Iterator[np.ndarray]:
        rng = np.random.default_rng([self.seed, self.epoch])
        self.epoch += 1
        for _ in range(self.batches_per_epoch):
            yield self.batch(rng)
