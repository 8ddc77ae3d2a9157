# Parameters of ptz_bag record_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/record.yaml (a test checks that they pass these specs).
record:
  output:
    type: string
    read_only: true
    default: ""
    description: Bag folder to create (if it exists, see resume); empty = ./record_<UTC time>.
  topics:
    type: string_array
    read_only: true
    default: [""]
    description: Topics to record (exact names).
  topics_regex:
    type: string
    format: regex
    read_only: true
    default: ""
    description: Also record topics matching this regex (Python re).
  all_topics:
    type: bool
    read_only: true
    default: false
    description: Record every topic (except hidden ones unless include_hidden).
  exclude_regex:
    type: string
    format: regex
    read_only: true
    default: ""
    description: Never record topics matching this regex (names given in `topics` are always recorded).
  include_hidden:
    type: bool
    read_only: true
    default: false
    description: With all_topics, also /rosout, /parameter_events and hidden topics.
  discovery_period_s:
    type: double
    read_only: true
    default: 0.5
    min: 0.05
    max: 60.0
    description: Period of topic discovery [s].
  max_bag_size_bytes:
    type: int
    read_only: true
    default: 0
    min: 0
    description: Split when a file exceeds this size [bytes] (0 = never).
  max_bag_duration_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    description: Split when a file spans this much time [s] (0 = never).
  scenario:
    type: string
    read_only: true
    default: ""
    description: Scenario name or YAML text stored as custom_data 'scenario'.
  custom_data:
    type: string_array
    read_only: true
    default: [""]
    description: More 'key=value' pairs for custom_data.
  queue_depth:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 100000
    description: Subscription queue depth (keep_last N); 0 = keep_all (flow control).
  resume:
    type: string
    read_only: true
    default: own
    choices: [never, own, any]
    description: When output exists - never = refuse; own = continue it in a new split if this recorder's parent process (the ./scripts/ptz run restarting it) recorded it; any = continue any bag of this recorder. Unfinished splits are given their summary first; a bag another live recorder writes is never touched.
  flush_period_s:
    type: double
    read_only: true
    default: 0.2
    min: 0.0
    max: 10.0
    description: The chunk being filled is written to the file at least this often (wall s), so a SIGKILL loses at most this much (0 = after every message).
  fsync_period_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.0
    max: 3600.0
    description: The file is fsync'd at most this long after a write (wall s), so a power loss loses at most about this much (0 = only when a split closes).
