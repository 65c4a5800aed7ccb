# Capsules: segment end points a, b in the link frame [m], radius [m].
schema: 1
robot: theo
source: 'tools/fit_capsules.py: fitted to the visual meshes of ROBOTIS-GIT/ROBOTIS-THORMANG-Common @ c1159a16df
  (meshes/, flattened thormang3.xacro); every vertex of each link''s mesh inside that link''s capsules (each mesh
  face inside one capsule), end points on a 0.1 mm grid, radii rounded up'
capsules:
- name: pelvis_0
  link: pelvis_link
  a: [-0.0491, -0.0025, 0.1018]
  b: [0.0053, 0.0, 0.106]
  radius: 0.068
- name: pelvis_1
  link: pelvis_link
  a: [-0.0042, 0.0386, 0.053]
  b: [-0.0042, -0.0386, 0.053]
  radius: 0.1082
- name: chest_0
  link: chest_link
  a: [-0.0206, -0.0222, 0.0646]
  b: [-0.0204, 0.0219, 0.0646]
  radius: 0.1118
- name: chest_1
  link: chest_link
  a: [-0.0349, 0.0265, 0.0881]
  b: [-0.026, -0.0513, 0.0948]
  radius: 0.1142
- name: chest_2
  link: chest_link
  a: [-0.0222, -0.0951, 0.1643]
  b: [-0.0215, 0.0934, 0.1623]
  radius: 0.0767
- name: r_arm_sh_p1
  link: r_arm_sh_p1_link
  a: [-0.0497, -0.0378, -0.0148]
  b: [0.0437, -0.0378, -0.0148]
  radius: 0.0587
- name: r_arm_sh_r
  link: r_arm_sh_r_link
  a: [-0.0309, -0.0013, 0.0]
  b: [-0.0877, -0.0013, 0.0]
  radius: 0.0453
- name: r_arm_sh_p2_0
  link: r_arm_sh_p2_link
  a: [-0.0001, -0.1542, -0.0]
  b: [0.023, -0.18, 0.0005]
  radius: 0.0683
- name: r_arm_sh_p2_1
  link: r_arm_sh_p2_link
  a: [-0.0, -0.1192, -0.0]
  b: [0.0, -0.0168, 0.0]
  radius: 0.0457
- name: r_arm_el_y_0
  link: r_arm_el_y_link
  a: [0.1173, -0.03, -0.057]
  b: [0.0155, -0.0097, -0.0604]
  radius: 0.0566
- name: r_arm_el_y_1
  link: r_arm_el_y_link
  a: [0.0, -0.0, -0.1049]
  b: [0.0, 0.0, -0.0146]
  radius: 0.0378
- name: r_arm_wr_r
  link: r_arm_wr_r_link
  a: [0.0225, -0.0, -0.0356]
  b: [0.0243, -0.0, 0.0427]
  radius: 0.0326
- name: r_arm_wr_y
  link: r_arm_wr_y_link
  a: [0.045, -0.0026, -0.045]
  b: [-0.0, -0.0, -0.0476]
  radius: 0.0508
- name: r_arm_wr_p
  link: r_arm_wr_p_link
  a: [0.0049, -0.0446, 0.0]
  b: [0.078, -0.045, 0.0]
  radius: 0.0527
- name: r_arm_grip
  link: r_arm_grip_link
  a: [0.0, -0.0002, -0.0]
  b: [0.0816, -0.0334, -0.0]
  radius: 0.0185
- name: r_arm_grip_1
  link: r_arm_grip_1_link
  a: [0.0, 0.0002, -0.0]
  b: [0.0816, 0.0334, -0.0]
  radius: 0.0185
- name: l_arm_sh_p1
  link: l_arm_sh_p1_link
  a: [-0.0497, 0.0378, -0.0148]
  b: [0.0437, 0.0378, -0.0148]
  radius: 0.0587
- name: l_arm_sh_r
  link: l_arm_sh_r_link
  a: [-0.0309, 0.0013, -0.0]
  b: [-0.0877, 0.0013, 0.0]
  radius: 0.0453
- name: l_arm_sh_p2_0
  link: l_arm_sh_p2_link
  a: [0.0, 0.1192, 0.0]
  b: [-0.0, 0.0168, -0.0]
  radius: 0.0457
- name: l_arm_sh_p2_1
  link: l_arm_sh_p2_link
  a: [0.0106, 0.1689, 0.0489]
  b: [0.0099, 0.1669, -0.0427]
  radius: 0.0513
- name: l_arm_el_y_0
  link: l_arm_el_y_link
  a: [0.0, 0.0, -0.1049]
  b: [-0.0, 0.0, -0.0146]
  radius: 0.0378
- name: l_arm_el_y_1
  link: l_arm_el_y_link
  a: [0.0086, 0.0111, -0.0531]
  b: [0.1222, 0.03, -0.057]
  radius: 0.0519
- name: l_arm_wr_r
  link: l_arm_wr_r_link
  a: [0.0243, -0.0, 0.0427]
  b: [0.0225, -0.0, -0.0356]
  radius: 0.0326
- name: l_arm_wr_y
  link: l_arm_wr_y_link
  a: [-0.0, 0.0, -0.0476]
  b: [0.045, 0.0026, -0.045]
  radius: 0.0508
- name: l_arm_wr_p
  link: l_arm_wr_p_link
  a: [0.005, 0.0446, -0.0]
  b: [0.078, 0.045, -0.0]
  radius: 0.0527
- name: l_arm_grip
  link: l_arm_grip_link
  a: [0.0001, 0.0002, -0.0]
  b: [0.0816, 0.0334, -0.0]
  radius: 0.0185
- name: l_arm_grip_1
  link: l_arm_grip_1_link
  a: [0.0001, -0.0002, 0.0]
  b: [0.0816, -0.0334, -0.0]
  radius: 0.0185
- name: head_y
  link: head_y_link
  a: [-0.0, -0.0427, 0.0243]
  b: [0.0, 0.0356, 0.0225]
  radius: 0.0326
- name: head_p_0
  link: head_p_link
  a: [-0.0, 0.045, 0.0979]
  b: [-0.0, 0.0467, -0.0062]
  radius: 0.0495
- name: head_p_1
  link: head_p_link
  a: [0.0241, 0.0085, 0.0292]
  b: [0.0505, 0.0586, 0.0292]
  radius: 0.0547
