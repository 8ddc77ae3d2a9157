"""TF of the camera network: the camera_tf node (camera_tf_node) over its ROS-free core (network)."""
