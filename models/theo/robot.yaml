# Theo (ROBOTIS THORMANG3 upper body): robot configuration for lwl2_ros.
schema: 1
name: theo
title: Theo (ROBOTIS THORMANG3 upper body)
urdf: theo.urdf
capsules: capsules.yaml
base_link: pelvis_link
controlled_joints: [torso_y, r_arm_sh_p1, r_arm_sh_r, r_arm_sh_p2, r_arm_el_y, r_arm_wr_r, r_arm_wr_y, l_arm_sh_p1,
  l_arm_sh_r, l_arm_sh_p2, l_arm_el_y, l_arm_wr_r, l_arm_wr_y]
joint_selections:
  theo_13: [torso_y, r_arm_sh_p1, r_arm_sh_r, r_arm_sh_p2, r_arm_el_y, r_arm_wr_r, r_arm_wr_y, l_arm_sh_p1, l_arm_sh_r,
    l_arm_sh_p2, l_arm_el_y, l_arm_wr_r, l_arm_wr_y]
  theo_15_all_arm: [torso_y, r_arm_sh_p1, r_arm_sh_r, r_arm_sh_p2, r_arm_el_y, r_arm_wr_r, r_arm_wr_y, r_arm_wr_p,
    l_arm_sh_p1, l_arm_sh_r, l_arm_sh_p2, l_arm_el_y, l_arm_wr_r, l_arm_wr_y, l_arm_wr_p]
  theo_13_alt_with_gripper: [torso_y, r_arm_sh_p1, r_arm_sh_r, r_arm_sh_p2, r_arm_el_y, r_arm_wr_r, r_arm_grip,
    l_arm_sh_p1, l_arm_sh_r, l_arm_sh_p2, l_arm_el_y, l_arm_wr_r, l_arm_grip]
locked_joint_values: {}
joints_of_interest: {root: pelvis_link, r_shoulder: r_arm_sh_p2_link, r_elbow: r_arm_el_y_link, r_hand: r_arm_wr_p_link,
  l_shoulder: l_arm_sh_p2_link, l_elbow: l_arm_el_y_link, l_hand: l_arm_wr_p_link}
hand_tips: {r_hand: r_arm_end_link, l_hand: l_arm_end_link}
collision:
  max_joints_apart: 2
  exclude_zero_pose_overlap: true
  allowed_pairs: []
  clearance_margin_m: 0.01
control_period_s: 0.008
source:
  repo: ROBOTIS-GIT/ROBOTIS-THORMANG-Common
  commit: c1159a16dfdca00db1c9b00fed78c2e116e338a9
  commit_date: '2018-04-02'
  paths: [thormang3_description/urdf/thormang3.xacro, thormang3_description/urdf/thormang3.structure.arm.xacro,
    thormang3_description/urdf/thormang3.structure.head.xacro, thormang3_description/meshes/*.stl]
  license: 'repo LICENSE file: BSD-3-Clause (Copyright 2014 ROBOTIS); thormang3_description/package.xml declares
    ''Apache 2.0'' (inconsistent; treat as BSD-3/Apache-2.0, both permissive)'
  flattened: originals/thormang3_description/thormang3_flattened_by_xacro.urdf (xacro 2.1.1 from PyPI)
  dynamixel_ids: {r_arm_sh_p1: 1, l_arm_sh_p1: 2, r_arm_sh_r: 3, l_arm_sh_r: 4, r_arm_sh_p2: 5, l_arm_sh_p2: 6,
    r_arm_el_y: 7, l_arm_el_y: 8, r_arm_wr_r: 9, l_arm_wr_r: 10, r_arm_wr_y: 11, l_arm_wr_y: 12, r_arm_wr_p: 13,
    l_arm_wr_p: 14, torso_y: 27, head_y: 28, head_p: 29, l_arm_grip: 30, r_arm_grip: 31, note: from thormang3_description/doc/robotis_thormang3.xlsx
      (also real masses/COM/inertia; URDF inertias are placeholders)}
