# Parameters of ptz_view view_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator passes
# are in config/view.yaml (a test checks that they pass these specs).
view:
  scenario:
    type: string
    default: "exercise"
    read_only: true
    description: >-
      The network shown: built-in scenario name, 'generated:...' or a scenario / live network YAML path
      (site extent, occluders, camera models, GPS units, datum; the file the tracker and planner read).
  seed:
    type: int
    default: 0
    min: 0
    max: 2147483647
    read_only: true
    description: Seed of a generated scenario (its layout).
  camera_ids:
    type: string_array
    default: [""]
    read_only: true
    description: Cameras to show (empty = all of the scenario's).
  gps_units:
    type: string_array
    default: [""]
    read_only: true
    description: GPS units whose fixes to show (empty = all of the scenario's).
  host:
    type: string
    default: "127.0.0.1"
    read_only: true
    description: >-
      Address the Foxglove WebSocket server binds to: 127.0.0.1 (this machine only) unless told
      otherwise; 0.0.0.0 serves every interface.
  port:
    type: int
    default: 8765
    min: 0
    max: 65535
    read_only: true
    description: TCP port of the Foxglove WebSocket server (0 = any free port, reported in the log and /diagnostics).
  scene_rate_hz:
    type: double
    default: 5.0
    min: 0.5
    max: 60.0
    read_only: true
    description: >-
      How often the view converts and sends what changed (scene layers, images, annotations,
      calibrations, TF), Hz of wall time; the view's work follows this rate, not the graph's.
  niceness:
    type: int
    default: 10
    min: 0
    max: 19
    read_only: true
    description: >-
      CPU niceness of every thread of the view's process (Linux; 0 = unchanged): the view takes the CPU
      the control loop leaves, so on a loaded machine the picture lags, not the tracker or the planner.
  static_period_s:
    type: double
    default: 1.0
    min: 0.1
    max: 60.0
    read_only: true
    description: The site and the static TF are sent again this often (a client that connects later gets them), s.
  stats_period_s:
    type: double
    default: 1.0
    min: 0.1
    max: 60.0
    read_only: true
    description: Period of the per-camera frame rates message, s (node clock).
  frame_window_s:
    type: double
    default: 2.0
    min: 0.1
    max: 60.0
    read_only: true
    description: Window over which the per-camera frame rates are counted, s.
  marker_sigma:
    type: double
    default: 2.0
    min: 0.5
    max: 5.0
    read_only: true
    description: Track covariance ellipsoid size in standard deviations.
  message_backlog:
    type: int
    default: 256
    min: 1
    max: 100000
    read_only: true
    description: >-
      Messages the server queues per client; when a slow client's queue is full its oldest message is
      dropped (the graph never waits for a client).
