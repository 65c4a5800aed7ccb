"""Human pose → robot pose: features, the LWL² look-up over the pose bank, refinement toward joint targets, the pose
graph and the streaming retargeter."""
