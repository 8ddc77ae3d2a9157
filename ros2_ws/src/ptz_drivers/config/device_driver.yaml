# Parameters of ptz_drivers device_driver_node; one node per real camera, namespaced by camera id
# (`ptz live` starts them from the network file's `devices:` block, scripts/orchestrator/devices.py).
/**:
  ros__parameters:
    protocol: onvif
    state_rate_hz: 20.0         # ptz/state, joint_states, camera_info (>= 10)
    poll_rate_hz: 10.0          # GetStatus
    request_timeout_s: 1.0
    fault_after_s: 2.0          # unanswered this long: fault mode, then reconnect with back-off
    reconnect_min_s: 0.5
    reconnect_max_s: 10.0
    min_speed_fraction: 0.05
    max_step_lead_s: 60.0
