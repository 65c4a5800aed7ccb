<?xml version="1.0"?>
<!-- Theo (ROBOTIS THORMANG3 upper body): authored by tools/author_robot_models.py from tabulated kinematic facts; geometry by tools/fit_capsules.py: visual = ROBOTIS' meshes, collision = convex hulls of the mesh parts (each inside one capsule); see README.md. -->
<robot name="theo">
  <material name="body"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="shell"><color rgba="0.2 0.35 0.6 1"/></material>
  <link name="pelvis_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_pelvis_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/pelvis_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/pelvis_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="chest_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_chest_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/chest_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/chest_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/chest_link_2.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_p1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_sh_p1_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_sh_p1_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_sh_r_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_sh_r_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_p2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_sh_p2_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_sh_p2_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_sh_p2_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_el_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_el_y_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_el_y_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_el_y_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_wr_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_wr_r_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_wr_r_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_wr_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_wr_y_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_wr_y_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_wr_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_wr_p_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_wr_p_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_grip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_grip_1_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_grip_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_grip_1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_r_arm_grip_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/r_arm_grip_1_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_sh_p1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_sh_p1_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_sh_p1_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_sh_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_sh_r_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_sh_r_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_sh_p2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_sh_p2_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_sh_p2_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_sh_p2_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_el_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_el_y_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_el_y_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_el_y_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_wr_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_wr_r_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_wr_r_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_wr_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_wr_y_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_wr_y_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_wr_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_wr_p_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_wr_p_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_grip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_grip_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_grip_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="l_arm_grip_1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_l_arm_grip_1_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/l_arm_grip_1_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="head_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_head_y_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/head_y_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="head_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/robotis_head_p_link.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/head_p_link_0.stl" scale="1 1 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/collision/head_p_link_1.stl" scale="1 1 1"/></geometry>
    </collision>
  </link>
  <link name="r_arm_end_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="l_arm_end_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="torso_y" type="revolute">
    <parent link="pelvis_link"/>
    <child link="chest_link"/>
    <origin xyz="0 0 0.1705" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.88496" upper="1.88496" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_sh_p1" type="revolute">
    <parent link="chest_link"/>
    <child link="r_arm_sh_p1_link"/>
    <origin xyz="0 -0.152 0.16" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_sh_r" type="revolute">
    <parent link="r_arm_sh_p1_link"/>
    <child link="r_arm_sh_r_link"/>
    <origin xyz="0.057 -0.06 -0.039" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_sh_p2" type="revolute">
    <parent link="r_arm_sh_r_link"/>
    <child link="r_arm_sh_p2_link"/>
    <origin xyz="-0.057 -0.033 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_el_y" type="revolute">
    <parent link="r_arm_sh_p2_link"/>
    <child link="r_arm_el_y_link"/>
    <origin xyz="0.03 -0.187 0.057" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.25664" upper="1.25664" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_wr_r" type="revolute">
    <parent link="r_arm_el_y_link"/>
    <child link="r_arm_wr_r_link"/>
    <origin xyz="0.171 -0.03 -0.057" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.82743" upper="2.82743" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_wr_y" type="revolute">
    <parent link="r_arm_wr_r_link"/>
    <child link="r_arm_wr_y_link"/>
    <origin xyz="0.039 0 0.045" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.41372" upper="1.41372" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_wr_p" type="revolute">
    <parent link="r_arm_wr_y_link"/>
    <child link="r_arm_wr_p_link"/>
    <origin xyz="0.045 0.045 -0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.41372" upper="1.41372" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_grip" type="revolute">
    <parent link="r_arm_wr_p_link"/>
    <child link="r_arm_grip_link"/>
    <origin xyz="0.0877 -0.0583 0" rpy="0 0 -0.698132"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.13446" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_grip_1" type="revolute">
    <parent link="r_arm_wr_p_link"/>
    <child link="r_arm_grip_1_link"/>
    <origin xyz="0.0877 -0.0317 0" rpy="0 0 0.698132"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.13446" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_sh_p1" type="revolute">
    <parent link="chest_link"/>
    <child link="l_arm_sh_p1_link"/>
    <origin xyz="0 0.152 0.16" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_sh_r" type="revolute">
    <parent link="l_arm_sh_p1_link"/>
    <child link="l_arm_sh_r_link"/>
    <origin xyz="0.057 0.06 -0.039" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_sh_p2" type="revolute">
    <parent link="l_arm_sh_r_link"/>
    <child link="l_arm_sh_p2_link"/>
    <origin xyz="-0.057 0.033 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_el_y" type="revolute">
    <parent link="l_arm_sh_p2_link"/>
    <child link="l_arm_el_y_link"/>
    <origin xyz="0.03 0.187 0.057" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.25664" upper="1.25664" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_wr_r" type="revolute">
    <parent link="l_arm_el_y_link"/>
    <child link="l_arm_wr_r_link"/>
    <origin xyz="0.171 0.03 -0.057" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.82743" upper="2.82743" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_wr_y" type="revolute">
    <parent link="l_arm_wr_r_link"/>
    <child link="l_arm_wr_y_link"/>
    <origin xyz="0.039 0 0.045" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.41372" upper="1.41372" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_wr_p" type="revolute">
    <parent link="l_arm_wr_y_link"/>
    <child link="l_arm_wr_p_link"/>
    <origin xyz="0.045 -0.045 -0.045" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.41372" upper="1.41372" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_grip" type="revolute">
    <parent link="l_arm_wr_p_link"/>
    <child link="l_arm_grip_link"/>
    <origin xyz="0.0877 0.0583 0" rpy="0 0 0.698132"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.13446" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="l_arm_grip_1" type="revolute">
    <parent link="l_arm_wr_p_link"/>
    <child link="l_arm_grip_1_link"/>
    <origin xyz="0.0877 0.0317 0" rpy="0 0 -0.698132"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.13446" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="head_y" type="revolute">
    <parent link="chest_link"/>
    <child link="head_y_link"/>
    <origin xyz="0 0 0.229" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="head_p" type="revolute">
    <parent link="head_y_link"/>
    <child link="head_p_link"/>
    <origin xyz="0 -0.045 0.039" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="6.5" effort="1000"/>
  </joint>
  <joint name="r_arm_end" type="fixed">
    <parent link="r_arm_wr_p_link"/>
    <child link="r_arm_end_link"/>
    <origin xyz="0.145 -0.045 0" rpy="0 0 0"/>
  </joint>
  <joint name="l_arm_end" type="fixed">
    <parent link="l_arm_wr_p_link"/>
    <child link="l_arm_end_link"/>
    <origin xyz="0.145 0.045 0" rpy="0 0 0"/>
  </joint>
</robot>
