# Capsules: segment end points a, b in the link frame [m], radius [m].
schema: 1
robot: coman
source: capsules_suggested of ../shared/robots/kinematics/coman.yaml (link frames)
capsules:
- name: pelvis
  link: Waist
  a: [-0.025, 0.0, 0.01]
  b: [-0.025, 0.0, 0.09]
  radius: 0.065
- name: torso
  link: DWYTorso
  a: [-0.034, 0.0, 0.07]
  b: [-0.034, 0.0, 0.15]
  radius: 0.1
- name: r_shoulder
  link: RShp
  a: [-0.005, -0.06, 0.0]
  b: [-0.005, -0.06, 0.0]
  radius: 0.06
- name: l_shoulder
  link: LShp
  a: [-0.005, 0.06, 0.0]
  b: [-0.005, 0.06, 0.0]
  radius: 0.06
- name: r_upper_arm
  link: RShy
  a: [-0.005, -0.007, -0.045]
  b: [-0.005, -0.007, -0.125]
  radius: 0.048
- name: l_upper_arm
  link: LShy
  a: [-0.005, 0.007, -0.045]
  b: [-0.005, 0.007, -0.125]
  radius: 0.048
- name: r_elbow_forearm
  link: RForearm
  a: [-0.007, 0.0, 0.09]
  b: [-0.007, 0.0, -0.06]
  radius: 0.048
- name: l_elbow_forearm
  link: LForearm
  a: [-0.007, -0.0, 0.09]
  b: [-0.007, -0.0, -0.06]
  radius: 0.048
- name: r_hand
  link: RSoftHand
  a: [0.03, 0.0, -0.01]
  b: [0.03, 0.0, -0.08]
  radius: 0.055
- name: l_hand
  link: LSoftHand
  a: [0.03, -0.0, -0.01]
  b: [0.03, -0.0, -0.08]
  radius: 0.055
