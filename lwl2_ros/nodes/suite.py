"""suite: several lwl2_ros nodes in one process on one executor, for the lowest latency.

    python -m lwl2_ros.nodes.suite [--nodes retargeter,transition_planner,...] [--threads N] --ros-args ...

Each node keeps its own name, parameters (`--params-file config/<robot>.yaml` works as for separate
processes) and models; with `--threads 1` (default) a SingleThreadedExecutor runs all callbacks in turn,
with more a MultiThreadedExecutor (each node's callbacks still run one at a time).
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable, Sequence

from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from .errors import NodeConfigError
from .spin import spin_nodes

NODE_CLASSES = {
    "mocap_player": "MocapPlayer",
    "retargeter": "Retargeter",
    "transition_planner": "TransitionPlanner",
    "collision_guard": "CollisionGuard",
    "pybullet_sim": "PyBulletSim",
    "robot_driver": "RobotDriver",
}
DEFAULT_NODES = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim")


def node_factory(name: str) -> Callable[..., Node]:
    """The node class of a module name in NODE_CLASSES."""
    if name not in NODE_CLASSES:
        raise NodeConfigError(f"suite: unknown node {name!r}; choices: {list(NODE_CLASSES)}")
    module = importlib.import_module(f"lwl2_ros.nodes.{name}")
    return getattr(module, NODE_CLASSES[name])


def parse_nodes(value: str | Sequence[str]) -> list[str]:
    """A comma-separated list (or a sequence) of node names, checked, duplicates refused."""
    names = [n.strip() for n in (value.split(",") if isinstance(value, str) else value) if n.strip()]
    unknown = [n for n in names if n not in NODE_CLASSES]
    if unknown:
        raise NodeConfigError(f"suite: unknown nodes {unknown}; choices: {list(NODE_CLASSES)}")
    if len(set(names)) != len(names):
        raise NodeConfigError(f"suite: a node is named twice in {names}")
    if "pybullet_sim" in names and "robot_driver" in names:
        raise NodeConfigError("suite: pybullet_sim and robot_driver both drive the robot; choose one")
    if not names:
        raise NodeConfigError(f"suite: no nodes given; choices: {list(NODE_CLASSES)}")
    return names


def build_suite(names: Sequence[str], **kwargs) -> list[Node]:
    """The named nodes, built in pipeline order with the same keyword arguments (e.g. `context=`)."""
    nodes: list[Node] = []
    try:
        for n in parse_nodes(names):
            nodes.append(node_factory(n)(**kwargs))
    except BaseException:
        for node in nodes:
            node.destroy_node()
        raise
    return nodes


def main(args: list[str] | None = None) -> None:
    import sys

    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="suite", description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", default=",".join(DEFAULT_NODES),
                        help=f"comma-separated nodes to run (default {','.join(DEFAULT_NODES)}); "
                             f"choices: {','.join(NODE_CLASSES)}")
    parser.add_argument("--threads", type=int, default=1, help="executor threads (1 = SingleThreadedExecutor)")
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    try:
        names = parse_nodes(opts.nodes)
    except NodeConfigError as err:
        parser.error(str(err))
    if opts.threads < 1:
        parser.error(f"--threads must be >= 1, got {opts.threads}")
    spin_nodes([node_factory(n) for n in names], "suite", argv, threads=opts.threads)


if __name__ == "__main__":
    main()
