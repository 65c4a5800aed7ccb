"""The launch substitutions both launch files use (`launch/*.launch.py`): the params file keyed by namespace, and what
a robot folder declares. The launch file passes in launch's own `Substitution` and `perform_substitutions`, so this
module imports no ROS package."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def launch_substitutions(substitution: type, perform_substitutions: Callable[..., str]) -> tuple[Any, Any]:
    """(NamespacedParams, RobotFile): subclasses of launch's `Substitution` (given as `substitution`)."""
    base: Any = substitution

    class NamespacedParams(base):
        """The params file as it is in the root namespace; in another, a copy keyed `/<namespace>/<node>` (in a
        new temporary folder), as a plain key only reaches nodes of the root namespace."""

        def __init__(self, params_file, namespace):
            super().__init__()
            self.params_file, self.namespace = params_file, namespace

        def perform(self, context):
            import tempfile

            from lwl2_ros.cli.processes import check_namespace, namespaced_params_file

            path = perform_substitutions(context, [self.params_file])
            ns = perform_substitutions(context, [self.namespace])
            if not ns.startswith("/"):  # relative: inside a namespace pushed by an including launch file
                ns = context.launch_configurations.get("ros_namespace", "") + "/" + ns
            ns = check_namespace(ns)
            if ns == "/":
                return path
            return str(namespaced_params_file(path, ns, tempfile.mkdtemp(prefix="lwl2_launch_params_")))

    class RobotFile(base):
        """What the robot folder declares: `base_link`, or `description`: its URDF (the one pybullet_sim and
        robot_driver publish) with relative mesh file names made `file://` URIs, so RViz finds the meshes."""

        def __init__(self, robot, what):
            super().__init__()
            self.robot, self.what = robot, what

        def perform(self, context):
            import re
            from pathlib import Path

            from lwl2_ros.core.robot.robot_spec import load_robot

            spec = load_robot(perform_substitutions(context, [self.robot]))
            if self.what == "base_link":
                return spec.base_link
            folder = spec.urdf_path.resolve().parent

            def uri(match):
                name = match.group(1)
                return match.group(0) if "://" in name else f'filename="{(folder / Path(name)).resolve().as_uri()}"'

            return re.sub(r'filename="([^"]*)"', uri, spec.urdf_path.read_text())

    return NamespacedParams, RobotFile
