"""`lwl2`: datasets, training, evaluation, benchmarks and the demo.

Each command lives in its own module under `lwl2_ros.cli` with `add_arguments(parser)` and
`run(args) -> int`; the table below maps command words to modules, imported only when used.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys

# (words, module, one-line help)
COMMANDS: list[tuple[tuple[str, ...], str, str]] = [
    (("demo",), "lwl2_ros.cli.demo", "run the main job: a built-in motion on simulated Theo, with a report"),
    (("robots",), "lwl2_ros.cli.robots", "list robot folders, their joints, capsules and checked pairs"),
    (("check",), "lwl2_ros.cli.check", "check joint poses for limits and self-collision"),
    (("bench", "collision"), "lwl2_ros.cli.bench_collision",
     "time our capsule/exact checks next to numpy, python-fcl and PyBullet"),
    (("bench", "ladpp"), "lwl2_ros.cli.bench_ladpp", "time LA-DPP selection (ours vs the paper's block scheme)"),
    (("bench", "retarget"), "lwl2_ros.cli.bench_retarget",
     "per-frame cost of the full streaming step next to the IK retargeter"),
    (("bag", "from-mocap"), "lwl2_ros.cli.bag_from_mocap",
     "write a rosbag2 of PoseArray skeletons from a BVH, DeepMimic clip or bag"),
    (("graph", "build"), "lwl2_ros.cli.graph_build",
     "build the pose graph of a model folder (LA-DPP nodes, free straight-line edges)"),
    (("model", "verify"), "lwl2_ros.cli.model_verify",
     "check a model folder's pose bank and graph against the robot's current safety model and re-sign it"),
    (("evaluate",), "lwl2_ros.cli.evaluate",
     "Tables I/II: tracking, bone direction and collision rates of lwl2, ale, decoder and ik on the same clips"),
    (("ik",), "lwl2_ros.cli.ik", "IK retargeter: tracking error and speed per clip"),
    (("dataset", "build"), "lwl2_ros.cli.dataset_build",
     "build the paired, robot-domain and mocap-domain training sets of a robot"),
    (("bag", "info"), "lwl2_ros.cli.bag_info", "list a bag's topics, types, counts and duration"),
    (("train",), "lwl2_ros.cli.train", "train the shared latent space (WAE) or the ALE baseline and export it"),
    (("experiment", "synthetic"), "lwl2_ros.cli.experiment_synthetic",
     "the paper's synthetic experiments (Fig. 2 and 3): shared latent vs glue only, LA-DPP vs none"),
    (("experiment", "latent-map"), "lwl2_ros.cli.experiment_latent_map",
     "Fig. 5: a 2-D latent space of a robot coloured by hand height, with and without LA-DPP"),
    (("retarget",), "lwl2_ros.cli.retarget",
     "retarget a BVH, DeepMimic clip or mocap bag offline to a rosbag2 of JointState commands and CSV"),
    (("puppeteer",), "lwl2_ros.cli.puppeteer",
     "start the node suite (mocap player, retargeter, planner, guard, sim or driver) as processes"),
    (("bench", "pipeline"), "lwl2_ros.cli.bench_pipeline",
     "latency and losses through the node processes next to a bare relay chain of the same hops"),
    (("mocap", "serve-natnet"), "lwl2_ros.cli.mocap",
     "stream a clip as an OptiTrack Motive skeleton over NatNet (a simulator of Motive's server)"),
    (("bench", "faults"), "lwl2_ros.cli.bench_faults",
     "inject a catalogue of faults into the node processes; an independent judge scores every command out"),
]


def build_parser() -> tuple[argparse.ArgumentParser, list[tuple[argparse.ArgumentParser, str]]]:
    """The top-level parser and, per command, its (still argument-less) parser and module."""
    lazy: list[tuple[argparse.ArgumentParser, str]] = []
    parser = argparse.ArgumentParser(prog="lwl2", description=__doc__.splitlines()[0])
    subs = parser.add_subparsers(dest="command", metavar="COMMAND")
    groups: dict[str, argparse._SubParsersAction] = {}
    for words, module, help_text in COMMANDS:
        target = subs
        for depth, word in enumerate(words[:-1]):
            key = " ".join(words[: depth + 1])
            if key not in groups:
                group = target.add_parser(word, help=f"{word} commands")
                groups[key] = group.add_subparsers(dest=f"sub{depth}", metavar="COMMAND")
                group.set_defaults(_group=group)
            target = groups[key]
        cmd = target.add_parser(words[-1], help=help_text, description=help_text)
        cmd.set_defaults(_module=module)
        cmd.add_argument("--json", action="store_true", help="print one JSON object as the last line")
        lazy.append((cmd, module))
    return parser, lazy


def _finite(value):
    """JSON-safe copy: NaN/inf become null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def print_json(payload: dict) -> None:
    """The contract of DESIGN §5: the last line printed is one JSON object."""
    sys.stdout.flush()
    print(json.dumps(_finite(payload), default=float), flush=True)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser, lazy = build_parser()
    # add each command's own arguments only for the command asked for
    words = [a for a in argv if not a.startswith("-")]
    for cmd, module in lazy:
        prog_words = cmd.prog.split()[1:]
        if words[: len(prog_words)] == prog_words:
            importlib.import_module(module).add_arguments(cmd)
    args = parser.parse_args(argv)
    if not getattr(args, "_module", None):
        (getattr(args, "_group", None) or parser).print_help()
        return 2
    from lwl2_ros.core.errors import Lwl2Error

    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except Lwl2Error as err:
        print(f"lwl2: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("lwl2: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
