"""`lwl2 evaluate`: Tables I and II of the paper on our robots. The same clips through each method;
per clip and overall: tracking error (mm) of shoulders, elbows and hands against the targets of DESIGN
§4, bone-direction error (deg), and the self-collision rate of the command stream by capsules, by the
exact geometry, by PyBullet contacts in simulation, and by the independent judge of `lwl2_ros/judge/` (its own URDF
model, coal and python-fcl objects, none of those that made or checked the commands): `judge` for the poses,
`judge_swept` for the straight motion between ticks. Writes markdown and CSV tables and per-clip plots.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from .common import add_lookup_arguments, add_robot_argument, console, lookup_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    add_lookup_arguments(parser)
    parser.add_argument("--methods", default="lwl2,ale,decoder,ik",
                        help="comma-separated methods: lwl2, ale, decoder, ik (default: all)")
    parser.add_argument("--clips", nargs="*", default=None,
                        help="BVH files, skeleton bags or DeepMimic clip names (default: the upright DeepMimic "
                             "clips walk, run, jump, punch, kick, dance_a, dance_b, spin, spinkick)")
    parser.add_argument("--models", type=Path, default=None,
                        help="folder with <method>/ model folders (default: the shipped models/<robot>/)")
    parser.add_argument("--out", type=Path, default=Path("lwl2_out/evaluate"), help="where tables and plots go")
    parser.add_argument("--speed", type=float, default=1.0, metavar="F",
                        help="play every clip at this multiple of its recorded speed (default 1; 0.25 = four "
                             "times slower, e.g. to score the retargeting where the velocity limits do not "
                             "dominate)")
    parser.add_argument("--no-sim", action="store_true", help="skip the PyBullet replay")
    parser.add_argument("--no-plots", action="store_true")


DEFAULT_CLIPS = ("walk", "run", "jump", "punch", "kick", "dance_a", "dance_b", "spin", "spinkick")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.data.metrics import bone_direction_error, collision_flags, tracking_error
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.judge.score import Judge

    from .main import print_json
    from .methods import METHODS, MethodRunner, Robot

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise ConfigError(f"unknown methods {unknown}; choices: {list(METHODS)}")
    if not (np.isfinite(args.speed) and args.speed > 0):
        raise ConfigError(f"--speed must be a finite value > 0, got {args.speed}")
    out = console()
    robot = Robot.load(args.robot)
    kin = robot.kin
    runners = {m: MethodRunner(robot, m, args.models, **lookup_options(args)) for m in methods}
    builder = TargetBuilder(kin)
    judge = Judge(args.robot)  # its own URDF model, coal and python-fcl objects: none of those that made the stream
    args.out.mkdir(parents=True, exist_ok=True)
    sim = None
    if not args.no_sim:
        from lwl2_ros.sim.pybullet_robot import PyBulletRobot

        sim = PyBulletRobot(kin.spec)
    rows = []
    try:
        for clip in args.clips or DEFAULT_CLIPS:
            skel = load_clip(clip)
            kp = skel.keypoint_positions()
            hips = skeleton_hip_line(skel)
            good = np.all(np.isfinite(kp), axis=(1, 2))
            if hips is not None:
                good &= np.all(np.isfinite(hips), axis=(1, 2))
            kp = kp[good]
            hips = None if hips is None else hips[good]
            targets = builder.targets(kp, hips)  # (T, 6, 3)
            name = Path(skel.source).name
            series = {}
            for method, runner in runners.items():
                stream = runner.run(kp, hips, targets, skel.fps * args.speed)
                joi = kin.joi_positions_many(stream.commands)
                tgt = targets[stream.frame_of_tick]
                err = tracking_error(joi, tgt)
                flags = collision_flags(stream.commands, robot.caps, robot.exact)
                verdict = judge.checker.run(stream.commands)  # the poses and the straight motion between ticks
                flags["judge"], flags["judge_swept"] = verdict.colliding, verdict.swept
                if sim is not None:
                    contacts = []
                    for q in stream.commands:
                        sim.set_pose(q)
                        contacts.append(bool(sim.self_contacts(robot.exact.link_pairs)))
                    flags["pybullet"] = np.array(contacts)
                any_hit = np.any(np.stack(list(flags.values())), axis=0)
                rows.append({"clip": name, "method": method, "frames": len(stream.commands),
                             "tracking_mm": float(err.mean() * 1e3),
                             "bone_deg": float(bone_direction_error(joi, tgt).mean()),
                             "collision_rate": float(any_hit.mean()),
                             **{f"{k}_rate": float(v.mean()) for k, v in flags.items()},
                             "us_per_frame": float(np.median(stream.frame_seconds) * 1e6), "held": stream.held})
                series[method] = (err, robot.caps.min_distance_many(stream.commands))
            if not args.no_plots:
                _plot_clip(args.out / f"{Path(name).stem}.png", kin.spec.control_period_s, series, name)
            out.print(f"{name}: " + ", ".join(f"{r['method']} {r['tracking_mm']:.0f} mm / {r['collision_rate']:.1%}"
                                               for r in rows if r["clip"] == name))
    finally:
        if sim is not None:
            sim.close()
    overall = {}
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        frames = sum(r["frames"] for r in mine)
        overall[method] = {"frames": frames, **{k: sum(r[k] * r["frames"] for r in mine) / frames
                                                for k in mine[0] if k.endswith(("_mm", "_deg", "_rate"))}}
    _write_tables(args.out, kin.spec.name, rows, overall)
    out.print(f"tables: {args.out / 'table.md'}, {args.out / 'table.csv'}")
    if args.json:
        print_json({"robot": kin.spec.name, "methods": overall, "clips": sorted({r["clip"] for r in rows}),
                    "per_clip": rows, "table": str((args.out / "table.md").resolve())})
    return 0


def _write_tables(folder: Path, robot: str, rows: list[dict], overall: dict) -> None:
    keys = [k for k in rows[0] if k not in ("clip", "method")]
    with open(folder / "table.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["clip", "method", *keys])
        writer.writeheader()
        writer.writerows(rows)
        for method, row in overall.items():
            writer.writerow({"clip": "ALL", "method": method, **row})
    rate_keys = [k for k in keys if k.endswith("_rate") and k != "collision_rate"]
    lines = [f"# Retargeting evaluation: {robot}", "",
             "| method | frames | tracking [mm] | bone dir. [deg] | collision rate | "
             + " | ".join(k.removesuffix("_rate") for k in rate_keys) + " |",
             "|---|---|---|---|---|" + "---|" * len(rate_keys)]
    for method, row in overall.items():
        lines.append(f"| {method} | {row['frames']} | {row['tracking_mm']:.1f} | {row['bone_deg']:.1f} | "
                     f"{row['collision_rate']:.2%} | " + " | ".join(f"{row[k]:.2%}" for k in rate_keys) + " |")
    lines += ["", "## Per clip", "", "| clip | method | tracking [mm] | bone dir. [deg] | collision rate |",
              "|---|---|---|---|---|"]
    lines += [f"| {r['clip']} | {r['method']} | {r['tracking_mm']:.1f} | {r['bone_deg']:.1f} | "
              f"{r['collision_rate']:.2%} |" for r in rows]
    (folder / "table.md").write_text("\n".join(lines) + "\n")


def _plot_clip(path: Path, period: float, series: dict, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True, dpi=100)
    for method, (err, clearance) in series.items():
        t = np.arange(len(err)) * period
        ax1.plot(t, err * 1e3, label=method, lw=1.2)
        ax2.plot(t, clearance * 1e3, label=method, lw=1.2)
    ax1.set_ylabel("tracking error [mm]")
    ax2.set_ylabel("min capsule clearance [mm]")
    ax2.axhline(0, color="tab:red", ls="--", lw=1)
    ax2.set_xlabel("time [s]")
    ax1.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
