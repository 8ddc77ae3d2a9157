"""Foxglove view of a ptz-network: a WebSocket server for a running graph (view_node) and an MCAP
export of any bag (export), both over one ROS-free conversion (scene, annotations, stats, view)."""
