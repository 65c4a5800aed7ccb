"""`lwl2 check`: is a joint pose safe to command? Limits, capsules, exact geometry (coal and python-fcl)."""

from __future__ import annotations

import argparse

from .common import add_robot_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("values", nargs="*", type=float,
                        help="joint values [rad] in the robot's controlled-joint order (default: the zero pose)")
    parser.add_argument("--resolve", action="store_true", help="if it collides, push it out and print the result")


def run(args: argparse.Namespace) -> int:

    from lwl2_ros.core.collision.resolve import resolve
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker

    from .main import print_json

    kin = RobotKinematics(args.robot)
    q = kin.check_pose(args.values or kin.neutral(), "pose", limits=False)
    feas = FeasibilityChecker(kin, second_opinion=True)
    report = feas.check(q)
    print(f"{kin.spec.name}: {'FEASIBLE' if report.ok else 'NOT FEASIBLE'}; "
          f"minimum capsule clearance {report.min_distance * 1e3:.1f} mm")
    for reason in report.reasons:
        print(f"  {reason}")
    result = {"ok": report.ok, "min_distance_m": report.min_distance, "reasons": report.reasons}
    if args.resolve and not report.ok:
        res = resolve(feas.capsules, q, feas.exact)
        print(f"resolved in {res.iterations} iterations, moved {res.moved:.3f} rad, clearance "
              f"{res.min_distance * 1e3:.1f} mm:\n  " + " ".join(f"{v:.4f}" for v in res.q))
        result["resolved"] = res.q.tolist()
    if args.json:
        print_json(result)
    return 0 if report.ok or args.resolve else 3
