"""rclpy nodes of lwl2_ros (the only package that imports rclpy and message packages); one module per node,
each runnable as `python -m lwl2_ros.nodes.<name>` or `ros2 run lwl2_ros <name>`."""
