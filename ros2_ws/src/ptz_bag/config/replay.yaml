# Parameters of ptz_bag replay_node (rosbag2 replay). Pass with --ros-args --params-file replay.yaml.
# bag_path is usually given on the command line: -p bag_path:=/path/to/bag
/**/replay:
  ros__parameters:
    bag_path: ""              # rosbag2 folder (metadata.yaml + .mcap/.db3) or a single .mcap/.db3
    topics: [""]              # exact topic names to play; empty = all
    topics_regex: ""          # also play topics matching this regex
    exclude_topics: [""]      # never play these
    exclude_regex: ""         # never play topics matching this regex
    remap: [""]               # "from:=to" topic remaps
    start_offset_s: 0.0       # start this many seconds after the bag start
    duration_s: 0.0           # play this many bag seconds (0 = to the end)
    until_ns: 0               # stop at this bag time [ns since epoch] (0 = no limit)
    loop: false
    rate: 1.0                 # 1 = recorded timing, 0 = as fast as possible
    start_paused: false       # then use ~/resume or ~/play_next
    publish_clock: false      # true: bag time on /clock, for nodes with use_sim_time:=true
    clock_hz: 100.0
    qos_overrides_path: ""    # YAML {topic: {reliability, durability, history, depth}}
    qos_overrides_yaml: ""    # the same, inline
    progress_period_s: 1.0    # progress log line period (0 = off)
    exit_on_end: true         # exit when playback ends (exit code 1 if the bag had problems)
    delay_s: 0.0              # wait this long before playing (discovery)
    ack_window: 0             # rate 0, no consumer pacing: wait for the acks every N messages (0 = never)
    ack_timeout_s: 5.0
    pace_topic: ""            # rate 0: stay within pace_lag_s of this consumer output (`ptz replay`: tracks)
    pace_lag_s: 0.5
    pace_timeout_s: 5.0
    # at the end: 'NODE KEY TOPIC_REGEX' consumer counts to check (`ptz replay` checks the re-run tracker's)
    check_counts: [""]
    check_timeout_s: 10.0
