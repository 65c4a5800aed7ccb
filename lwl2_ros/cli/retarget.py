"""`lwl2 retarget CLIP --robot R -o OUT`: offline retargeting of a BVH file, DeepMimic clip or mocap bag to a
rosbag2 of sensor_msgs/JointState commands at the robot's control rate, plus the same commands as CSV.

The command stream is the streaming retargeter's (LWL² lookup with the largest feasible k, refined towards
the joint-of-interest targets when feasible, straight-line or pose-graph transitions, velocity/acceleration
limits), so every command was checked for limits and self-collision by capsules and the exact URDF geometry
before it was written. Frames with NaN joints and frames that are implausible for a human (`core/robot/plausibility.py`,
the retargeter node's default bounds) are held through: they keep the last good frame's pose (`held_frames`,
`implausible_frames` in the JSON).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .common import add_lookup_arguments, add_robot_argument, console, lookup_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("clip", help="BVH file, DeepMimic clip (path or name such as 'punch') or mocap bag")
    add_robot_argument(parser)
    add_lookup_arguments(parser)
    parser.add_argument("-o", "--out", type=Path, required=True,
                        help="bag folder to write (OUT.csv is written beside it)")
    parser.add_argument("--method", choices=("lwl2", "ale", "decoder", "ik"), default="lwl2",
                        help="lwl2 (default, checked commands) or a baseline (unchecked, for comparison)")
    parser.add_argument("--models", type=Path, default=None,
                        help="folder holding the <method>/ model folder (default: the shipped models/<robot>/)")
    parser.add_argument("--topic", default="/joint_commands", help="topic of the JointState messages")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


def run(args: argparse.Namespace) -> int:
    import shutil

    from lwl2_ros.core.data.metrics import collision_flags, tracking_error
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.robot.plausibility import implausible_frames
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.bags import write_joint_state_bag
    from lwl2_ros.io.mocap import is_bag, load_clip

    from .main import print_json
    from .methods import MethodRunner, Robot

    out_dir: Path = args.out
    if out_dir.exists():
        if not args.force:
            raise ConfigError(f"{out_dir} exists; pass --force to overwrite it or choose another -o")
        shutil.rmtree(out_dir) if out_dir.is_dir() else out_dir.unlink()
    robot = Robot.load(args.robot)
    kin = robot.kin
    runner = MethodRunner(robot, args.method, args.models, **lookup_options(args))
    # a recorded bag may have frames with NaN joints (occlusions): read them, and hold through them
    skel = load_clip(args.clip, **({"allow_nan": True} if is_bag(Path(args.clip)) else {}))
    kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)  # (T, 7, 3), (T, 2, 3) or None
    good = np.all(np.isfinite(kp), axis=(1, 2))
    if hips is not None:
        good &= np.all(np.isfinite(hips), axis=(1, 2))
    implausible = implausible_frames(kp, hips)  # [(frame, reason)] of the finite frames
    good[[t for t, _ in implausible]] = False
    if implausible:
        console().print(f"{len(implausible)} implausible frames held through (first: frame {implausible[0][0]}, "
                        f"{implausible[0][1]})")
    if not good.any():
        raise ConfigError(f"{args.clip}: no frame has all keypoints finite and plausible for a human; nothing to "
                          "retarget")
    held = held_frames(good)  # (T,) the frame each one is retargeted from
    kp, hips = kp[held], None if hips is None else hips[held]
    targets = TargetBuilder(kin).targets(kp, hips)  # (T, 6, 3)
    stream = runner.run(kp, hips, targets, skel.fps)
    period = kin.spec.control_period_s
    times = np.arange(len(stream.commands)) * period  # (F,)
    velocities = stream.velocities  # (F, n) the limiter's own, as the commands were made
    write_joint_state_bag(out_dir, kin.joint_names, times, stream.commands, velocities, topic=args.topic,
                          storage=args.storage)
    csv = out_dir.with_suffix(".csv") if out_dir.suffix == "" else out_dir.parent / f"{out_dir.stem}.csv"
    np.savetxt(csv, np.column_stack([times, stream.commands]), delimiter=",", fmt="%.6f",
               header=",".join(["t_s", *kin.joint_names]), comments="")
    flags = collision_flags(stream.commands, robot.caps, robot.exact)
    collisions = int(np.any(np.stack(list(flags.values())), axis=0).sum())
    err_mm = float(tracking_error(kin.joi_positions_many(stream.commands), targets[stream.frame_of_tick]).mean() * 1e3)
    result = {"robot": kin.spec.name, "method": args.method, "clip": skel.source, "frames": int(len(kp)),
              "held_frames": int((~good).sum()), "implausible_frames": len(implausible),
              "commands": int(len(stream.commands)), "period_s": period,
              "collision_commands": collisions, "tracking_mm": err_mm, "held": int(stream.held),
              "bag": str(out_dir), "csv": str(csv)}
    console().print(f"{Path(skel.source).name} → {kin.spec.name} ({args.method}): {len(kp)} frames → "
                    f"{len(stream.commands)} commands at {1 / period:.0f} Hz; tracking {err_mm:.0f} mm; "
                    f"{collisions} colliding commands; bag {out_dir}, CSV {csv}")
    if args.json:
        print_json(result)
    return 0


def held_frames(good: np.ndarray) -> np.ndarray:
    """(T,) for each frame the index of the last good frame at or before it (before the first good one: the
    first good one), so a frame with NaN joints holds the pose of the last good frame and the clip keeps its
    timing. good: (T,) bool, at least one True."""
    idx = np.where(good, np.arange(len(good)), -1)
    idx = np.maximum.accumulate(idx)
    idx[idx < 0] = int(np.argmax(good))
    return idx
