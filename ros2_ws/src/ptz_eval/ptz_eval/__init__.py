"""ROS-free evaluation of ptz-network: in-process runs, metrics, policy comparison, plots, reports."""
