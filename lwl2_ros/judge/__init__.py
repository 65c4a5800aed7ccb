"""An independent judge of recorded command streams (`lwl2 bench faults`).

It builds everything it needs itself from the robot's URDF: its own Pinocchio model for the link poses, its
own python-fcl and coal objects for the URDF collision geometry (boxes, cylinders, spheres, capsules and
meshes read with trimesh), its own pair filter, the joint and velocity limits. It imports nothing of the
project's checkers: from `lwl2_ros` only `core.robot_spec` (which URDF, which joints are controlled, the
control period) and `core.errors` (the root exception). `test/test_layering.py` holds that rule.

Every recorded JointState is scored: unsafe when malformed, outside the joint limits, colliding (coal or
python-fcl), when the straight joint-space motion from the previous command passes through a collision
(the swept check, certified with a reach bound per joint), or over the velocity limits over windows of
receipt time.
"""
