"""`lwl2 bench ladpp`: LA-DPP selection of M of N feasible robot poses (eq. 14 hand features) by ours (lazy
rounds, O(N) memory) and by the paper's block / divide-and-conquer scheme, in one run: time (best of `--repeat`
runs, every timed row), added memory (tracemalloc peak, in a further run so that tracing does not slow the timed
ones), and spread (minimum pairwise distance) against a random selection and against the plain full-kernel greedy
on a subset. Every row runs numpy on OpenBLAS with one thread (ours sets it itself; the others run under the
same setting, so the ratios compare algorithms, not threading) and names its code (`impl`)."""

from __future__ import annotations

import argparse
import ctypes
import gc
import hashlib
import os
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .common import add_robot_argument, console
from .speed_ref import DEFAULT_BEST_OF, SpeedRef, best_of

BLAS_GETTERS = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads", "openblas_get_num_threads")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--n", type=int, default=200000, help="feasible random poses to select from (default 200000)")
    parser.add_argument("--m", type=int, default=10000, help="poses to select (default 10000)")
    parser.add_argument("--beta", type=float, default=100.0, help="kernel sharpness β on z-scored features")
    parser.add_argument("--seed", type=int, default=0, help="seed of the poses, the first point and the subsets")
    parser.add_argument("--exact-n", type=int, default=5000,
                        help="subset on which the plain full-kernel greedy runs, for quality (default 5000)")
    parser.add_argument("--no-cache", action="store_true",
                        help="generate the poses even when ~/.cache/lwl2 (or $LWL2_CACHE_DIR) has them")
    parser.add_argument("--repeat", type=int, default=DEFAULT_BEST_OF,
                        help=f"runs of each timed row; each reports its fastest (default {DEFAULT_BEST_OF})")


def cache_dir() -> Path:
    """Where generated pose sets are kept: $LWL2_CACHE_DIR, else ~/.cache/lwl2."""
    return Path(os.environ.get("LWL2_CACHE_DIR") or Path.home() / ".cache" / "lwl2")


def _robot_digest(kin) -> str:
    """Hash of the files that decide feasibility, so that a changed robot never reuses stale poses."""
    digest = hashlib.sha256()
    for path in (kin.spec.folder / "robot.yaml", kin.spec.urdf_path, kin.spec.capsules_path):
        digest.update(path.read_bytes() if path.is_file() else str(path).encode())
    return digest.hexdigest()[:12]


def feasible_poses_cached(kin, n: int, seed: int, use_cache: bool = True) -> tuple[np.ndarray, float, bool]:
    """(n, n_joints) feasible poses, seconds spent generating them (0 when read), whether they came from the cache."""
    from lwl2_ros.core.retarget.pose_features import feasible_random_poses

    path = cache_dir() / f"feasible_{kin.spec.name}_n{n}_seed{seed}_{_robot_digest(kin)}.npy"
    if use_cache and path.is_file():
        poses = np.load(path)
        if poses.shape == (n, kin.n):
            return poses, 0.0, True
    t0 = time.perf_counter()
    poses = feasible_random_poses(kin, n, seed, progress=True)
    elapsed = time.perf_counter() - t0
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".tmp{os.getpid()}.npy")
            np.save(tmp, poses)
            tmp.replace(path)
        except OSError:
            pass  # a read-only home only costs the next run the generation time
    return poses, elapsed, False


def blas_threads() -> dict[str, int]:
    """The thread count of each OpenBLAS library loaded in this process (file name → threads; {} when none is)."""
    with open("/proc/self/maps") as maps:
        libs = sorted({line.split()[-1] for line in maps if "openblas" in line and ".so" in line})
    counts = {}
    for lib in libs:
        handle = ctypes.CDLL(lib)
        getter = next((getattr(handle, name) for name in BLAS_GETTERS if hasattr(handle, name)), None)
        if getter is not None:
            counts[Path(lib).name] = int(getter())
    return counts


