"""The ROS-free core of a real camera's driver: the device state machine (device), the device loop with
reconnect back-off (loop) and the PTZ state history (history); the command semantics and the plan-step
timeline are the ones the simulated driver uses (ptz_core.driver)."""
