"""ROS-free rosbag2 bags: streaming reader, split writer, typestore, QoS and playback timing.

The record and replay nodes (record_node, replay_node) are thin ROS adapters over this library.
"""

from .errors import BagError, QosError, UnknownStorageError
from .player import PlaybackOptions, Player, parse_remaps, plan_indices, select_topics, window_ns
from .plugins import STORAGE_PLUGINS, storage_plugin
from .qos import QosSpec, parse_offered_qos, playback_qos
from .reader import Bag, open_bag
from .recording import SplitBagWriter, TopicFilter, to_rosbags_qos
from .storage import FileIndex, StoragePlugin, StorageTopic
from .topics import TopicInfo
from .typestore import TypeCatalog, ptz_typestore

__all__ = ["STORAGE_PLUGINS", "Bag", "BagError", "FileIndex", "PlaybackOptions", "Player", "QosError",
           "QosSpec", "SplitBagWriter", "StoragePlugin", "StorageTopic", "TopicFilter", "TopicInfo",
           "TypeCatalog", "UnknownStorageError", "open_bag", "parse_offered_qos", "parse_remaps",
           "plan_indices", "playback_qos", "ptz_typestore", "select_topics", "storage_plugin",
           "to_rosbags_qos", "window_ns"]
