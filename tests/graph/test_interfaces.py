"""Every ptz_msgs type published from one process arrives intact in another."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from builtin_interfaces.msg import Time

from msg_fill import all_ptz_message_classes, filled
from ptz_msgs.srv import Seek, SetRate

PEER = Path(__file__).with_name("roundtrip_peer.py")
EXPECTED_TYPES = {"Agency", "CameraPlan", "Detection", "DetectionArray", "GroundTruthArray",
                  "NetworkPlan", "PlanStep", "PtzCommand", "PtzSetting", "PtzState", "TargetState",
                  "Track", "TrackArray"}


def test_interface_set_is_complete():
    names = {c.__name__ for c in all_ptz_message_classes()}
    assert names >= EXPECTED_TYPES, f"missing: {EXPECTED_TYPES - names}"


def test_filled_messages_differ_by_seed():
    """Guard: the filler really varies content, so equality below is meaningful."""
    from ptz_msgs.msg import Track

    assert filled(Track, 1) != filled(Track, 2)


@pytest.mark.ros
def test_every_message_type_round_trips_between_processes(ros):
    classes = all_ptz_message_classes()
    probe = ros.make_node("roundtrip_probe")
    collectors = {c.__name__: ros.collect(probe, c, f"/roundtrip/{c.__name__}") for c in classes}
    peer = subprocess.Popen([sys.executable, str(PEER)], env=ros.env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        for i, c in enumerate(classes):
            got = collectors[c.__name__].wait_for(1, timeout_s=20.0)
            assert got[0] == filled(c, seed=i), f"{c.__name__} changed in transit"

        for srv_type, name, request, check in (
            (Seek, "/roundtrip/seek", Seek.Request(time=Time(sec=12, nanosec=345)),
             lambda r: r.success and r.message == "12.345"),
            (SetRate, "/roundtrip/set_rate", SetRate.Request(rate=2.5),
             lambda r: r.success and r.message == "2.5"),
        ):
            client = probe.create_client(srv_type, name)
            assert client.wait_for_service(timeout_sec=20.0), f"{name} not available"
            future = client.call_async(request)
            ros.wait_until(future.done, 10.0, f"response of {name}")
            assert check(future.result()), future.result()
    finally:
        peer.terminate()
        peer.wait(10)
