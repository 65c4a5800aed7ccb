"""`lwl2 bench collision`: the same random poses checked by ours (the native extension and the Python path over coal
through Pinocchio: one pose, many poses, the full feasibility check), the numpy segment reference, python-fcl on the
same capsules and PyBullet getClosestPoints, in one run; per-pose cost (best of `--repeat` loops, every row),
ratios and the largest disagreement. Every row names the code that ran (`impl`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from .common import add_robot_argument, console
from .speed_ref import DEFAULT_BEST_OF, SpeedRef, best_of

IMPLS = {  # what each `impl` of the rows runs
    "native": "the C++ extension (lwl2_ros.core._native): Pinocchio FK + coal distances in one call",
    "python+coal": "Python calling Pinocchio's computeDistances (coal) once per pose",
    "python+numpy": "Python FK through Pinocchio + numpy segment distances (closest_points_batch)",
    "python-fcl": "python-fcl distance on the same capsules, pose by pose",
    "pybullet": "PyBullet getClosestPoints on the same capsules, pose by pose",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--poses", type=int, default=2000, help="random poses for ours and numpy (default 2000)")
    parser.add_argument("--peer-poses", type=int, default=300,
                        help="poses for the slow peers python-fcl and PyBullet (default 300)")
    parser.add_argument("--repeat", type=int, default=DEFAULT_BEST_OF,
                        help=f"loops over the poses per row; each row reports its fastest (default {DEFAULT_BEST_OF})")
    parser.add_argument("--seed", type=int, default=0)


def _per_pose_us(fn: Callable[[np.ndarray], object], poses: np.ndarray, repeat: int) -> float:
    """Best of `repeat` loops of fn over the poses, in µs per pose."""
    def loop() -> None:
        for q in poses:
            fn(q)

    return best_of(loop, repeat)[1] / len(poses) * 1e6


def _batch_us(fn: Callable[[np.ndarray], object], poses: np.ndarray, repeat: int) -> float:
    """Best of `repeat` calls of fn on all the poses at once, in µs per pose."""
    return best_of(lambda: fn(poses), repeat)[1] / len(poses) * 1e6


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core import native as native_ext
    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.fcl_capsules import FclCapsuleChecker
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker
    from lwl2_ros.sim.capsule_scene import PyBulletCapsuleChecker

    from .main import print_json

    if args.poses < 1 or args.peer_poses < 1 or args.repeat < 1:
        raise ConfigError(f"--poses, --peer-poses and --repeat must be >= 1, got {args.poses}, {args.peer_poses}, "
                          f"{args.repeat}")
    speed = SpeedRef()
    kin = RobotKinematics(args.robot)
    caps = CapsuleModel(kin)
    python_feas = FeasibilityChecker(kin, caps, native=False)
    native_feas = FeasibilityChecker(kin, caps, python_feas.exact, native=True) if native_ext.available() else None
    rng = np.random.default_rng(args.seed)
    poses = kin.random_poses(args.poses, rng)  # (n_poses, n_joints)
    peer = poses[: min(args.peer_poses, len(poses))]
    margin, n = caps.margin, args.repeat
    reference = np.array([caps.reference_distances(q) for q in poses])  # (n_poses, n_pairs)
    ref_min = reference.min(axis=1)
    rows: list[dict] = []

    def row(key: str, what: str, impl: str, us: float, count: int, diff: float | None) -> None:
        rows.append({"key": key, "what": what, "impl": impl, "us_per_pose": us, "poses": count, "best_of": n,
                     "max_abs_diff_m": diff})

    if native_feas is not None:
        robot = native_feas.native
        native_min = np.array([robot.min_distance(q)[0] for q in poses])
        row("native_single_us", "one pose: verdict + min distance", "native",
            _per_pose_us(lambda q: robot.min_distance(q)[0] >= margin, poses, n), len(poses),
            float(np.abs(native_min - ref_min).max()))
    ours_all = caps.distances_many(poses)  # (n_poses, n_pairs)
    row("ours_single_us", "one pose: verdict + min distance", "python+coal",
        _per_pose_us(lambda q: caps.min_distance(q)[0] >= margin, poses, n), len(poses),
        float(np.abs(ours_all - reference).max()))
    row("ours_us_per_pose", "many poses: min distance (one loop)", "python+coal",
        _batch_us(caps.min_distance_many, poses, n), len(poses),
        float(np.abs(caps.min_distance_many(poses) - ref_min).max()))
    if native_feas is not None:
        row("feasible_us", "one pose: limits + capsules + exact", "native",
            _per_pose_us(native_feas.is_feasible, poses, n), len(poses), None)
    row("python_feasible_us", "one pose: limits + capsules + exact", "python+coal",
        _per_pose_us(python_feas.is_feasible, poses, n), len(poses), None)
    row("numpy_us_per_pose", "one pose: all pairs (reference)", "python+numpy",
        _per_pose_us(caps.reference_distances, poses, n), len(poses), 0.0)
    fcl_caps = FclCapsuleChecker(caps)
    row("fcl_us_per_pose", "one pose: all pairs", "python-fcl", _per_pose_us(fcl_caps.distances, peer, n),
        len(peer), float(max(np.abs(fcl_caps.distances(q) - caps.reference_distances(q)).max() for q in peer)))
    pyb = PyBulletCapsuleChecker(caps)
    try:
        row("pybullet_us_per_pose", "one pose: all pairs", "pybullet",
            _per_pose_us(pyb.distances, peer, n), len(peer),
            float(max(np.abs(pyb.distances(q) - caps.reference_distances(q)).max() for q in peer)))
    finally:
        pyb.close()
    colliding = float(np.mean(ref_min < margin))
    exact_rate = float(np.mean([python_feas.exact.in_collision(q) for q in poses]))
    speed.finish()
    result = _result(kin.spec.name, caps, len(poses), len(peer), n, rows, colliding, exact_rate)
    result.update(speed.fields())
    _print_table(result, speed.line())
    if args.json:
        print_json(result)
    return 0


def _result(robot: str, caps, n_poses: int, n_peer: int, repeat: int, rows: list[dict], colliding: float,
            exact_rate: float) -> dict:
    """The JSON: the rows, each figure under its key with its `impl` in `field_impl`, the ratios to ours in Python
    (`python+coal`, one pose per call)."""
    by_key = {r["key"]: r for r in rows}
    us = {"native_single_us": None, **{k: r["us_per_pose"] for k, r in by_key.items()}}
    field_impl = {k: r["impl"] for k, r in by_key.items()}
    if "feasible_us" not in by_key:  # the Python path only (LWL2_NATIVE=0): the verdict the nodes then use
        us["feasible_us"], field_impl["feasible_us"] = us["python_feasible_us"], "python+coal"
    diff = {k: r["max_abs_diff_m"] for k, r in by_key.items()}
    single = us["ours_single_us"]
    return {
        "robot": robot, "pairs": len(caps.pairs), "poses": n_poses, "peer_poses": n_peer, "best_of": repeat,
        "rows": rows, "impls": IMPLS, "field_impl": field_impl, **us,
        "max_abs_diff_m": diff["ours_single_us"], "min_distance_abs_diff_m": diff["ours_us_per_pose"],
        "native_max_abs_diff_m": diff.get("native_single_us"),
        "fcl_max_abs_diff_m": diff["fcl_us_per_pose"], "pybullet_max_abs_diff_m": diff["pybullet_us_per_pose"],
        "fcl_over_ours": us["fcl_us_per_pose"] / single, "pybullet_over_ours": us["pybullet_us_per_pose"] / single,
        "numpy_over_ours": us["numpy_us_per_pose"] / single,
        "capsule_collision_rate": colliding, "exact_collision_rate": exact_rate,
    }


def _print_table(r: dict, speed_line: str) -> None:
    from rich.table import Table

    out = console()
    table = Table(title=f"Self-collision check, {r['robot']}: {r['pairs']} capsule pairs, {r['poses']} random poses "
                        f"({r['peer_poses']} for the peers); every row the best of {r['best_of']} loops")
    for col in ("what", "impl", "poses", "µs / pose", "× python+coal one pose", "max |Δd| vs numpy [m]"):
        table.add_column(col, justify="left" if col in ("what", "impl") else "right")
    single = r["ours_single_us"]
    for row in r["rows"]:
        diff = row["max_abs_diff_m"]
        table.add_row(row["what"], row["impl"], str(row["poses"]), f"{row['us_per_pose']:.1f}",
                      f"{row['us_per_pose'] / single:.2f}", "" if diff is None else f"{diff:.2e}")
    out.print(table)
    out.print(f"colliding: capsules {r['capsule_collision_rate']:.1%}, exact geometry {r['exact_collision_rate']:.1%} "
              "of the random poses")
    out.print(speed_line)
