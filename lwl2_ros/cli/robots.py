"""`lwl2 robots`: the robot folders found, with their joints, limits, capsules and checked pairs."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("names", nargs="*", help="robots to describe (default: all found)")
    parser.add_argument("--pairs", action="store_true", help="also list checked and excluded pairs")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.robot.robot_spec import available_robots

    from .common import console
    from .main import print_json

    out = console()
    summary = {}
    for name in args.names or available_robots():
        kin = RobotKinematics(name)
        caps = CapsuleModel(kin)
        exact = CoalExactChecker(kin, caps.urdf)
        out.print(f"[bold]{kin.spec.name}[/bold]: {kin.spec.title}  ({kin.spec.folder})")
        for j, lo, hi, v in zip(kin.joint_names, kin.lower, kin.upper, kin.velocity_limit):
            out.print(f"  {j:<16} [{np.degrees(lo):7.1f}, {np.degrees(hi):7.1f}] deg  {v:.1f} rad/s")
        out.print(f"  capsules: {len(caps.capsules)}, checked capsule pairs: {len(caps.pairs)} "
                  f"(excluded {len(caps.selection.excluded)}); exact geometry objects: {len(exact.names)}, "
                  f"checked pairs: {len(exact.pairs)}")
        if args.pairs:
            for a, b, why in caps.selection.excluded:
                out.print(f"    excluded {a}|{b}: {why}")
        summary[kin.spec.name] = {"joints": list(kin.joint_names), "capsules": len(caps.capsules),
                                  "pairs": len(caps.pairs), "exact_pairs": len(exact.pairs)}
    if args.json:
        print_json({"robots": summary})
    return 0
