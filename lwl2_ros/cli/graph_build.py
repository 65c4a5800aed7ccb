"""`lwl2 graph build`: the pose graph of a model folder (paper §IV-C), built offline with progress:
an LA-DPP subset of the pose bank as nodes, free straight-line edges to near neighbours, smaller
components bridged to the largest; saved as `pose_graph.npz` in the model folder and signed there: its sha256
goes into the manifest's checksums (the planner refuses a graph that is not), beside the safety model the bank
was verified for (the folder must record the robot's current one: `lwl2 model verify` first otherwise).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--model", type=Path, default=None,
                        help="model folder with pose_bank.npz (default: the shipped models/<robot>/lwl2)")
    parser.add_argument("--nodes", type=int, default=10_000, help="LA-DPP subset size (default 10000)")
    parser.add_argument("--neighbours", type=int, default=10, help="nearest neighbours tried per node (default 10)")
    parser.add_argument("--seed", type=int, default=0)


def run(args: argparse.Namespace) -> int:
    import numpy as np
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lwl2_ros.core.data.ladpp import ladpp_select
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.retarget.pose_features import hand_pose_features
    from lwl2_ros.core.retarget.pose_graph import bridge_components, build_pose_graph
    from lwl2_ros.io.model_artifacts import load_model_folder
    from lwl2_ros.io.model_verify import sign_graph

    from .main import print_json
    from .methods import Robot, model_folder

    robot = Robot.load(args.robot)
    folder = args.model or model_folder(robot.kin.spec.name, "lwl2", None)
    if not (folder / "pose_bank.npz").is_file():
        raise ConfigError(f"{folder / 'pose_bank.npz'} not found: train and export a model first (`lwl2 train --robot "
                          f"{robot.kin.spec.name}`) or pass --model")
    # the bank's checksum and safety model verified (the graph about to be rebuilt is left out)
    bank = load_model_folder(folder, robot=robot.kin, with_graph=False).bank_q  # (M, n) feasible, within limits
    if not 2 <= args.nodes <= len(bank):
        raise ConfigError(f"--nodes must be in [2, {len(bank)}], got {args.nodes}")
    out = console()
    started = time.perf_counter()
    picks = ladpp_select(hand_pose_features(robot.kin, bank), args.nodes, seed=args.seed)
    nodes = bank[np.sort(picks)]
    out.print(f"LA-DPP: {len(nodes)} of {len(bank)} bank poses in {time.perf_counter() - started:.1f} s")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=out) as bars:
        task = bars.add_task("edges", total=len(nodes))
        graph = build_pose_graph(robot.checker, nodes, args.neighbours, progress=lambda n: bars.advance(task, n))
        before = graph.summary()
        outside = int(round((1 - before["largest_component_share"]) * len(nodes)))
        task2 = bars.add_task("bridging components", total=max(outside, 1))
        graph = bridge_components(graph, robot.checker, progress=lambda n: bars.advance(task2, n))
    path = sign_graph(graph.save(folder / "pose_graph.npz"), robot.checker, "lwl2 graph build")
    summary = graph.summary() | {"seconds": time.perf_counter() - started, "file": str(path),
                                 "components_before_bridging": before["components"],
                                 "largest_share_before_bridging": before["largest_component_share"]}
    out.print(f"pose graph: {summary['nodes']} nodes, {summary['edges']} edges, {summary['components']} components "
              f"(largest {summary['largest_component_share']:.1%}; before bridging {before['components']}, "
              f"{before['largest_component_share']:.1%}), {summary['seconds']:.0f} s → {path}")
    if args.json:
        print_json(summary)
    return 0
