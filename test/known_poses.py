"""Hand-built robot poses shared by the tests (import as `from known_poses import ...`)."""

# Hand-built poses with both hands pulled across the chest (found once by least squares on the hand
# positions with the waist/torso held at zero; values rounded to 0.01 rad). They must collide.
ARMS_CROSSED = {
    "theo": [0.0, -0.02, -1.57, -1.57, -0.56, 2.83, 0.66, 0.02, 1.57, 1.57, 0.56, -2.83, -0.66],
    "coman": [0.0, 0.0, 0.69, 0.2, 1.2, -1.85, 1.34, 0.69, -0.2, -1.2, -1.85, 0.0],
}
