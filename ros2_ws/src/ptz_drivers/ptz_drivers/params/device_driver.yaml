# Parameters of ptz_drivers device_driver_node (a real PTZ camera's driver): each declared once, here; the
# node declares them from this file (ptz_common.params.declare_params; format: ptz_core.parameters).
# The values the orchestrator passes are in config/device_driver.yaml. Credentials are never parameters
# (ptz_drivers.credentials: the environment or a file only its owner can read).
device_driver:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: Scenario (network file) name or YAML path; the camera's model and limits come from it.
  camera_id:
    type: string
    read_only: true
    default: ""
    description: Camera id in the scenario; empty = the node's namespace.
  protocol:
    type: string
    read_only: true
    default: "onvif"
    choices: ["onvif"]
    description: Device protocol (the back-end; docs/cameras.md says how to add one).
  address:
    type: string
    read_only: true
    default: ""
    description: The device's host:port (its ONVIF device service); empty = the camera is not configured.
  profile_token:
    type: string
    read_only: true
    default: ""
    description: Media profile to drive; empty = the first profile with a PTZ configuration.
  calibration:
    type: string
    read_only: true
    default: ""
    description: >-
      PTZ calibration file (ptz_drivers.calibration: native units -> pan/tilt rad, zoom factor);
      empty = linear over the device's ranges and the scenario camera's limits.
  credentials_file:
    type: string
    read_only: true
    default: ""
    description: >-
      YAML file of credentials by camera id (owner-only permissions, else refused); empty = the
      environment (PTZ_<CAMERA_ID>_USER / _PASSWORD, then PTZ_CAMERA_USER / _PASSWORD).
  state_rate_hz:
    type: double
    read_only: true
    default: 20.0
    min: 10.0
    max: 200.0
    description: Rate of ptz/state, joint_states and camera_info, Hz (>= 10).
  poll_rate_hz:
    type: double
    read_only: true
    default: 10.0
    min: 0.5
    max: 50.0
    description: GetStatus polling rate, Hz (the published position is at most one poll period old).
  request_timeout_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.05
    max: 30.0
    description: A device request not answered within this, s, counts as a failure.
  fault_after_s:
    type: double
    read_only: true
    default: 2.0
    min: 0.1
    max: 60.0
    description: The device unanswered for this long, s, puts the driver in fault mode (then it reconnects).
  reconnect_min_s:
    type: double
    read_only: true
    default: 0.5
    min: 0.05
    max: 60.0
    description: First reconnect back-off, s (doubled after each failed attempt).
  reconnect_max_s:
    type: double
    read_only: true
    default: 10.0
    min: 0.1
    max: 600.0
    description: Longest reconnect back-off, s.
  settle_tolerance:
    type: double
    read_only: true
    default: 0.01
    min: 0.0
    max: 1.0
    description: >-
      A move is over when the device says idle or every axis is within this of its goal (rad for
      pan/tilt, zoom factor for zoom).
  min_speed_fraction:
    type: double
    read_only: true
    default: 0.05
    min: 0.0
    max: 1.0
    description: >-
      A command's slew speed (> 0; 0 = the axis's max) below this fraction of its axis's max speed is
      refused; non-finite or negative speeds are refused too (ptz_core.driver.commands).
  max_step_lead_s:
    type: double
    read_only: true
    default: 60.0
    min: 1.0
    max: 86400.0
    description: >-
      A command whose plan step's transition_start or dwell_end lies further ahead of the clock is
      refused, s (keep it above the planner's horizon).
