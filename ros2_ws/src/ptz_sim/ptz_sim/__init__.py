"""Simulated world, simulated PTZ camera drivers, and rosbag record/replay nodes."""
