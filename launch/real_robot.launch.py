"""Puppeteering a real robot: (mocap_player) → retargeter → transition_planner → collision_guard → robot_driver.

    ros2 launch lwl2_ros real_robot.launch.py robot:=theo output_topic:=/theo/joint_command \
        state_topic:=/theo/joint_states output_type:=joint_state source:=''   # '' = a live mocap bridge

The driver runs closed loop: `state_topic` is the robot's measured joint states (sensor_msgs/JointState); it
sends nothing before they arrive and starts from the measured pose. Parameters come from config/<robot>.yaml
(or `params_file:=...`); `suite:=true` runs the nodes in one process. E-stop:
`ros2 topic pub /lwl2/estop std_msgs/msg/Bool "{data: true}"` (any QoS) or
`ros2 service call /collision_guard/estop std_srvs/srv/Trigger`; it latches until a re-arm, after the release
(`ros2 topic pub -t 3 /lwl2/estop std_msgs/msg/Bool "{data: false}"`):
`ros2 service call /collision_guard/rearm std_srvs/srv/Trigger` (or `/lwl2/rearm`, std_msgs/Empty).
`namespace:=/theo_a` moves the whole chain there (`/theo_a/joint_commands`, `/theo_a/lwl2/estop`,
`/theo_a/collision_guard/rearm`, ...; config/<robot>.yaml is keyed for it); `/lwl2/estop_all` stops every chain,
each is re-armed in its own namespace. The robot's own `output_topic` and `state_topic` stay as given.
`rsp:=true` (default) starts robot_state_publisher (the robot's TF from its URDF and `joint_states`; it publishes
`robot_description` in the chain's place, the meshes as file:// URIs) and a static transform `mocap_frame` (world) →
the base link; `markers:=true` (default) the skeleton_markers node (`mocap/markers`); `rviz:=true` opens RViz with
config/lwl2.rviz.
`launch` and `launch_ros` are imported inside generate_launch_description, so this file can be compiled and
checked without them.
"""

ROBOT_NODES = ("retargeter", "transition_planner", "collision_guard", "robot_driver")


