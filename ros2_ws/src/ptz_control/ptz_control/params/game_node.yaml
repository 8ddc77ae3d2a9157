# Parameters of ptz_control game_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/game_node.yaml (a test checks that they pass these specs).
game_node:
  camera_id:
    type: string
    read_only: true
    default: "cam1"
    description: This node's camera
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: Scenario (name or YAML path) giving all cameras' models
  max_rounds:
    type: int
    read_only: true
    default: 10
    min: 1
    max: 100
    description: Round bound per cycle
  round_timeout_s:
    type: double
    read_only: true
    default: 0.5
    min: 0.01
    max: 10.0
    description: Wait this long for a camera's proposal before using its last one
  cycle_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.05
    max: 10.0
    description: Prediction horizon of a cycle, s
  pixel_noise_px:
    type: double
    read_only: true
    default: 1.0
    min: 0.01
    max: 100.0
    description: Measurement noise sigma, px
  p_bar:
    type: double
    read_only: true
    default: 100.0
    min: 0.0
    max: 1000000000.0
    description: Tracking threshold on U_T (Eq. 14), 1/m^2
  seed:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 2147483647
    description: >-
      Seed of the samples of the predicted positions (Eq. 16), as the potential_game policy's run
      seed
  tracks_topic:
    type: string
    read_only: true
    default: "tracks"
    description: TrackArray input, relative to the node's namespace (the network's)
  proposals_topic:
    type: string
    read_only: true
    default: "game/proposals"
    description: Shared proposals topic, relative to the node's namespace (the network's)
