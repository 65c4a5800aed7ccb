<?xml version="1.0"?>
<!-- COMAN (IIT/ADVR, upper body): authored by tools/author_robot_models.py from tabulated kinematic facts; see README.md. Primitive geometry only. -->
<robot name="coman">
  <material name="body"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="shell"><color rgba="0.2 0.35 0.6 1"/></material>
  <link name="Waist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.02545 0 0.04955" rpy="0 0 0"/>
      <geometry><box size="0.1569 0.126 0.2023"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.025 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.0845 0.0845 0.129646"/></geometry>
    </collision>
  </link>
  <link name="DWL">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0014" rpy="0 0 0"/>
      <geometry><box size="0.089 0.064 0.089"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="DWS">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="5e-05 0 0.00135" rpy="0 0 0"/>
      <geometry><box size="0.0881 0.1162 0.0871"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="DWYTorso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.03375 0 0.11315" rpy="0 0 0"/>
      <geometry><box size="0.2099 0.2216 0.2539"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.034 0 0.11" rpy="0 0 0"/>
      <geometry><box size="0.13 0.13 0.156378"/></geometry>
    </collision>
  </link>
  <link name="RShp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0053 -0.06145 0.0014" rpy="0 0 0"/>
      <geometry><box size="0.134 0.1127 0.134"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.005 -0.06 0" rpy="0 0 0"/>
      <geometry><box size="0.078 0.078 0.0458267"/></geometry>
    </collision>
  </link>
  <link name="RShr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.00835 -0.0017 0.00065" rpy="0 0 0"/>
      <geometry><box size="0.0739 0.0924 0.0915"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="RShy">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.00465 -0.00725 -0.08655" rpy="0 0 0"/>
      <geometry><box size="0.1047 0.1035 0.1705"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.005 -0.007 -0.085" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.116661"/></geometry>
    </collision>
  </link>
  <link name="RElb">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0073 0 -0.00525" rpy="0 0 0"/>
      <geometry><box size="0.0874 0.072 0.0835"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="RForearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.007 5e-05 -0.01395" rpy="0 0 0"/>
      <geometry><box size="0.1142 0.1083 0.1651"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.007 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.1072"/></geometry>
    </collision>
  </link>
  <link name="RWrMot2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0059 0.0034 -0.0003" rpy="0 0 0"/>
      <geometry><box size="0.0786 0.0478 0.0374"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="RWrMot3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0012 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.0724 0.0394 0.054"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="LShp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0053 0.06145 0.0014" rpy="0 0 0"/>
      <geometry><box size="0.134 0.1127 0.134"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0.06 0" rpy="0 0 0"/>
      <geometry><box size="0.078 0.078 0.0458267"/></geometry>
    </collision>
  </link>
  <link name="LShr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.00835 0.0017 0.00065" rpy="0 0 0"/>
      <geometry><box size="0.0739 0.0924 0.0915"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="LShy">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.00465 0.00725 -0.08655" rpy="0 0 0"/>
      <geometry><box size="0.1047 0.1035 0.1705"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0.007 -0.085" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.116661"/></geometry>
    </collision>
  </link>
  <link name="LElb">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0073 0 -0.00525" rpy="0 0 0"/>
      <geometry><box size="0.0874 0.072 0.0835"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="LForearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.007 5e-05 -0.01395" rpy="0 0 0"/>
      <geometry><box size="0.1142 0.1083 0.1651"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.007 -0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.1072"/></geometry>
    </collision>
  </link>
  <link name="LWrMot2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0059 0.0034 -0.0003" rpy="0 0 0"/>
      <geometry><box size="0.0786 0.0478 0.0374"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="LWrMot3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.0012 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.0724 0.0394 0.054"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="RSoftHand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.03105 -0.0023 -0.0462" rpy="0 0 0"/>
      <geometry><box size="0.1811 0.0438 0.1694"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.0715 0.0392 0.141617"/></geometry>
    </collision>
  </link>
  <link name="LSoftHand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.03105 0.0023 -0.0462" rpy="0 0 0"/>
      <geometry><box size="0.1811 0.0438 0.1694"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.03 -0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.0715 0.0392 0.141617"/></geometry>
    </collision>
  </link>
  <joint name="WaistLat" type="revolute">
    <parent link="Waist"/>
    <child link="DWL"/>
    <origin xyz="0.020282 0 0.119121" rpy="0 0 0"/>
    <axis xyz="0.939693 0 0.34202"/>
    <limit lower="-0.5236" upper="0.5235" velocity="4" effort="50"/>
  </joint>
  <joint name="WaistSag" type="revolute">
    <parent link="DWL"/>
    <child link="DWS"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3491" upper="0.8727" velocity="4" effort="50"/>
  </joint>
  <joint name="WaistYaw" type="revolute">
    <parent link="DWS"/>
    <child link="DWYTorso"/>
    <origin xyz="0 0 0.0475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3963" upper="1.3962" velocity="4" effort="50"/>
  </joint>
  <joint name="RShSag" type="revolute">
    <parent link="DWYTorso"/>
    <child link="RShp"/>
    <origin xyz="-0.014977 -0.0825 0.157708" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.4034" upper="1.6581" velocity="4" effort="50"/>
  </joint>
  <joint name="RShLat" type="revolute">
    <parent link="RShp"/>
    <child link="RShr"/>
    <origin xyz="0 -0.0733 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.094" upper="0.31415" velocity="4" effort="50"/>
  </joint>
  <joint name="RShYaw" type="revolute">
    <parent link="RShr"/>
    <child link="RShy"/>
    <origin xyz="0 0 -0.044808" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="4" effort="50"/>
  </joint>
  <joint name="RElbj" type="revolute">
    <parent link="RShy"/>
    <child link="RElb"/>
    <origin xyz="0.015 0 -0.135192" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3562" upper="0" velocity="4" effort="50"/>
  </joint>
  <joint name="RForearmPlate" type="revolute">
    <parent link="RElb"/>
    <child link="RForearm"/>
    <origin xyz="-0.015 0 -0.1078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="4" effort="5"/>
  </joint>
  <joint name="RWrj1" type="revolute">
    <parent link="RForearm"/>
    <child link="RWrMot2"/>
    <origin xyz="0 0 -0.08688" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.524" upper="0.524" velocity="4" effort="5"/>
  </joint>
  <joint name="RWrj2" type="revolute">
    <parent link="RWrMot2"/>
    <child link="RWrMot3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.395" upper="0.785375" velocity="4" effort="5"/>
  </joint>
  <joint name="LShSag" type="revolute">
    <parent link="DWYTorso"/>
    <child link="LShp"/>
    <origin xyz="-0.014977 0.0825 0.157708" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.4034" upper="1.6581" velocity="4" effort="50"/>
  </joint>
  <joint name="LShLat" type="revolute">
    <parent link="LShp"/>
    <child link="LShr"/>
    <origin xyz="0 0.0733 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.31415" upper="2.094" velocity="4" effort="50"/>
  </joint>
  <joint name="LShYaw" type="revolute">
    <parent link="LShr"/>
    <child link="LShy"/>
    <origin xyz="0 0 -0.044808" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="4" effort="50"/>
  </joint>
  <joint name="LElbj" type="revolute">
    <parent link="LShy"/>
    <child link="LElb"/>
    <origin xyz="0.015 0 -0.135192" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3562" upper="0" velocity="4" effort="50"/>
  </joint>
  <joint name="LForearmPlate" type="revolute">
    <parent link="LElb"/>
    <child link="LForearm"/>
    <origin xyz="-0.015 0 -0.1078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="4" effort="5"/>
  </joint>
  <joint name="LWrj1" type="revolute">
    <parent link="LForearm"/>
    <child link="LWrMot2"/>
    <origin xyz="0 0 -0.08688" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.524" upper="0.524" velocity="4" effort="5"/>
  </joint>
  <joint name="LWrj2" type="revolute">
    <parent link="LWrMot2"/>
    <child link="LWrMot3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.785375" upper="1.395" velocity="4" effort="5"/>
  </joint>
  <joint name="torso_joint" type="fixed">
    <parent link="DWYTorso"/>
    <child link="torso"/>
    <origin xyz="-0.014977 0 0.157708" rpy="0 0 0"/>
  </joint>
  <joint name="r_handj" type="fixed">
    <parent link="RWrMot3"/>
    <child link="RSoftHand"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
  </joint>
  <joint name="l_handj" type="fixed">
    <parent link="LWrMot3"/>
    <child link="LSoftHand"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
  </joint>
</robot>
