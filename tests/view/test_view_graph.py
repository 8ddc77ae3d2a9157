"""The view on the running graph: `ptz sim --view` serves every channel to a Foxglove-protocol client
(frustums for every camera, one ellipsoid per published track, agencies matching /plan), the MCAP
export of the same run's bag holds the same channels with the bag's counts, and the server binds to
localhost unless told otherwise."""

from __future__ import annotations

import base64
import json
import socket
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from foxglove_client import FoxgloveClient, connect, free_port, protobuf_decoder, start_sim, stop
from ptz_bag import open_bag
from ptz_testing import RosHarness, wait_until
from ptz_view.export import export_bag

DURATION_S = 20.0


def _key(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _pb_key(ts: Any) -> int:  # a decoded google.protobuf.Timestamp
    return int(ts.seconds) * 1_000_000_000 + int(ts.nanos)


@dataclass
class SimRun:
    client: FoxgloveClient
    tracks: list[Any]  # /tracks as the graph published them (a ROS probe)
    plans: list[Any]
    bag: Path
    cameras: list[str]
    log: str


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    """One `ptz sim --view --record` of `exercise` (cam1 renders its preview), watched by a client."""
    from rclpy.qos import DurabilityPolicy, QoSProfile

    from ptz_msgs.msg import NetworkPlan, TrackArray

    tmp = tmp_path_factory.mktemp("view_sim")
    ros = RosHarness(tmp)
    port = free_port()
    bag = tmp / "bag"
    proc, log = start_sim(
        ros,
        tmp,
        "--view",
        "--view-port",
        str(port),
        "--duration",
        str(DURATION_S),
        "--record",
        str(bag),
        "--set",
        "cam1.driver.publish_image=true",
    )
    try:
        probe = ros.make_node("view_probe")
        latched = QoSProfile(depth=50, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        tracks = ros.collect(probe, TrackArray, "/tracks", latched)
        plans = ros.collect(probe, NetworkPlan, "/plan", latched)
        client = connect(port, proc, log)
        proc.wait(timeout=300)
        time.sleep(0.5)
        client.close()
        yield SimRun(
            client,
            list(tracks.messages),
            list(plans.messages),
            bag,
            [f"cam{i}" for i in range(1, 7)],
            log.read_text(),
        )
    finally:
        stop(proc)
        ros.shutdown()


@pytest.mark.ros
@pytest.mark.slow
def test_every_channel_decodes_with_its_schema_and_shows_the_network(sim_run: SimRun):
    c = sim_run
    assert "/view exited" not in c.log, c.log[-3000:]
    assert c.client.errors == []
    topics = c.client.topics()
    expected = {
        "/scene/site",
        "/scene/tracks",
        "/scene/cameras",
        "/scene/agencies",
        "/scene/gps",
        "/scene/ground_truth",
        "/tf",
        "/stats/planner",
        "/stats/tracker",
        "/stats/frame_rates",
        "/plan/timeline",
        "/cam1/image",
        "/cam1/preview/calibration",
    }
    expected |= {f"/{cam}/{w}" for cam in c.cameras for w in ("calibration", "annotations")}
    assert expected <= topics, sorted(expected - topics)
    silent = sorted(t for t in topics if not c.client.received(t))
    assert silent == [], f"advertised, never delivered: {silent}"
    # frustums for every camera
    fovs = set()
    for m in c.client.received("/scene/cameras"):
        fovs |= {e.id for e in m.message.entities if e.lines and len(e.lines[0].points) == 16}
    assert fovs == {f"fov/{cam}" for cam in c.cameras}
    # one ellipsoid per published track: each update's entities are the tracks of the TrackArray of its stamp
    by_stamp = {_key(t.header.stamp): t for t in c.tracks}
    compared = 0
    for m in c.client.received("/scene/tracks"):
        ents = m.message.entities
        if not ents:
            continue
        ros_tracks = by_stamp.get(_pb_key(ents[0].timestamp))
        if ros_tracks is None:
            continue
        assert sorted(e.id for e in ents) == sorted(t.id for t in ros_tracks.tracks)
        assert all(len(e.spheres) == 1 for e in ents)
        compared += 1
    assert compared >= 5, f"only {compared} track updates matched a /tracks stamp"
    # agencies matching /plan (ids and member counts)
    plans = {_key(p.header.stamp): p for p in c.plans}
    matched = 0
    for m in c.client.received("/scene/agencies"):
        if not m.message.entities:
            continue
        plan = plans.get(_pb_key(m.message.entities[0].timestamp))
        if plan is None:
            continue
        got = {e.id: {kv.key: kv.value for kv in e.metadata}["members"] for e in m.message.entities}
        assert got == {f"agency/{a.id}": str(len(a.member_track_ids)) for a in plan.agencies}
        matched += 1
    assert matched >= 3
    # the rendered preview and its calibration, the plots
    img = c.client.received("/cam1/image")[-1].message
    assert img.width > 0 and len(img.data) == img.step * img.height and img.encoding == "bgr8"
    cal = c.client.received("/cam1/preview/calibration")[-1].message
    assert (cal.width, cal.height) == (img.width, img.height) and cal.frame_id == "cam1_optical"
    planner = c.client.received("/stats/planner")[-1].message
    assert planner["plans_evaluated"] >= 0 and planner["compute_time_s"] > 0
    fps = c.client.received("/stats/frame_rates")[-1].message["fps"]
    assert set(fps) == set(c.cameras) and max(fps.values()) > 0


def _mcap_counts(path: Path) -> tuple[Counter, dict[str, str]]:
    """Messages per topic of an MCAP, each decoded with its channel's schema; topic -> schema name."""
    counts: Counter = Counter()
    schemas: dict[str, str] = {}
    decoders: dict[int, Any] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.id not in decoders:
                assert schema is not None
                schemas[channel.topic] = schema.name
                decoders[channel.id] = (
                    protobuf_decoder(schema.name, base64.b64encode(schema.data).decode())
                    if channel.message_encoding == "protobuf"
                    else json.loads
                )
            decoders[channel.id](message.data)
            counts[channel.topic] += 1
    return counts, schemas


@pytest.mark.ros
@pytest.mark.slow
def test_the_exported_mcap_of_the_runs_bag_has_the_same_channels_and_the_bags_counts(
    sim_run: SimRun, tmp_path
):
    out = tmp_path / "view.mcap"
    summary = export_bag(sim_run.bag, out)
    assert summary.problems == [] and summary.rejected == {}
    counts, schemas = _mcap_counts(out)
    assert set(counts) == sim_run.client.topics()
    with open_bag(sim_run.bag) as bag:
        n = Counter(bag.topics[int(i)].name for i in bag.topic_index)
    assert counts["/scene/tracks"] == n["/tracks"] > 0
    assert counts["/stats/planner"] == counts["/scene/agencies"] == counts["/plan/timeline"] == n["/plan"] > 0
    assert counts["/scene/ground_truth"] == n["/ground_truth"]
    assert counts["/scene/cameras"] == sum(n[f"/{c}/ptz/state"] for c in sim_run.cameras)
    assert counts["/scene/gps"] == sum(v for k, v in n.items() if k.startswith("/gps/"))
    for cam in sim_run.cameras:
        assert counts[f"/{cam}/annotations"] == n[f"/{cam}/detections"] > 0
        assert counts[f"/{cam}/calibration"] == n[f"/{cam}/camera_info"]
    assert counts["/cam1/image"] == n["/cam1/preview/image"] > 0
    assert counts["/tf"] >= n["/tf"] > 0
    assert schemas["/scene/tracks"] == "foxglove.SceneUpdate" and schemas["/tf"] == "foxglove.FrameTransforms"
    assert (
        schemas["/cam1/annotations"] == "foxglove.ImageAnnotations"
        and schemas["/cam1/image"] == "foxglove.RawImage"
    )
    assert schemas["/cam1/calibration"] == "foxglove.CameraCalibration"


def _listen_address(port: int) -> str | None:
    """The local address of the TCP socket listening on `port` (/proc/net/tcp), None when none does."""
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        fields = line.split()
        addr, p = fields[1].split(":")
        if int(p, 16) == port and fields[3] == "0A":  # LISTEN
            return socket.inet_ntoa(bytes.fromhex(addr)[::-1])
    return None


@pytest.mark.ros
def test_the_server_listens_on_localhost_unless_told_otherwise(ros):
    default_port, any_port = free_port(), free_port()
    ros.launch("ptz_view", "view_node", params={"scenario": "hallway", "port": default_port}, name="view")
    ros.launch(
        "ptz_view",
        "view_node",
        params={"scenario": "hallway", "port": any_port, "host": "0.0.0.0"},
        name="view_any",
    )
    assert (
        wait_until(lambda: _listen_address(default_port), 60.0, "the default view to listen") == "127.0.0.1"
    )
    assert wait_until(lambda: _listen_address(any_port), 60.0, "the 0.0.0.0 view to listen") == "0.0.0.0"
