<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lwl2_ros</name>
  <version>0.1.0</version>
  <description>Live humanoid puppeteering from human motion capture by Locally Weighted Latent Learning
    (LWL², Choi, Pan, Kim, RSS 2020): shared-latent WAE retargeting, capsule and FCL self-collision checks,
    pose-graph transitions, as rclpy nodes and the lwl2 command line.</description>
  <maintainer email="lwl2-ros@example.org">lwl2_ros developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pinocchio (with coal), python-fcl, pybullet, rosbags, onnxruntime: pip, see requirements.txt; the native
       extension (lwl2_ros/core/native/) builds against the pip `pin` wheel's headers with pybind11 and
       cmeel-eigen from pip, so install requirements.txt before colcon build -->
  <build_depend>python3-setuptools</build_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
