"""The robot and the human it follows: robot folders and URDFs, kinematics, IK, joint targets, the skeleton type and
its plausibility."""
