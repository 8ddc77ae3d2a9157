# One game_node per camera (distributed potential game, Ding et al.); override camera_id per node:
#   ros2 run ptz_control game_node --ros-args --params-file config/game_node.yaml -p camera_id:=cam2
/**/game_node:
  ros__parameters:
    camera_id: cam1
    scenario: exercise          # gives every camera's model (the game needs all of them)
    max_rounds: 10              # round bound per cycle
    round_timeout_s: 0.5        # a silent camera keeps its last proposal after this
    cycle_s: 1.0                # prediction horizon of one cycle, s
    pixel_noise_px: 1.0
    p_bar: 100.0                # tracking threshold of Eq. 14 on U_T, 1/m^2
    tracks_topic: tracks
    proposals_topic: game/proposals
