"""ROS-free core (no rclpy, no *_msgs imports)."""
