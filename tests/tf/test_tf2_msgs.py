"""The vendored tf2_msgs is upstream Jazzy's: the built types' hashes (RIHS01) equal rosbags' Jazzy store's.

rosbags ships the upstream Jazzy definitions and computes RIHS01 from them: that is the reference, so
a field, type or name differing from upstream changes our hash and fails here. Checked on the
generated type description the build installs (share/tf2_msgs/msg/<Type>.json) and on what a live
publisher of our TFMessage announces in the ROS graph (what tf2 tools, RViz and Foxglove see).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_typestore
from tf2_msgs.msg import TFMessage

UPSTREAM = get_typestore(Stores.ROS2_JAZZY)


@pytest.mark.parametrize("name", ["TFMessage", "TF2Error"])
def test_the_built_type_hash_is_upstreams(name: str):
    desc = json.loads((Path(get_package_share_directory("tf2_msgs")) / "msg" / f"{name}.json").read_text())
    ours = {h["type_name"]: h["hash_string"] for h in desc["type_hashes"]}
    msgtype = f"tf2_msgs/msg/{name}"
    assert ours[msgtype] == UPSTREAM.hash_rihs01(msgtype)
    assert ours[msgtype].startswith("RIHS01_")


def test_the_python_type_has_upstreams_fields():
    assert list(TFMessage.get_fields_and_field_types()) == [
        name for name, _ in UPSTREAM.fielddefs["tf2_msgs/msg/TFMessage"][1]] == ["transforms"]


@pytest.mark.ros
def test_a_publisher_announces_upstreams_type_hash(ros):
    node = ros.make_node("tf_hash_probe")
    node.create_publisher(TFMessage, "/tf", 10)
    infos = ros.wait_until(lambda: node.get_publishers_info_by_topic("/tf"), 10.0, "the /tf publisher")
    assert infos[0].topic_type == "tf2_msgs/msg/TFMessage"
    assert str(infos[0].topic_type_hash) == UPSTREAM.hash_rihs01("tf2_msgs/msg/TFMessage")
