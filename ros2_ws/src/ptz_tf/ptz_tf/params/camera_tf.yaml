# Parameters of ptz_tf camera_tf_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator passes
# are in config/camera_tf.yaml (a test checks that they pass these specs).
camera_tf:
  scenario:
    type: string
    default: "exercise"
    read_only: true
    description: >-
      The camera network: built-in scenario name, 'generated:...' or a scenario / live network YAML
      path (camera poses and calibrations; the same file the tracker and planner read).
  seed:
    type: int
    default: 0
    min: 0
    max: 2147483647
    read_only: true
    description: Seed of a generated scenario (its camera layout).
  camera_ids:
    type: string_array
    default: [""]
    read_only: true
    description: >-
      Cameras to publish TF for (empty: all of the scenario's).
  sensor_qos_reliability:
    type: string
    default: "best_effort"
    choices: ["best_effort", "reliable"]
    read_only: true
    description: >-
      Subscription reliability of the cameras' ptz/state: best_effort matches best-effort
      (sensor-data) and reliable publishers alike but may drop under load; reliable loses nothing a
      reliable publisher sends and matches no best-effort one (the orchestrator's sim and replay).
