"""`lwl2 model verify --robot R [--model DIR] [--drop-infeasible]`: check a model folder's pose bank and pose graph
against the robot's current safety model (capsules, margin, exact geometry, limits) and re-sign its manifest.

Every bank pose and graph node must be feasible and every graph edge's straight line free (the line check `lwl2
graph build` uses). All pass → the manifest records the current safety model's digest (the retargeter and planner
refuse a folder whose digest is not the robot's current one) and the exit status is 0. Some fail → nothing changes,
the counts are printed with what to do, exit status 1; with `--drop-infeasible` the failing bank poses, graph nodes
and edges are removed instead, and the folder is signed. A file whose checksum does not match is never signed.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--model", type=Path, default=None,
                        help="model folder (default: the shipped models/<robot>/lwl2)")
    parser.add_argument("--drop-infeasible", action="store_true",
                        help="remove the infeasible bank poses, graph nodes and edges, then sign the folder")


def run(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lwl2_ros.io.model_verify import verify_folder

    from .main import print_json
    from .methods import Robot, model_folder

    robot = Robot.load(args.robot)
    name = robot.kin.spec.name
    folder = args.model or model_folder(name, "lwl2", None)
    out = console()
    started = time.perf_counter()
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=out, transient=True) as bars:
        tasks: dict[str, int] = {}

        def progress(what: str, n: int) -> None:
            if what not in tasks:
                tasks[what] = bars.add_task(f"{what}", total=None)
            bars.advance(tasks[what], n)

        result = verify_folder(folder, robot.checker, args.drop_infeasible, progress)
    summary = result.summary() | {"robot": name, "seconds": time.perf_counter() - started,
                                  "margin_m": float(robot.checker.capsules.margin),
                                  "verdict_path": "native" if robot.checker.native is not None else "python"}
    out.print(f"{folder}: {result.bank_poses} bank poses, {result.graph_nodes} graph nodes, {result.graph_edges} "
              f"graph edges checked against the current safety model of robot {name} (margin "
              f"{summary['margin_m'] * 1e3:g} mm, {summary['verdict_path']} verdicts) in {summary['seconds']:.0f} s")
    c = result.check
    if c.stale_step:
        out.print("the pose graph was built for other velocity limits or another control period: rebuild it with "
                  f"`lwl2 graph build --robot {name} --model {folder}`; nothing signed")
    elif not c.ok and not result.signed:
        out.print(f"infeasible: {len(c.bank)} bank poses, {len(c.nodes)} graph nodes, {len(c.edges)} graph edges; "
                  "nothing signed. Rebuild the model for this safety model (`lwl2 dataset build --robot "
                  f"{name} --force`, `lwl2 train --robot {name}`, `lwl2 graph build --robot {name}`), or pass "
                  "--drop-infeasible to remove them and sign")
    else:
        dropped = (f"; dropped {result.dropped}" if result.dropped else "")
        graph_note = "" if result.graph_was_listed else "; the pose graph (not in the checksums before) is listed now"
        out.print(f"all feasible{dropped}{graph_note}; manifest signed with safety model {result.digest[:12]}…"
                  + (" (unchanged)" if result.was_current and not result.dropped else ""))
    if args.json:
        print_json(summary)
    return 0 if result.signed else 1
