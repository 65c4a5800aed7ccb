"""`lwl2 bench collision`: the same random poses checked by ours (coal through Pinocchio: one pose, many
poses, the full feasibility check), the numpy segment reference, python-fcl on the same capsules and
PyBullet getClosestPoints, in one run; per-pose cost, ratios and the largest disagreement."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--poses", type=int, default=2000, help="random poses for ours and numpy (default 2000)")
    parser.add_argument("--peer-poses", type=int, default=300,
                        help="poses for the slow peers python-fcl and PyBullet (default 300)")
    parser.add_argument("--seed", type=int, default=0)


def _per_pose_us(fn, poses: np.ndarray, repeats: int = 3) -> float:
    """Best of `repeats` loops, in µs per pose."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for q in poses:
            fn(q)
        best = min(best, time.perf_counter() - t0)
    return best / len(poses) * 1e6


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.fcl_capsules import FclCapsuleChecker
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker
    from lwl2_ros.sim.capsule_scene import PyBulletCapsuleChecker

    from .main import print_json

    if args.poses < 1 or args.peer_poses < 1:
        raise ConfigError(f"--poses and --peer-poses must be >= 1, got {args.poses}, {args.peer_poses}")
    kin = RobotKinematics(args.robot)
    caps = CapsuleModel(kin)
    feas = FeasibilityChecker(kin, caps)
    rng = np.random.default_rng(args.seed)
    poses = kin.random_poses(args.poses, rng)  # (n_poses, n_joints)
    peer = poses[: min(args.peer_poses, len(poses))]
    margin = caps.margin

    def ours_single(q):
        return caps.min_distance(q)[0] >= margin  # verdict + minimum signed distance, FK included

    single_us = _per_pose_us(ours_single, poses)
    t0 = time.perf_counter()
    ours_min = caps.min_distance_many(poses)
    many_us = (time.perf_counter() - t0) / len(poses) * 1e6
    feasible_us = _per_pose_us(feas.is_feasible, poses)
    numpy_us = _per_pose_us(caps.reference_distances, poses, repeats=1)
    ours_all = caps.distances_many(poses)  # (n_poses, n_pairs)
    reference = np.array([caps.reference_distances(q) for q in poses])
    max_diff = float(np.abs(ours_all - reference).max())
    min_diff = float(np.abs(ours_min - reference.min(axis=1)).max())

    fcl_caps = FclCapsuleChecker(caps)
    fcl_us = _per_pose_us(fcl_caps.distances, peer, repeats=1)
    fcl_diff = float(max(np.abs(fcl_caps.distances(q) - caps.reference_distances(q)).max() for q in peer))
    pyb = PyBulletCapsuleChecker(caps)
    try:
        pyb_us = _per_pose_us(pyb.distances, peer, repeats=1)
        pyb_diff = float(max(np.abs(pyb.distances(q) - caps.reference_distances(q)).max() for q in peer))
    finally:
        pyb.close()
    colliding = float(np.mean(ours_min < margin))
    exact_rate = float(np.mean([feas.exact.in_collision(q) for q in poses]))

    result = {
        "robot": kin.spec.name, "pairs": len(caps.pairs), "poses": len(poses), "peer_poses": len(peer),
        "ours_single_us": single_us, "ours_us_per_pose": many_us, "feasible_us": feasible_us,
        "numpy_us_per_pose": numpy_us, "fcl_us_per_pose": fcl_us, "pybullet_us_per_pose": pyb_us,
        "max_abs_diff_m": max_diff, "min_distance_abs_diff_m": min_diff,
        "fcl_max_abs_diff_m": fcl_diff, "pybullet_max_abs_diff_m": pyb_diff,
        "fcl_over_ours": fcl_us / single_us, "pybullet_over_ours": pyb_us / single_us,
        "numpy_over_ours": numpy_us / single_us,
        "capsule_collision_rate": colliding, "exact_collision_rate": exact_rate,
    }
    out = console()
    from rich.table import Table

    table = Table(title=f"Self-collision check, {kin.spec.name}: {len(caps.pairs)} capsule pairs, "
                        f"{len(poses)} random poses ({len(peer)} for the peers)")
    for col in ("engine", "µs / pose", "× ours (single)", "max |Δd| vs numpy [m]"):
        table.add_column(col, justify="right" if col != "engine" else "left")
    rows = [("ours: verdict + min distance, one pose (coal)", single_us, max_diff),
            ("ours: many poses (coal)", many_us, min_diff),
            ("ours: full feasibility (limits+capsules+exact)", feasible_us, None),
            ("numpy segment reference", numpy_us, 0.0),
            ("python-fcl, same capsules", fcl_us, fcl_diff),
            ("PyBullet getClosestPoints, same capsules", pyb_us, pyb_diff)]
    for name, us, diff in rows:
        table.add_row(name, f"{us:.1f}", f"{us / single_us:.1f}", "" if diff is None else f"{diff:.2e}")
    out.print(table)
    out.print(f"colliding: capsules {colliding:.1%}, exact geometry {exact_rate:.1%} of the random poses")
    if args.json:
        print_json(result)
    return 0
