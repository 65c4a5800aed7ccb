# Keypoint → OptiTrack Motive bone names, tried in order; the first bone a streamed skeleton has wins.
# Names are matched case-insensitively, with the asset prefix dropped (`Skeleton1_LUArm` is `LUArm`).
# The three lists cover Motive's bone naming settings (Data Streaming pane, "Bone Naming Convention"):
#   Motive: Hip, Ab, Chest, Neck, Head, LShoulder (clavicle), LUArm, LFArm, LHand, LThigh, LShin, LFoot, LToe
#   FBX:    Hips, Spine, Spine1, Neck, Head, LeftShoulder (clavicle), LeftArm, LeftForeArm, LeftHand, LeftUpLeg, ...
#   BVH:    Hips, Chest, Chest2, Neck, Head, LeftCollar (clavicle), LeftShoulder, LeftElbow, LeftWrist, LeftHip, ...
# FBX's LeftShoulder is the clavicle and BVH's the upper arm: the FBX name LeftArm comes first, so a skeleton
# with both (FBX naming) gets the upper arm, and one without LeftArm (BVH naming) gets BVH's LeftShoulder.
# A bone's position is its proximal joint: LUArm's is the shoulder joint, LFArm's the elbow, LThigh's the hip.
schema: lwl2_ros.natnet_bones
version: 1
bones:
  hips: [Hip, Hips]
  r_shoulder: [RUArm, RightArm, RightShoulder]
  r_elbow: [RFArm, RightForeArm, RightElbow]
  r_hand: [RHand, RightHand, RightWrist]
  l_shoulder: [LUArm, LeftArm, LeftShoulder]
  l_elbow: [LFArm, LeftForeArm, LeftElbow]
  l_hand: [LHand, LeftHand, LeftWrist]
  r_hip: [RThigh, RightUpLeg, RightHip]
  l_hip: [LThigh, LeftUpLeg, LeftHip]
