# Parameters of ptz_view view_node (schema: ptz_view/params/view.yaml; docs/view.md).
/**/view:
  ros__parameters:
    scenario: exercise            # the network shown: scenario name or live network YAML
    seed: 0
    camera_ids: [""]              # empty: all of the scenario's cameras
    gps_units: [""]               # empty: all of the scenario's GPS units
    host: 127.0.0.1               # this machine only; 0.0.0.0 to serve other machines
    port: 8765
    scene_rate_hz: 5.0
    static_period_s: 1.0
    stats_period_s: 1.0
    frame_window_s: 2.0
    marker_sigma: 2.0
    message_backlog: 256
