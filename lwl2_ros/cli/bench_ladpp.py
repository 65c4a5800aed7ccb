"""`lwl2 bench ladpp`: LA-DPP selection of M of N feasible robot poses (eq. 14 hand features) by ours (lazy
rounds, O(N) memory) and by the paper's block / divide-and-conquer scheme, in one run: time, added memory
(tracemalloc peak, in a second run so that tracing does not slow the timed one), and spread (minimum pairwise
distance) against a random selection and against the plain full-kernel greedy on a subset."""

from __future__ import annotations

import argparse
import gc
import hashlib
import os
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .common import add_robot_argument, console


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


def _timed(fn: Callable[[], np.ndarray]) -> tuple[np.ndarray, float]:
    gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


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

    n, m, beta, seed = args.n, args.m, args.beta, args.seed
    if n < 2:
        raise ConfigError(f"--n must be >= 2, got {n}")
    if not 2 <= m <= n:
        raise ConfigError(f"--m must be in [2, --n={n}], got {m}")
    if not np.isfinite(beta) or beta <= 0:
        raise ConfigError(f"--beta must be a finite value > 0, got {beta}")
    if args.exact_n < 2:
        raise ConfigError(f"--exact-n must be >= 2, got {args.exact_n}")
    kin = RobotKinematics(args.robot)
    poses, poses_s, cached = feasible_poses_cached(kin, n, seed, not args.no_cache)
    t0 = time.perf_counter()
    features = hand_pose_features(kin, poses)  # (N, D)
    features_s = time.perf_counter() - t0
    z = zscore(features)  # (N, D): the space of the selection, where spreads are measured

    ours, ours_s = _timed(lambda: ladpp_select(features, m, beta, seed))
    ours_peak = _peak_mb(lambda: ladpp_select(features, m, beta, seed))
    paper, paper_s = _timed(lambda: paper_block_select(features, m, beta, seed))
    paper_peak = _peak_mb(lambda: paper_block_select(features, m, beta, seed))
    rng = np.random.default_rng([seed, 2])
    random_pick = rng.choice(n, m, replace=False)
    ours_min, paper_min, random_min = (min_pairwise_distance(z[i]) for i in (ours, paper, random_pick))

    exact_n = min(args.exact_n, n)
    exact_m = max(2, min(exact_n, round(m * exact_n / n)))
    sub = np.sort(rng.choice(n, exact_n, replace=False))
    exact, exact_s = _timed(lambda: greedy_select_full(z[sub], exact_m, beta, seed, standardize=False))
    ours_sub, ours_sub_s = _timed(lambda: ladpp_select(z[sub], exact_m, beta, seed, standardize=False))
    exact_min, ours_sub_min = min_pairwise_distance(z[sub][exact]), min_pairwise_distance(z[sub][ours_sub])
    exact_obj = ladpp_log_objective(z[sub], exact, beta, standardize=False)
    ours_sub_obj = ladpp_log_objective(z[sub], ours_sub, beta, standardize=False)

    result = {
        "robot": kin.spec.name, "n": n, "m": m, "beta": beta, "seed": seed, "feature_dim": int(features.shape[1]),
        "poses_s": poses_s, "poses_cached": cached, "features_s": features_s,
        "ours_s": ours_s, "ours_peak_mb": ours_peak, "paper_s": paper_s, "paper_peak_mb": paper_peak,
        "ours_min_dist": ours_min, "paper_min_dist": paper_min, "random_min_dist": random_min,
        "exact_min_dist": exact_min, "exact_n": exact_n, "exact_m": exact_m, "exact_s": exact_s,
        "ours_subset_s": ours_sub_s, "ours_subset_min_dist": ours_sub_min,
        "exact_match": bool(np.array_equal(exact, ours_sub)),
        "exact_log_objective": exact_obj, "ours_subset_log_objective": ours_sub_obj,
        "paper_over_ours_time": paper_s / ours_s, "ours_over_random_min_dist": ours_min / random_min,
        "same_as_paper_fraction": float(np.isin(ours, paper).mean()),
    }
    _print_table(result, kin.spec.name)
    if args.json:
        print_json(result)
    return 0


def _print_table(r: dict, robot: str) -> None:
    from rich.table import Table

    out = console()
    source = "cache" if r["poses_cached"] else f"generated in {r['poses_s']:.1f} s"
    out.print(f"{r['n']} feasible {robot} poses ({source}; not timed), eq. 14 features "
              f"({r['feature_dim']}-D, {r['features_s']:.1f} s), z-scored, β = {r['beta']:g}, seed {r['seed']}")
    table = Table(title=f"LA-DPP: select {r['m']} of {r['n']}")
    for col in ("scheme", "time (s)", "added memory (MiB)", "min pairwise distance", "× random"):
        table.add_column(col, justify="left" if col == "scheme" else "right")
    rnd = r["random_min_dist"]
    table.add_row("ours (lazy rounds, O(N) memory)", f"{r['ours_s']:.2f}", f"{r['ours_peak_mb']:.0f}",
                  f"{r['ours_min_dist']:.3f}", f"{r['ours_min_dist'] / rnd:.2f}")
    table.add_row("paper (block kernel, divide & conquer)", f"{r['paper_s']:.2f}", f"{r['paper_peak_mb']:.0f}",
                  f"{r['paper_min_dist']:.3f}", f"{r['paper_min_dist'] / rnd:.2f}")
    table.add_row("random", "", "", f"{rnd:.3f}", "1.00")
    table.add_row(f"plain full-kernel greedy, {r['exact_m']} of {r['exact_n']}", f"{r['exact_s']:.2f}", "",
                  f"{r['exact_min_dist']:.3f}", "")
    table.add_row(f"ours on that subset ({'identical' if r['exact_match'] else 'differs'})",
                  f"{r['ours_subset_s']:.2f}", "", f"{r['ours_subset_min_dist']:.3f}", "")
    out.print(table)
    out.print(f"paper / ours time: {r['paper_over_ours_time']:.1f}×;  ours / random min distance: "
              f"{r['ours_over_random_min_dist']:.2f}×;  log objective on the subset: exact "
              f"{r['exact_log_objective']:.2f}, ours {r['ours_subset_log_objective']:.2f}")
