# Capsules: segment end points a, b in the link frame [m], radius [m].
schema: 1
robot: theo
source: capsules_suggested of ../shared/robots/kinematics/theo_thormang3.yaml (link
  frames)
capsules:
- name: pelvis
  link: pelvis_link
  a: [-0.015, -0.06, 0.065]
  b: [-0.015, 0.06, 0.065]
  radius: 0.08
- name: chest_low
  link: chest_link
  a: [-0.017, -0.07, 0.06]
  b: [-0.017, 0.07, 0.06]
  radius: 0.075
- name: chest_high
  link: chest_link
  a: [-0.017, -0.075, 0.155]
  b: [-0.017, 0.075, 0.155]
  radius: 0.075
- name: head
  link: head_p_link
  a: [0.019, 0.044, 0.02]
  b: [0.019, 0.044, 0.09]
  radius: 0.06
- name: l_shoulder_block
  link: l_arm_sh_p1_link
  a: [-0.03, 0.045, -0.017]
  b: [0.03, 0.045, -0.017]
  radius: 0.045
- name: r_shoulder_block
  link: r_arm_sh_p1_link
  a: [-0.03, -0.045, -0.017]
  b: [0.03, -0.045, -0.017]
  radius: 0.045
- name: l_shoulder_roll
  link: l_arm_sh_r_link
  a: [-0.09, 0.0, 0.0]
  b: [-0.03, 0.0, 0.0]
  radius: 0.033
- name: r_shoulder_roll
  link: r_arm_sh_r_link
  a: [-0.09, -0.0, 0.0]
  b: [-0.03, -0.0, 0.0]
  radius: 0.033
- name: l_upper_arm
  link: l_arm_sh_p2_link
  a: [0.01, 0.04, 0.0]
  b: [0.01, 0.165, 0.0]
  radius: 0.055
- name: r_upper_arm
  link: r_arm_sh_p2_link
  a: [0.01, -0.04, 0.0]
  b: [0.01, -0.165, 0.0]
  radius: 0.055
- name: l_forearm
  link: l_arm_el_y_link
  a: [0.02, 0.01, -0.057]
  b: [0.125, 0.01, -0.057]
  radius: 0.052
- name: r_forearm
  link: r_arm_el_y_link
  a: [0.02, -0.01, -0.057]
  b: [0.125, -0.01, -0.057]
  radius: 0.052
- name: l_wrist
  link: l_arm_wr_y_link
  a: [0.022, 0.0, -0.045]
  b: [0.022, 0.0, -0.045]
  radius: 0.048
- name: r_wrist
  link: r_arm_wr_y_link
  a: [0.022, -0.0, -0.045]
  b: [0.022, -0.0, -0.045]
  radius: 0.048
- name: l_hand
  link: l_arm_wr_p_link
  a: [0.02, 0.045, 0.0]
  b: [0.115, 0.045, 0.0]
  radius: 0.045
- name: r_hand
  link: r_arm_wr_p_link
  a: [0.02, -0.045, 0.0]
  b: [0.115, -0.045, 0.0]
  radius: 0.045