def _peak_mb(fn: Callable[[], np.ndarray]) -> float:
    """Peak of the memory allocated while fn runs (tracemalloc sees numpy's buffers), in MiB."""
    gc.collect()
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.data import ladpp
    from lwl2_ros.core.data.ladpp import (
        greedy_select_full,
        ladpp_log_objective,
        ladpp_select,
        min_pairwise_distance,
        paper_block_select,
        zscore,
    )
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.retarget.pose_features import hand_pose_features
    from lwl2_ros.core.robot.kinematics import RobotKinematics

    from .main import print_json

    n, m, beta, seed, repeat = args.n, args.m, args.beta, args.seed, args.repeat
    if n < 2:
        raise ConfigError(f"--n must be >= 2, got {n}")
    if not 2 <= m <= n:
        raise ConfigError(f"--m must be in [2, --n={n}], got {m}")
    if not np.isfinite(beta) or beta <= 0:
        raise ConfigError(f"--beta must be a finite value > 0, got {beta}")
    if args.exact_n < 2 or repeat < 1:
        raise ConfigError(f"--exact-n must be >= 2 and --repeat >= 1, got {args.exact_n} and {repeat}")
    speed = SpeedRef()
    kin = RobotKinematics(args.robot)
    poses, poses_s, cached = feasible_poses_cached(kin, n, seed, not args.no_cache)
    t0 = time.perf_counter()
    features = hand_pose_features(kin, poses)  # (N, D)
    features_s = time.perf_counter() - t0
    z = zscore(features)  # (N, D): the space of the selection, where spreads are measured
    rng = np.random.default_rng([seed, 2])
    random_pick = rng.choice(n, m, replace=False)
    exact_n = min(args.exact_n, n)
    exact_m = max(2, min(exact_n, round(m * exact_n / n)))
    sub = np.sort(rng.choice(n, exact_n, replace=False))
    runs = {  # row → (its code, the call)
        "ours": ("numpy: ladpp_select", lambda: ladpp_select(features, m, beta, seed)),
        "paper": ("numpy: paper_block_select", lambda: paper_block_select(features, m, beta, seed)),
        "exact": ("numpy: greedy_select_full", lambda: greedy_select_full(z[sub], exact_m, beta, seed,
                                                                         standardize=False)),
        "ours_subset": ("numpy: ladpp_select", lambda: ladpp_select(z[sub], exact_m, beta, seed, standardize=False)),
    }
    default_threads = blas_threads()
    with ladpp.single_threaded_blas():  # the setting ladpp_select runs under, for every row
        threads = blas_threads()
        timed = {name: best_of(call, repeat) for name, (_, call) in runs.items()}
        peaks = {name: _peak_mb(runs[name][1]) for name in ("ours", "paper")}
    picks = {name: idx for name, (idx, _) in timed.items()}
    ours, paper, exact, ours_sub = (picks[k] for k in ("ours", "paper", "exact", "ours_subset"))
    ours_min, paper_min, random_min = (min_pairwise_distance(z[i]) for i in (ours, paper, random_pick))
    exact_min, ours_sub_min = min_pairwise_distance(z[sub][exact]), min_pairwise_distance(z[sub][ours_sub])
    exact_obj = ladpp_log_objective(z[sub], exact, beta, standardize=False)
    ours_sub_obj = ladpp_log_objective(z[sub], ours_sub, beta, standardize=False)
    secs = {name: s for name, (_, s) in timed.items()}
    thread_text = _threads_text(threads)
    rows = [{"name": name, "impl": runs[name][0], "s": secs[name], "best_of": repeat, "blas_threads": thread_text,
             "peak_mb": peaks.get(name), "min_dist": d}
            for name, d in (("ours", ours_min), ("paper", paper_min), ("exact", exact_min),
                            ("ours_subset", ours_sub_min))]
    rows.insert(2, {"name": "random", "impl": "numpy: Generator.choice", "s": None, "best_of": None,
                    "blas_threads": None, "peak_mb": None, "min_dist": random_min})
    speed.finish()
    result = {
        "robot": kin.spec.name, "n": n, "m": m, "beta": beta, "seed": seed, "feature_dim": int(features.shape[1]),
        "poses_s": poses_s, "poses_cached": cached, "features_s": features_s, "best_of": repeat, "rows": rows,
        "blas_threads": threads, "blas_threads_default": default_threads,
        "ours_s": secs["ours"], "ours_peak_mb": peaks["ours"],
        "paper_s": secs["paper"], "paper_peak_mb": peaks["paper"],
        "ours_min_dist": ours_min, "paper_min_dist": paper_min, "random_min_dist": random_min,
        "exact_min_dist": exact_min, "exact_n": exact_n, "exact_m": exact_m, "exact_s": secs["exact"],
        "ours_subset_s": secs["ours_subset"], "ours_subset_min_dist": ours_sub_min,
        "exact_match": bool(np.array_equal(exact, ours_sub)),
        "exact_log_objective": exact_obj, "ours_subset_log_objective": ours_sub_obj,
        "paper_over_ours_time": secs["paper"] / secs["ours"], "ours_over_random_min_dist": ours_min / random_min,
        "same_as_paper_fraction": float(np.isin(ours, paper).mean()), **speed.fields(),
    }
    _print_table(result, kin.spec.name, speed.line())
    if args.json:
        print_json(result)
    return 0


