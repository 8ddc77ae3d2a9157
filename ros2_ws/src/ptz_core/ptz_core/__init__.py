"""ROS-free shared models of ptz-network (camera geometry, motion models, Kalman steps, geodesy,
scenarios). Never imports rclpy, so the simulator, tracker and planner all import it without a cycle.
"""
