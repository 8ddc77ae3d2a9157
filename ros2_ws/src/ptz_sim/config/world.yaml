# Parameters of ptz_sim world_node (ground truth, GPS, optional sim clock).
# Run: ros2_ws/install/ptz_sim/lib/ptz_sim/world_node --ros-args --params-file ros2_ws/src/ptz_sim/config/world.yaml
/**/world:
  ros__parameters:
    scenario: exercise          # exercise | lab | hallway | generated:cameras=8,targets=30,occluders=4,layout=ring | path.yaml
    seed: 0                     # GPS noise / dropouts
    publish_clock: false        # true: publish /clock; start the other nodes with use_sim_time:=true
    rate: 1.0                   # sim-time factor with publish_clock (0.01 - 100); change at run time with ~/set_rate
    clock_rate_hz: 100.0        # wall-clock /clock ticks
    clock_start_s: 0.0          # ROS time of scenario t = 0 with publish_clock (0 = wall clock at start)
    ground_truth_rate_hz: 30.0
    loop: false                 # restart the scenario at its end
    visibility_threshold: 0.75  # surrogate visibility for TargetState.visible_from (2012 section 6.1.1)
    visible_from_rate_hz: 5.0   # visible_from is recomputed at this rate (ray casting is the costly part)
