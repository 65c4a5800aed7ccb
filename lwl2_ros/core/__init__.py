"""Pure algorithms on numpy, scipy, pinocchio (with coal) and python-fcl. No rclpy, no torch."""
