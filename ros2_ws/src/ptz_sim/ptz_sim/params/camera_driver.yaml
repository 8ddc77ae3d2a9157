# Parameters of ptz_sim camera_driver_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/camera_driver.yaml (a test checks that they pass these specs).
camera_driver:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: Scenario name or YAML path (camera and occluders come from it).
  seed:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 2147483647
    description: Random seed of detections (mixed with the camera id).
  camera_id:
    type: string
    read_only: true
    default: ""
    description: Camera id in the scenario; empty = the node's namespace.
  state_rate_hz:
    type: double
    read_only: true
    default: 20.0
    min: 10.0
    max: 200.0
    description: Rate of ptz/state, joint_states and camera_info, Hz (>= 10).
  frame_rate_hz:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    max: 240.0
    description: Frame (detection) rate, Hz; 0 = the scenario's.
  ground_truth_timeout_s:
    type: double
    default: 1.0
    min: 0.01
    max: 60.0
    description: Ground truth older than this, s, is not used.
  autofocus:
    type: bool
    default: true
    description: >-
      Focus on the person nearest the image centre (others blur, 2008 Eq. 14); false = all in focus.
  false_positives_per_frame:
    type: double
    read_only: true
    default: -1.0
    max: 100.0
    description: Override of the scenario's false-positive rate (mean per frame); negative = the scenario's.
  publish_image:
    type: bool
    read_only: true
    default: false
    description: Publish a rendered view on preview/image (with preview/camera_info).
  image_rate_hz:
    type: double
    read_only: true
    default: 2.0
    min: 0.1
    max: 30.0
    description: Rate of the rendered view, Hz.
  scenario_start_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    description: >-
      Lockstep with the in-process runner (module doc) when > 0: ROS time (s) of scenario t = 0 (the
      world's clock_start_s); 0 = off (timer-driven frames from /ground_truth).
  frame_delay_s:
    type: double
    read_only: true
    default: 0.1
    min: 0.0
    max: 5.0
    description: >-
      Lockstep: simulate an exposure this long (clock s) after its time, once the commands of its
      planning cycle are in.
  plan_cycle_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    max: 10.0
    description: >-
      Lockstep with a planner: its cycle period, s; nothing stamped after a cycle is computed before
      that cycle's /plan is in, so every command of the cycle acts at its stamp
      (ptz_sim.driver.axes.PlanGate). 0 = do not wait for /plan.
  plan_wait_s:
    type: double
    read_only: true
    default: 10.0
    min: 0.1
    max: 600.0
    description: >-
      Lockstep: longest wait for a cycle's /plan, wall s (then counted plan_wait_timeout).
  min_speed_fraction:
    type: double
    read_only: true
    default: 0.05
    min: 0.0
    max: 1.0
    description: >-
      A command's slew speed (> 0; 0 = the axis's max) below this fraction of its axis's max speed is
      refused (bad input: a 1e-6 rad/s slew would keep the head transitioning for weeks); non-finite
      or negative speeds are refused too.
  max_step_lead_s:
    type: double
    read_only: true
    default: 60.0
    min: 1.0
    max: 86400.0
    description: >-
      A command whose plan step's transition_start or dwell_end lies further ahead of the clock is
      refused, s (keep it above the planner's horizon, horizon_steps x cycle_period_s).
  image_scale:
    type: double
    default: 0.5
    min: 0.05
    max: 1.0
    description: Rendered view size / image size.
