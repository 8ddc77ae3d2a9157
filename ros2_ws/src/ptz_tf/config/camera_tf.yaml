# Parameters of ptz_tf camera_tf_node (schema: ptz_tf/params/camera_tf.yaml; docs/topics.md "TF").
/**/camera_tf:
  ros__parameters:
    scenario: exercise            # the camera network: scenario name or live network YAML
    seed: 0
    camera_ids: [""]              # empty: all of the scenario's cameras
    sensor_qos_reliability: best_effort   # of ptz/state (the orchestrator sets reliable for sim and replay)
