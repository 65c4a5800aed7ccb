"""Simulated puppeteering: mocap_player → retargeter → transition_planner → collision_guard → pybullet_sim.

    ros2 launch lwl2_ros sim.launch.py robot:=theo source:=humanoid3d_punch gui:=false suite:=false

Parameters come from config/<robot>.yaml (or `params_file:=...`); `suite:=true` runs all nodes in one
process (lowest latency). E-stop and re-arm as in real_robot.launch.py (`/lwl2/estop`, `/lwl2/rearm`, the
nodes' `~/estop` and `~/rearm` services). `launch` and `launch_ros` are imported inside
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

    from launch import LaunchDescription

    robot = LaunchConfiguration("robot")
    params_file = LaunchConfiguration("params_file")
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
        DeclareLaunchArgument("suite", default_value="false", description="run all nodes in one process"),
    ]
    separate = [
        Node(package="lwl2_ros", executable=name, name=name, output="screen",
             parameters=[params_file, overrides.get(name, {})], condition=UnlessCondition(suite))
        for name in SIM_NODES
    ]
    merged = {k: v for name in SIM_NODES for k, v in overrides.get(name, {}).items()}
    together = Node(package="lwl2_ros", executable="suite", output="screen",
                    arguments=["--nodes", ",".join(SIM_NODES)], parameters=[params_file, merged],
                    condition=IfCondition(suite))
    return LaunchDescription([*args, *separate, together])