def _threads_text(threads: dict[str, int]) -> str:
    """The BLAS threading of a row, e.g. "OpenBLAS 1 thread" ("no OpenBLAS loaded" when there is none)."""
    counts = sorted(set(threads.values()))
    if not counts:
        return "no OpenBLAS loaded"
    return f"OpenBLAS {'/'.join(map(str, counts))} thread{'s' if counts != [1] else ''}"


ROW_LABELS = {"ours": "ours (lazy rounds, O(N) memory)", "paper": "paper (blocks, divide & conquer)",
              "random": "random", "exact": "full-kernel greedy, {exact_m} of {exact_n}",
              "ours_subset": "ours, same subset ({same})"}


def _print_table(r: dict, robot: str, speed_line: str) -> None:
    from rich.table import Table

    out = console()
    source = "cache" if r["poses_cached"] else f"generated in {r['poses_s']:.1f} s"
    out.print(f"{r['n']} feasible {robot} poses ({source}; not timed), eq. 14 features "
              f"({r['feature_dim']}-D, {r['features_s']:.1f} s), z-scored, β = {r['beta']:g}, seed {r['seed']}")
    threads, default = _threads_text(r["blas_threads"]), _threads_text(r["blas_threads_default"])
    table = Table(title=f"LA-DPP: select {r['m']} of {r['n']}; every time the best of {r['best_of']} runs, "
                        f"{threads} (default here: {default})")
    for col in ("scheme", "impl", "time (s)", "added MiB", "min pair distance", "× random"):
        table.add_column(col, justify="left" if col in ("scheme", "impl") else "right")
    rnd = r["random_min_dist"]
    same = "identical" if r["exact_match"] else "differs"
    for row in r["rows"]:
        ratio = "" if row["name"] in ("exact", "ours_subset") else f"{row['min_dist'] / rnd:.2f}"
        table.add_row(ROW_LABELS[row["name"]].format(exact_m=r["exact_m"], exact_n=r["exact_n"], same=same),
                      row["impl"], "" if row["s"] is None else f"{row['s']:.2f}",
                      "" if row["peak_mb"] is None else f"{row['peak_mb']:.0f}", f"{row['min_dist']:.3f}", ratio)
    out.print(table)
    out.print(f"paper / ours time: {r['paper_over_ours_time']:.1f}×;  ours / random min distance: "
              f"{r['ours_over_random_min_dist']:.2f}×;  log objective on the subset: exact "
              f"{r['exact_log_objective']:.2f}, ours {r['ours_subset_log_objective']:.2f}")
    out.print(speed_line)
