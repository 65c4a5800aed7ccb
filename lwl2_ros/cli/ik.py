"""`lwl2 ik --robot R [CLIP ...]`: the IK retargeter's tracking error and speed per clip."""

from __future__ import annotations

import argparse

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("clips", nargs="*", help="BVH files, skeleton bags or DeepMimic clip names "
                                                 "(default: every DeepMimic clip in pybullet_data)")
    parser.add_argument("--velocity-bounded", action="store_true",
                        help="bound each frame's step by the velocity limits (as for streaming)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np
    from rich.table import Table

    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker
    from lwl2_ros.core.robot.ik import IkRetargeter
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.deepmimic import deepmimic_clips
    from lwl2_ros.io.mocap import load_clip

    from .main import print_json

    kin = RobotKinematics(args.robot)
    caps = CapsuleModel(kin)
    exact = CoalExactChecker(kin, caps.urdf)
    ik = IkRetargeter(kin, caps, exact)
    builder = TargetBuilder(kin)
    table = Table(title=f"IK retargeter on {kin.spec.name}")
    for col in ("clip", "frames", "error [mm]", "hands [mm]", "µs/frame", "resolved", "limit viol.", "collisions"):
        table.add_column(col, justify="left" if col == "clip" else "right")
    rows = []
    for clip in args.clips or [str(p) for p in deepmimic_clips()]:
        skel = load_clip(clip)
        targets = builder.skeleton_targets(skel)
        res = ik.retarget(targets, fps=skel.fps if args.velocity_bounded else None)
        joi = kin.joi_positions_many(res.q)
        hands = np.linalg.norm(joi[:, [2, 5]] - targets[:, [2, 5]], axis=2).mean()
        limits = int(sum(not kin.within_limits(q) for q in res.q))
        hits = int(sum(caps.min_distance(q)[0] < caps.margin or exact.in_collision(q) for q in res.q))
        row = {"clip": Path(skel.source).name, "frames": skel.n_frames,
               "error_mm": float(np.nanmean(res.error_m) * 1e3), "hands_mm": float(hands * 1e3),
               "us_per_frame": res.seconds_per_frame * 1e6,
               "resolved": int(res.resolved.sum()), "limit_violations": limits, "collisions": hits}
        rows.append(row)
        table.add_row(row["clip"], str(row["frames"]), f"{row['error_mm']:.1f}", f"{row['hands_mm']:.1f}",
                      f"{row['us_per_frame']:.0f}", str(row["resolved"]), str(limits), str(hits))
    frames = sum(r["frames"] for r in rows)
    overall = {k: sum(r[k] * r["frames"] for r in rows) / frames for k in ("error_mm", "hands_mm", "us_per_frame")}
    out = console()
    out.print(table)
    out.print(f"overall ({frames} frames): error {overall['error_mm']:.1f} mm, hands {overall['hands_mm']:.1f} mm, "
              f"{overall['us_per_frame']:.0f} µs/frame; limit violations "
              f"{sum(r['limit_violations'] for r in rows)}, collisions {sum(r['collisions'] for r in rows)}")
    if args.json:
        print_json({"robot": kin.spec.name, "frames": frames, **overall, "clips": rows,
                    "limit_violations": sum(r["limit_violations"] for r in rows),
                    "collisions": sum(r["collisions"] for r in rows)})
    return 0