def generate_launch_description():
    """The launch description (needs a ROS 2 install with launch and launch_ros)."""
    from launch.actions import DeclareLaunchArgument
    from launch.conditions import IfCondition, UnlessCondition
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
    from launch_ros.actions import Node
    from launch_ros.parameter_descriptions import ParameterValue
    from launch_ros.substitutions import FindPackageShare

    from launch import LaunchDescription, Substitution
    from lwl2_ros.cli.launch_substitutions import launch_substitutions

    def perform_substitutions(context, subs):  # launch.utilities, when a substitution is performed
        from launch.utilities import perform_substitutions as perform

        return perform(context, subs)

    NamespacedParams, RobotFile = launch_substitutions(Substitution, perform_substitutions)

    robot = LaunchConfiguration("robot")
    namespace = LaunchConfiguration("namespace")
    params_file = NamespacedParams(LaunchConfiguration("params_file"), namespace)
    suite = LaunchConfiguration("suite")
    source = LaunchConfiguration("source")
    rsp = LaunchConfiguration("rsp")
    # with rsp, robot_state_publisher publishes /robot_description (the meshes as file:// URIs), not the chain
    own_description = PythonExpression(["'", rsp, "'.lower() not in ('true', '1')"])
    overrides = {
        "retargeter": {"method": LaunchConfiguration("method")},
        "robot_driver": {"output_topic": LaunchConfiguration("output_topic"),
                         "output_type": LaunchConfiguration("output_type"),
                         "state_topic": LaunchConfiguration("state_topic"),
                         "publish_description": own_description},
    }
    args = [
        DeclareLaunchArgument("robot", default_value="theo", description="robot folder name (theo, coman)"),
        DeclareLaunchArgument("params_file", description="node parameters (default config/<robot>.yaml)",
                              default_value=PathJoinSubstitution([FindPackageShare("lwl2_ros"), "config",
                                                                  [robot, ".yaml"]])),
        DeclareLaunchArgument("source", default_value="",
                              description="mocap_player source ('' = no player: a live bridge publishes)"),
        DeclareLaunchArgument("method", default_value="lwl2", description="retargeting method: lwl2 or ik"),
        DeclareLaunchArgument("output_topic", default_value=["/", robot, "/joint_command"],
                              description="the robot's command topic"),
        DeclareLaunchArgument("state_topic", default_value=["/", robot, "/joint_states"],
                              description="the robot's measured joint states (required: the driver runs closed loop)"),
        DeclareLaunchArgument("output_type", default_value="joint_state",
                              description="joint_state, float64_multi_array or joint_trajectory"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="ROS namespace of the whole chain, e.g. /theo_a ('' = the root): its topics "
                              "become /theo_a/joint_commands, ..., its e-stop /theo_a/lwl2/estop; /lwl2/estop_all "
                              "stops every chain"),
        DeclareLaunchArgument("suite", default_value="false", description="run the nodes in one process"),
        DeclareLaunchArgument("rsp", default_value="true",
                              description="robot_state_publisher: the robot's TF from its URDF and /joint_states (it "
                              "then publishes /robot_description, the meshes as file:// URIs, in the chain's place)"),
        DeclareLaunchArgument("mocap_frame", default_value="world",
                              description="the skeleton's frame: with rsp, a static transform puts the robot's base "
                              "link at its origin"),
        DeclareLaunchArgument("markers", default_value="true",
                              description="skeleton_markers: the mocap skeleton as markers on /mocap/markers"),
        DeclareLaunchArgument("rviz", default_value="false", description="open RViz with config/lwl2.rviz"),
    ]
    has_source = PythonExpression(["'", source, "' != ''"])
    player = Node(package="lwl2_ros", executable="mocap_player", name="mocap_player", namespace=namespace,
                  output="screen",
                  parameters=[params_file, {"source": source}], condition=IfCondition(has_source))
    separate = [
        Node(package="lwl2_ros", executable=name, name=name, namespace=namespace, output="screen",
             parameters=[params_file, overrides.get(name, {})], condition=UnlessCondition(suite))
        for name in ROBOT_NODES
    ]
    merged = {k: v for name in ROBOT_NODES for k, v in overrides.get(name, {}).items()}
    together = Node(package="lwl2_ros", executable="suite", namespace=namespace, output="screen",
                    arguments=["--nodes", ",".join(ROBOT_NODES)], parameters=[params_file, merged],
                    condition=IfCondition(suite))
    view = [
        Node(package="robot_state_publisher", executable="robot_state_publisher", name="robot_state_publisher",
             namespace=namespace, output="screen", condition=IfCondition(rsp),
             parameters=[{"robot_description": ParameterValue(RobotFile(robot, "description"), value_type=str)}]),
        Node(package="tf2_ros", executable="static_transform_publisher", name="mocap_frame_publisher",
             namespace=namespace, output="screen", condition=IfCondition(rsp),
             arguments=["--frame-id", LaunchConfiguration("mocap_frame"), "--child-frame-id",
                        RobotFile(robot, "base_link")]),
        Node(package="lwl2_ros", executable="skeleton_markers", name="skeleton_markers", namespace=namespace,
             output="screen", parameters=[params_file, {}], condition=IfCondition(LaunchConfiguration("markers"))),
        Node(package="rviz2", executable="rviz2", name="rviz2", output="screen",
             condition=IfCondition(LaunchConfiguration("rviz")),
             arguments=["-d", PathJoinSubstitution([FindPackageShare("lwl2_ros"), "config", "lwl2.rviz"]), "-f",
                        RobotFile(robot, "base_link")]),
    ]
    return LaunchDescription([*args, player, *separate, together, *view])
