"""The simulated PTZ driver's ROS-free core: the head's axes (axes), what a command means (commands)
and the lockstep time grids (schedule); camera_driver_node adapts them, ptz_eval.runner uses them."""
