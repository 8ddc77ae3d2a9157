"""Thin ROS 2 adapter helpers shared by ptz-network nodes (the only shared code that imports rclpy)."""
