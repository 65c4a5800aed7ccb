# COMAN (IIT/ADVR, upper body): robot configuration for lwl2_ros.
schema: 1
name: coman
title: COMAN (IIT/ADVR, upper body)
urdf: coman.urdf
capsules: capsules.yaml
base_link: Waist
controlled_joints: [WaistSag, WaistYaw, RShSag, RShLat, RShYaw, RElbj, RForearmPlate, LShSag, LShLat, LShYaw, LElbj,
  LForearmPlate]
joint_selections:
  coman_12: [WaistSag, WaistYaw, RShSag, RShLat, RShYaw, RElbj, RForearmPlate, LShSag, LShLat, LShYaw, LElbj, LForearmPlate]
  coman_11_bone_effective: [WaistLat, WaistSag, WaistYaw, RShSag, RShLat, RShYaw, RElbj, LShSag, LShLat, LShYaw,
    LElbj]
  coman_13_yart_rule: [WaistLat, WaistSag, WaistYaw, RShSag, RShLat, RShYaw, RElbj, RForearmPlate, LShSag, LShLat,
    LShYaw, LElbj, LForearmPlate]
locked_joint_values: {}
joints_of_interest: {root: Waist, r_shoulder: RShr, r_elbow: RElb, r_hand: RWrMot2, l_shoulder: LShr, l_elbow: LElb,
  l_hand: LWrMot2}
hand_tips: {r_hand: RSoftHand, l_hand: LSoftHand}
collision:
  max_joints_apart: 2
  exclude_zero_pose_overlap: true
  allowed_pairs: []
  clearance_margin_m: 0.01
control_period_s: 0.008
source:
  repo: ADVRHumanoids/iit-coman-ros-pkg
  commit: a16270bc6d450418aabce4db16d7c0b102a22479
  commit_date: '2023-07-16'
  paths: [coman_urdf/urdf/coman.urdf.xacro, coman_urdf/urdf/parts/*.xacro, coman_urdf/meshes/simple/*.capsule]
  meshes: sjchoi86/yart@341af49b6d503af8bc11ea854a43db8512b96f76 urdf/coman/visual/*.STL (identical blobs to ADVR
    coman_urdf/meshes/*.STL)
  license: 'ADVR repo: BSD-3-Clause (Copyright 2013 EnricoMingo); yart copy: MIT (Copyright 2020 Sungjoon)'
  flattened: originals/coman_urdf_advr/coman_flattened_by_xacro.urdf (xacro 2.1.1, forearms+softhands+xtion)
  author_variant: sjchoi86/yart urdf/coman/coman_urdf.xml (paper author's edited copy)
