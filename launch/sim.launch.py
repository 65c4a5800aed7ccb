"""Simulated puppeteering: mocap_player → retargeter → transition_planner → collision_guard → pybullet_sim.

    ros2 launch lwl2_ros sim.launch.py robot:=theo source:=humanoid3d_punch gui:=false suite:=false

Parameters come from config/<robot>.yaml (or `params_file:=...`); `suite:=true` runs all nodes in one
process (lowest latency). E-stop and re-arm as in real_robot.launch.py (`/lwl2/estop`, `/lwl2/rearm`, the
nodes' `~/estop` and `~/rearm` services); `namespace:=/theo_a` moves the whole chain there (`/theo_a/lwl2/estop`,
...), and `/lwl2/estop_all` stops every chain. `launch` and `launch_ros` are imported inside
generate_launch_description, so this file can be compiled and checked without them.
"""

SIM_NODES = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim")


def generate_launch_description():
    """The launch description (needs a ROS 2 install with launch and launch_ros)."""
    from launch.actions import DeclareLaunchArgument
    from launch.conditions import IfCondition, UnlessCondition
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch_ros.actions import Node
    from launch_ros.substitutions import FindPackageShare

    from launch import LaunchDescription, Substitution

    class NamespacedParams(Substitution):
        """The params file as it is in the root namespace; in another, a copy keyed `/<namespace>/<node>` (in a
        new temporary folder), as a plain key only reaches nodes of the root namespace."""

        def __init__(self, params_file, namespace):
            super().__init__()
            self.params_file, self.namespace = params_file, namespace

        def perform(self, context):
            import tempfile

            from launch.utilities import perform_substitutions

            from lwl2_ros.cli.processes import check_namespace, namespaced_params_file

            path = perform_substitutions(context, [self.params_file])
            ns = perform_substitutions(context, [self.namespace])
            if not ns.startswith("/"):  # relative: inside a namespace pushed by an including launch file
                ns = context.launch_configurations.get("ros_namespace", "") + "/" + ns
            ns = check_namespace(ns)
            if ns == "/":
                return path
            return str(namespaced_params_file(path, ns, tempfile.mkdtemp(prefix="lwl2_launch_params_")))

    robot = LaunchConfiguration("robot")
    namespace = LaunchConfiguration("namespace")
    params_file = NamespacedParams(LaunchConfiguration("params_file"), namespace)
    suite = LaunchConfiguration("suite")
    overrides = {
        "mocap_player": {"source": LaunchConfiguration("source")},
        "retargeter": {"method": LaunchConfiguration("method")},
        "pybullet_sim": {"gui": LaunchConfiguration("gui")},
    }
    args = [
        DeclareLaunchArgument("robot", default_value="theo", description="robot folder name (theo, coman)"),
        DeclareLaunchArgument("params_file", description="node parameters (default config/<robot>.yaml)",
                              default_value=PathJoinSubstitution([FindPackageShare("lwl2_ros"), "config",
                                                                  [robot, ".yaml"]])),
        DeclareLaunchArgument("source", default_value="humanoid3d_punch",
                              description="mocap source: skeleton bag, BVH/DeepMimic file or clip name"),
        DeclareLaunchArgument("method", default_value="lwl2", description="retargeting method: lwl2 or ik"),
        DeclareLaunchArgument("gui", default_value="false", description="open the PyBullet GUI"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="ROS namespace of the whole chain, e.g. /theo_a ('' = the root): its topics "
                              "become /theo_a/joint_commands, ..., its e-stop /theo_a/lwl2/estop; /lwl2/estop_all "
                              "stops every chain"),
        DeclareLaunchArgument("suite", default_value="false", description="run all nodes in one process"),
    ]
    separate = [
        Node(package="lwl2_ros", executable=name, name=name, namespace=namespace, output="screen",
             parameters=[params_file, overrides.get(name, {})], condition=UnlessCondition(suite))
        for name in SIM_NODES
    ]
    merged = {k: v for name in SIM_NODES for k, v in overrides.get(name, {}).items()}
    together = Node(package="lwl2_ros", executable="suite", namespace=namespace, output="screen",
                    arguments=["--nodes", ",".join(SIM_NODES)], parameters=[params_file, merged],
                    condition=IfCondition(suite))
    return LaunchDescription([*args, *separate, together])
