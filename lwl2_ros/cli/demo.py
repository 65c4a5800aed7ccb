"""`lwl2 demo`: the main job on built-in defaults. A bundled DeepMimic clip is retargeted onto a robot
(simulated Theo by default), streamed at the control rate through the velocity/acceleration limiter
with every command checked (limits, capsules, exact geometry by coal and python-fcl), replayed in
PyBullet (DIRECT), recorded to a rosbag2, and written up as a report with plots and an animated GIF
of the robot next to the human skeleton.

Until the shipped LWL² model lands (issue: LWL² retargeting), the per-frame targets come from the IK
retargeter; the command stream, the checks, the simulation and the report are the real ones.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--clip", default="humanoid3d_punch",
                        help="mocap clip: DeepMimic name (punch, dance_b, ...), BVH file or skeleton bag")
    parser.add_argument("--out", type=Path, default=Path("lwl2_out/demo"), help="report folder")
    parser.add_argument("--loops", type=int, default=2, help="play the clip this many times (default 2)")
    parser.add_argument("--gif-fps", type=float, default=12.0, help="frame rate of the animated GIF")
    parser.add_argument("--no-gif", action="store_true", help="skip the animation (faster)")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.capsules import CapsuleModel
    from lwl2_ros.core.command_stream import CommandLimiter
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.exact_collision import CoalExactChecker, FclExactChecker
    from lwl2_ros.core.feasibility import FeasibilityChecker
    from lwl2_ros.core.features import skeleton_hip_line
    from lwl2_ros.core.ik import IkRetargeter
    from lwl2_ros.core.kinematics import RobotKinematics
    from lwl2_ros.core.targets import TargetBuilder
    from lwl2_ros.io.bags import write_joint_state_bag
    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.sim.pybullet_robot import PyBulletRobot
    from lwl2_ros.sim.render import plot_timeseries, render_animation, render_strip

    from .main import print_json

    if args.loops < 1:
        raise ConfigError(f"--loops must be >= 1, got {args.loops}")
    out = console()
    started = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    kin = RobotKinematics(args.robot)
    caps = CapsuleModel(kin)
    exact = CoalExactChecker(kin, caps.urdf)
    checker = FeasibilityChecker(kin, caps, exact)
    second = FclExactChecker(kin, exact)
    skel = load_clip(args.clip)
    keypoints = np.concatenate([skel.keypoint_positions()] * args.loops)  # (T, 7, 3)
    hips = skeleton_hip_line(skel)  # (T0, 2, 3) or None
    hip_line = None if hips is None else np.concatenate([hips] * args.loops)
    out.print(f"clip {skel.source}: {skel.n_frames} frames at {skel.fps:.1f} fps × {args.loops}; "
              f"robot {kin.spec.name} ({kin.n} joints)")

    targets = TargetBuilder(kin).targets(keypoints, hip_line)  # (T, 6, 3)
    ik = IkRetargeter(kin, caps, exact).retarget(targets, fps=skel.fps)
    out.print(f"per-frame targets by IK: {ik.seconds_per_frame * 1e6:.0f} µs/frame, "
              f"{int(ik.resolved.sum())} frames resolved out of collision")

    # stream at the control rate: each tick follows the latest mocap frame (zero-order hold)
    period = kin.spec.control_period_s
    duration = len(keypoints) / skel.fps
    ticks = np.arange(int(duration / period)) * period  # (F,)
    frame_of_tick = np.minimum((ticks * skel.fps).astype(int), len(keypoints) - 1)
    limiter = CommandLimiter(checker, kin.neutral(), period)
    commands = np.empty((len(ticks), kin.n))
    held = np.zeros(len(ticks), dtype=bool)
    for k, f in enumerate(frame_of_tick):
        cmd = limiter.step(ik.q[f])
        commands[k], held[k] = cmd.q, cmd.held

    # independent scoring of the command stream: capsules, coal, python-fcl, PyBullet contacts
    clearance = caps.min_distance_many(commands)
    capsule_hits = clearance < caps.margin
    coal_hits = np.array([exact.in_collision(q) for q in commands])
    fcl_hits = np.array([second.in_collision(q) for q in commands])
    limit_hits = np.array([not kin.within_limits(q) for q in commands])
    speed = np.abs(np.diff(commands, axis=0, prepend=commands[:1])) / period
    speed_hits = np.any(speed > kin.velocity_limit + 1e-9, axis=1)
    with PyBulletRobot(kin.spec) as sim:
        contacts = []
        for q in commands:
            sim.set_pose(q)
            contacts.append(bool(sim.self_contacts(exact.link_pairs)))
    pybullet_hits = np.array(contacts)
    collision = capsule_hits | coal_hits | fcl_hits | pybullet_hits
    joi = kin.joi_positions_many(commands)  # (F, 6, 3)
    track = np.linalg.norm(joi - targets[frame_of_tick], axis=2).mean(axis=1)  # (F,)

    bag_dir = args.out / "joint_commands"
    if (bag_dir / "metadata.yaml").is_file():  # our own recording from an earlier run
        import shutil

        shutil.rmtree(bag_dir)
    bag = write_joint_state_bag(bag_dir, kin.joint_names, ticks, commands,
                                velocities=np.diff(commands, axis=0, prepend=commands[:1]) / period)
    csv = args.out / "joint_commands.csv"
    np.savetxt(csv, np.column_stack([ticks, commands]), delimiter=",", fmt="%.6f",
               header="t," + ",".join(kin.joint_names), comments="")
    plots = plot_timeseries(args.out / "tracking_and_clearance.png", ticks,
                            {"tracking error": track * 1e3, "minimum capsule clearance": clearance * 1e3},
                            {"tracking error": "error [mm]", "minimum capsule clearance": "clearance [mm]"},
                            f"{kin.spec.name}: {skel.source.split('/')[-1]}")
    gif = None
    if not args.no_gif:
        step = max(1, int(round(1.0 / (args.gif_fps * period))))
        picks = np.arange(0, len(ticks), step)
        gif = render_animation(args.out / "robot_and_human.gif", caps, commands[picks],
                               keypoints[frame_of_tick[picks]], fps=args.gif_fps,
                               hip_lines=None if hip_line is None else hip_line[frame_of_tick[picks]],
                               title=f"{kin.spec.name} following {Path(skel.source).stem}")
    strip_picks = np.linspace(0, len(ticks) - 1, 4).astype(int)
    strip = render_strip(args.out / "robot_and_human.png", caps, commands[strip_picks],
                         keypoints[frame_of_tick[strip_picks]], [f"t = {ticks[i]:.2f} s" for i in strip_picks],
                         hip_lines=None if hip_line is None else hip_line[frame_of_tick[strip_picks]])
    report = args.out / "report.md"
    rows = [("capsules", capsule_hits), ("exact geometry (coal)", coal_hits), ("exact geometry (python-fcl)", fcl_hits),
            ("PyBullet self-contacts", pybullet_hits), ("joint limits", limit_hits), ("velocity limits", speed_hits)]
    lines = [f"# lwl2 demo: {kin.spec.name} following `{Path(skel.source).name}`", "",
             f"- clip: {skel.source} ({skel.n_frames} frames at {skel.fps:.1f} fps, played {args.loops}×, "
             f"license: {skel.license})",
             f"- per-frame targets: IK retargeter ({ik.seconds_per_frame * 1e6:.0f} µs/frame); the LWL² model "
             "replaces it when shipped",
             f"- command stream: {len(ticks)} commands at {1 / period:.0f} Hz, {int(held.sum())} held",
             f"- tracking error (mean over commands, 6 joints of interest): **{track.mean() * 1e3:.1f} mm**",
             f"- minimum capsule clearance: **{clearance.min() * 1e3:.1f} mm**",
             f"- commands flagged by any check: **{int(collision.sum())}**", "",
             "| check | flagged commands |", "|---|---|"]
    lines += [f"| {name} | {int(hits.sum())} |" for name, hits in rows]
    lines += ["", f"![tracking and clearance]({plots.name})", "", f"![robot and human]({strip.name})", ""]
    if gif is not None:
        lines += [f"![robot and human]({gif.name})", ""]
    lines += [f"Recorded commands: `{bag.name}/` (rosbag2, sensor_msgs/JointState on /joint_commands) and "
              f"`{csv.name}`.", ""]
    report.write_text("\n".join(lines))
    out.print("\n".join(lines[2:9]))
    out.print(f"report: {report}  ({time.perf_counter() - started:.1f} s)")
    if args.json:
        print_json({"frames": len(ticks), "collision_frames": int(collision.sum()),
                    "tracking_mm": float(track.mean() * 1e3), "report": str(report.resolve()),
                    "limit_violations": int(limit_hits.sum() + speed_hits.sum()),
                    "min_clearance_mm": float(clearance.min() * 1e3), "held": int(held.sum()),
                    "method": "ik", "robot": kin.spec.name, "clip": skel.source})
    return 0
