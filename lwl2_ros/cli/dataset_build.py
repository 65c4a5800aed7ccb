"""`lwl2 dataset build --robot R [CLIP ...]`: paired, robot-domain and mocap-domain sets to the store."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("clips", nargs="*", help="BVH files, skeleton bags or DeepMimic clip names "
                                                 "(default: every DeepMimic clip in pybullet_data)")
    parser.add_argument("--store", type=Path, default=None, help="store folder (default $LWL2_DATA or ./lwl2_data)")
    parser.add_argument("--robot-poses", type=int, default=200_000, help="robot domain size (default 200000)")
    parser.add_argument("--human-poses", type=int, default=50_000,
                        help="human arm model samples in the mocap domain (default 50000)")
    parser.add_argument("--model-pairs", type=int, default=20_000,
                        help="human arm model samples also retargeted by IK into extra glue pairs (default 20000; "
                             "0: none)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--force", action="store_true", help="rebuild every stage")


def run(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
    from lwl2_ros.io.dataset_store import default_store

    from .main import print_json

    if args.robot_poses < 1 or args.human_poses < 1 or args.model_pairs < 0:
        raise ConfigError("--robot-poses and --human-poses must be >= 1, --model-pairs >= 0")
    out = console()
    root = args.store or default_store()
    settings = BuildSettings(robot=args.robot, clips=args.clips, n_robot=args.robot_poses,
                             n_human_model=args.human_poses, n_model_pairs=args.model_pairs, seed=args.seed)
    started = time.perf_counter()
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=out, transient=False) as bars:
        def factory(stage: str, total: int):
            task = bars.add_task(stage, total=total)
            return lambda n: bars.advance(task, n)

        manifest = build_dataset(settings, root, force=args.force, progress=factory, log=bars.console.print)
    seconds = time.perf_counter() - started
    stages = manifest["stages"]
    summary = {"robot": manifest["robot"], "store": str(Path(root) / manifest["robot"]), "seconds": seconds,
               "paired": stages["paired"]["counts"]["robot_q"],
               "model_pairs": stages["model_pairs"]["counts"]["robot_q"],
               "robot_domain": stages["robot_domain"]["counts"]["robot_q"],
               "mocap_domain": stages["mocap_domain"]["counts"]["human_features"],
               "licenses": stages["paired"]["licenses"],
               "ik_error_mm": sum(c["ik_error_mm"] * c["frames"] for c in stages["paired"]["clips"])
               / max(1, sum(c["frames"] for c in stages["paired"]["clips"]))}
    out.print(f"dataset {summary['store']}: {summary['paired']} clip pairs, {summary['model_pairs']} model pairs, "
              f"{summary['robot_domain']} robot poses, "
              f"{summary['mocap_domain']} human poses; licenses {summary['licenses']}; {seconds:.1f} s")
    if args.json:
        print_json(summary)
    return 0
