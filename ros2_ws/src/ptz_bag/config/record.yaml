# Parameters of ptz_bag record_node (rosbag2 recorder, Jazzy MCAP, metadata version 9).
# Pass with --ros-args --params-file record.yaml; output is usually given: -p output:=runs/bags/run1
/**/record:
  ros__parameters:
    output: ""                # bag folder to create; empty = ./record_<UTC time>
    topics: [""]              # exact topic names
    topics_regex: ""          # e.g. "^/(cam[0-9]+|tracks|plan|ground_truth)"
    all_topics: false         # every topic (hidden ones only with include_hidden)
    exclude_regex: ""
    include_hidden: false
    discovery_period_s: 0.5   # how often new topics are looked for
    max_bag_size_bytes: 0     # split files above this size (0 = never)
    max_bag_duration_s: 0.0   # split files spanning more than this (0 = never)
    scenario: ""              # stored in metadata custom_data["scenario"]
    custom_data: [""]         # more "key=value" pairs for custom_data
    queue_depth: 0            # subscription queue: keep_last N, 0 = keep_all (no overwrite)
    resume: own               # output exists: continue it in a new split if this run recorded it
    flush_period_s: 0.2       # the chunk being filled reaches the file this often (SIGKILL loses <= this)
    fsync_period_s: 1.0       # fsync this often (power loss loses about this)
