"""ROS-free rosbag2 reading, ordering and playback timing (used by replay_node and record_node)."""

from .bag import Bag, BagError, TopicInfo, open_bag
from .player import PlaybackOptions, Player, parse_remaps, plan_indices, select_topics, window_ns
from .qos import QosError, QosSpec, parse_offered_qos, playback_qos

__all__ = ["Bag", "BagError", "PlaybackOptions", "Player", "QosError", "QosSpec", "TopicInfo",
           "open_bag", "parse_offered_qos", "parse_remaps", "plan_indices", "playback_qos",
           "select_topics", "window_ns"]
