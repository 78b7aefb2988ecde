"""ROS-free core of lang2ltl2_zenoh: session settings, key expressions, CDR (never rclpy)."""
