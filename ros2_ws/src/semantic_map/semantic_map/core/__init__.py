"""ROS-free core of the semantic map package (no rclpy, no *_msgs imports)."""
