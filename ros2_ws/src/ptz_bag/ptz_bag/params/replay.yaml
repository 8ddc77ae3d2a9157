# Parameters of ptz_bag replay_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/replay.yaml (a test checks that they pass these specs).
replay:
  bag_path:
    type: string
    read_only: true
    default: ""
    description: rosbag2 folder, or a single .mcap/.db3 file, to play.
  topics:
    type: string_array
    read_only: true
    default: [""]
    description: Topics to play (exact names); empty = all.
  topics_regex:
    type: string
    format: regex
    read_only: true
    default: ""
    description: Also play topics matching this regex (Python re).
  exclude_topics:
    type: string_array
    read_only: true
    default: [""]
    description: Topics never played.
  exclude_regex:
    type: string
    format: regex
    read_only: true
    default: ""
    description: Do not play topics matching this regex.
  start_offset_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    description: Start this many seconds after the bag start.
  duration_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    description: Play this many bag seconds (0 = to the end).
  until_ns:
    type: int
    read_only: true
    default: 0
    min: 0
    description: Stop at this bag time, ns since the epoch (0 = no limit).
  loop:
    type: bool
    read_only: true
    default: false
    description: Start over at the end.
  rate:
    type: double
    read_only: true
    default: 1.0
    min: 0.0
    max: 1000.0
    description: >-
      Playback rate factor at start (1 = recorded timing, 0 = as fast as possible); at run time
      ~/set_rate changes it.
  start_paused:
    type: bool
    read_only: true
    default: false
    description: Start paused (use ~/resume or ~/play_next).
  remap:
    type: string_array
    read_only: true
    default: [""]
    description: Topic remaps 'from:=to' applied to published topics.
  namespace:
    type: string
    default: ""
    read_only: true
    description: >-
      Publish the topics recorded under bag_namespace under this namespace instead (e.g. /b); empty =
      the recorded names. remap entries take precedence.
  bag_namespace:
    type: string
    default: ""
    read_only: true
    description: >-
      The namespace the bag was recorded in, that namespace replaces; empty = the bag's custom_data
      'namespace' (./scripts/ptz record stores it), else the root.
  publish_clock:
    type: bool
    read_only: true
    default: false
    description: Publish the bag time on /clock.
  clock_hz:
    type: double
    read_only: true
    default: 100.0
    min: 1.0
    max: 10000.0
    description: Rate of /clock messages while playing [Hz].
  qos_overrides_path:
    type: string
    read_only: true
    default: ""
    description: >-
      YAML file {topic: {reliability, durability, history, depth}} overriding the recorded QoS (like
      ros2 bag play's).
  qos_overrides_yaml:
    type: string
    read_only: true
    default: ""
    description: The same overrides inline, as a YAML string.
  progress_period_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.0
    max: 3600.0
    description: Period of the progress log line [s] (0 = off).
  exit_on_end:
    type: bool
    read_only: true
    default: true
    description: Shut the process down when playback ends.
  delay_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    max: 600.0
    description: Wall seconds to wait before playing (discovery).
  ack_window:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 100000
    description: At rate 0 without a consumer pacing it (pace_topic), wait for every subscriber's acknowledgement of a reliable topic after this many of its messages (0 = never); slow between loaded processes (an acknowledgement can take a second).
  ack_timeout_s:
    type: double
    read_only: true
    default: 5.0
    min: 0.0
    max: 600.0
    description: Longest wait (wall s) for those acknowledgements, and at the end for each topic's; a timeout is counted.
  pace_topic:
    type: string
    read_only: true
    default: ""
    description: At rate 0, hold messages back while this topic's latest header stamp (a consumer's output, e.g. tracks) is more than pace_lag_s of bag time behind; empty = no pacing. Relative names are in the node's namespace.
  pace_lag_s:
    type: double
    read_only: true
    default: 0.5
    min: 0.0
    max: 60.0
    description: How far (bag s) the replay may run ahead of pace_topic's latest stamp.
  pace_timeout_s:
    type: double
    read_only: true
    default: 5.0
    min: 0.1
    max: 600.0
    description: A consumer silent this long (wall s) is not waited for until it publishes again (counted).
  check_counts:
    type: string_array
    read_only: true
    default: [""]
    description: "'NODE KEY TOPIC_REGEX' entries checked at the end - NODE's /diagnostics value KEY must reach the messages played on the topics REGEX matches (e.g. 'tracker count.gps_fixes /gps/[^/]+/fix$'); a shortfall is an error and exit code 3."
  check_timeout_s:
    type: double
    read_only: true
    default: 10.0
    min: 0.0
    max: 600.0
    description: Longest wait (wall s) at the end for the check_counts values.
