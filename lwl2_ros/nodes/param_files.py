"""`config/<robot>.yaml`, generated from the nodes' own parameter tables (`PARAMETERS` of each chain node) and
the few deployment choices below: the one place every default is written is its node's table.

    python -m lwl2_ros.nodes.param_files            # rewrite config/<robot>.yaml for every shipped robot
    python -m lwl2_ros.nodes.param_files --check    # exit 1 when a file differs from what the tables give
    python -m lwl2_ros.nodes.param_files --robot R --output F   # a params file for another robot folder
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from lwl2_ros.core.share_dirs import share_dirs

from .params import Param

CHAIN_NODES = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim", "robot_driver")
"""The nodes of a params file, in the order of the chain."""

SHIPPED_ROBOTS = ("theo", "coman")

VELOCITY_HEADROOM = 0.85
"""The shipped files' velocity_scale of planner, guard and driver: 15% of the URDF velocity limits kept back for the
transport jitter on the way to the robot's controller (the nodes' own default is the full limits)."""


def deployment(robot: str) -> dict[str, dict[str, Any]]:
    """What a shipped params file sets apart from the nodes' defaults, per node: the robot, the velocity headroom,
    the robot's own command and state topics."""
    out: dict[str, dict[str, Any]] = {node: {"robot": robot} for node in CHAIN_NODES if node != "mocap_player"}
    for node in ("transition_planner", "collision_guard", "robot_driver"):
        out[node]["velocity_scale"] = VELOCITY_HEADROOM
    out["robot_driver"]["output_topic"] = f"/{robot}/joint_command"
    out["robot_driver"]["state_topic"] = f"/{robot}/joint_states"
    return out


def node_parameters(node: str) -> tuple[Param, ...]:
    """The declared parameters of one chain node (its module's `PARAMETERS`)."""
    return importlib.import_module(f"lwl2_ros.nodes.{node}").PARAMETERS


def _value(value: Any) -> str:
    """A parameter value as YAML (flow style, JSON-compatible scalars; floats keep a decimal point)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)  # YAML 1.1 reads 1e-09 as a string: the mantissa gets a decimal point
        return text.replace("e", ".0e", 1) if "e" in text and "." not in text else text
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return json.dumps(value) if isinstance(value, str) else str(value)


def _typed(spec: Param, value: Any) -> Any:
    """`value` as the parameter's declared type (a double written 1 would be read as an integer and refused)."""
    if spec.type == "double":
        return float(value)
    if spec.type == "double_array":
        return [float(v) for v in value]
    return value


def _comment(text: str, indent: str) -> list[str]:
    return [f"{indent}# {line}" for line in textwrap.wrap(text, 112 - len(indent))]


def render(robot: str, overrides: Mapping[str, Mapping[str, Any]] | None = None,
           tables: Mapping[str, Sequence[Param]] | None = None) -> str:
    """The params file of `robot`: every declared parameter of every chain node with its description, at its
    default unless `overrides` (default: `deployment(robot)`) sets it. Parameters whose default is an empty list
    are listed as comments (an empty list has no type in a params file: leave them out to keep the default)."""
    overrides = deployment(robot) if overrides is None else overrides
    tables = tables or {node: node_parameters(node) for node in CHAIN_NODES}
    lines = [f"# lwl2_ros node parameters for {robot}, in the ROS 2 params layout. GENERATED from the nodes' parameter",
             "# tables by `python -m lwl2_ros.nodes.param_files`: change a default in its node, a deployment choice in",
             "# lwl2_ros/nodes/param_files.py, then regenerate (a test checks the files agree with the tables).",
             f"#   ros2 run lwl2_ros <node> --ros-args --params-file config/{robot}.yaml",
             "# Types and bounds: `ros2 param describe <node> <name>`; a bad value is refused at start-up, with why.",
             "# Safety parameters are read-only at run time: change them here and restart the node.", ""]
    for node, specs in tables.items():
        declared = {spec.name for spec in specs}
        unknown = sorted(set(overrides.get(node, {})) - declared)
        if unknown:
            raise KeyError(f"{node} declares no parameter {unknown}")
        lines += [f"{node}:", "  ros__parameters:"]
        for spec in specs:
            lines += _comment(spec.description + (" (read-only)" if spec.read_only else ""), "    ")
            if spec.name in overrides.get(node, {}):
                lines.append(f"    {spec.name}: {_value(_typed(spec, overrides[node][spec.name]))}  "
                             f"# deployment choice; the node's default: {_value(_typed(spec, spec.default))}")
            elif isinstance(spec.default, list | tuple) and not spec.default:
                lines.append(f"    # {spec.name}: []  (the default; an empty list cannot be typed here)")
            else:
                lines.append(f"    {spec.name}: {_value(_typed(spec, spec.default))}")
        lines.append("")
    return "\n".join(lines)


def config_dir() -> Path:
    """The source tree's config/ folder (the first of `share_dirs("config")`)."""
    return share_dirs("config")[0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lwl2_ros.nodes.param_files", description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 when a file differs")
    parser.add_argument("--robot", help="one robot (default: the shipped ones, into config/)")
    parser.add_argument("--output", type=Path, help="with --robot: where to write")
    args = parser.parse_args(argv)
    robots = [args.robot] if args.robot else list(SHIPPED_ROBOTS)
    stale = []
    for robot in robots:
        path = args.output if args.output and args.robot else config_dir() / f"{Path(robot).name}.yaml"
        text = render(Path(robot).name)
        if args.check:
            if not path.is_file() or path.read_text() != text:
                stale.append(str(path))
            continue
        path.write_text(text)
        print(f"wrote {path}")
    if stale:
        print("differs from the nodes' parameter tables (regenerate: python -m lwl2_ros.nodes.param_files): "
              + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
