<?xml version="1.0"?>
<!-- Theo (ROBOTIS THORMANG3 upper body): authored by tools/author_robot_models.py from tabulated kinematic facts; see README.md. Primitive geometry only. -->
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
      <origin xyz="-0.015 0 0.063" rpy="0 0 0"/>
      <geometry><box size="0.17 0.24 0.162"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.015 0 0.065" rpy="0 0 0"/>
      <geometry><box size="0.104 0.181102 0.104"/></geometry>
    </collision>
  </link>
  <link name="chest_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.01725 0 0.0998" rpy="0 0 0"/>
      <geometry><box size="0.1455 0.304 0.2584"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.017 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.0975 0.197283 0.0975"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.017 0 0.155" rpy="0 0 0"/>
      <geometry><box size="0.0975 0.207283 0.0975"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_p1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.003 -0.04175 -0.0177" rpy="0 0 0"/>
      <geometry><box size="0.126 0.0835 0.0894"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 -0.045 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.09437 0.0585 0.0585"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 -0.0045 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.063 0.06"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.06 -0 0" rpy="0 0 0"/>
      <geometry><box size="0.0852047 0.0429 0.0429"/></geometry>
    </collision>
  </link>
  <link name="r_arm_sh_p2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.01 -0.10525 0" rpy="0 0 0"/>
      <geometry><box size="0.087 0.2105 0.12"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.01 -0.1025 0" rpy="0 0 0"/>
      <geometry><box size="0.0715 0.167008 0.0715"/></geometry>
    </collision>
  </link>
  <link name="r_arm_el_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0671 -0.0086 -0.057" rpy="0 0 0"/>
      <geometry><box size="0.2078 0.0908 0.114"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0725 -0.01 -0.057" rpy="0 0 0"/>
      <geometry><box size="0.144716 0.0676 0.0676"/></geometry>
    </collision>
  </link>
  <link name="r_arm_wr_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0282 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0564 0.042 0.096"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="r_arm_wr_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0225 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.087 0.09 0.09"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.022 -0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.0366614"/></geometry>
    </collision>
  </link>
  <link name="r_arm_wr_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.04325 -0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.1215 0.096 0.054"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0675 -0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.073 0.0585 0.054"/></geometry>
    </collision>
  </link>
  <link name="r_arm_grip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0384 -0.01135 0" rpy="0 0 0"/>
      <geometry><box size="0.1034 0.0493 0.025"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="r_arm_grip_1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0384 0.01135 0" rpy="0 0 0"/>
      <geometry><box size="0.1034 0.0493 0.025"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="l_arm_sh_p1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.003 0.04175 -0.0177" rpy="0 0 0"/>
      <geometry><box size="0.126 0.0835 0.0894"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0.045 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.09437 0.0585 0.0585"/></geometry>
    </collision>
  </link>
  <link name="l_arm_sh_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0.0045 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.063 0.06"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="-0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0852047 0.0429 0.0429"/></geometry>
    </collision>
  </link>
  <link name="l_arm_sh_p2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0.10525 0" rpy="0 0 0"/>
      <geometry><box size="0.087 0.2105 0.12"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.01 0.1025 0" rpy="0 0 0"/>
      <geometry><box size="0.0715 0.167008 0.0715"/></geometry>
    </collision>
  </link>
  <link name="l_arm_el_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0671 0.0086 -0.057" rpy="0 0 0"/>
      <geometry><box size="0.2078 0.0908 0.114"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0725 0.01 -0.057" rpy="0 0 0"/>
      <geometry><box size="0.144716 0.0676 0.0676"/></geometry>
    </collision>
  </link>
  <link name="l_arm_wr_r_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0282 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0564 0.042 0.096"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="l_arm_wr_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0225 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.087 0.09 0.09"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.022 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.0624 0.0624 0.0366614"/></geometry>
    </collision>
  </link>
  <link name="l_arm_wr_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0433 0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.1214 0.096 0.054"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.0675 0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.073 0.0585 0.054"/></geometry>
    </collision>
  </link>
  <link name="l_arm_grip_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0384 0.01135 0" rpy="0 0 0"/>
      <geometry><box size="0.1034 0.0493 0.025"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="l_arm_grip_1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0384 -0.01135 0" rpy="0 0 0"/>
      <geometry><box size="0.1034 0.0493 0.025"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="head_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0282" rpy="0 0 0"/>
      <geometry><box size="0.042 0.096 0.0564"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="head_p_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.01895 0.044 0.05575" rpy="0 0 0"/>
      <geometry><box size="0.0999 0.13 0.1535"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0.019 0.044 0.055" rpy="0 0 0"/>
      <geometry><box size="0.078 0.078 0.115827"/></geometry>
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
