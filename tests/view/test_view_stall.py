"""The view never stalls the graph: with a second client, a client that disconnects mid-stream and one
that subscribes to everything and never reads, /tracks keep coming on their grid and the view keeps
serving the client that reads (counts of messages, no timing asserts)."""

from __future__ import annotations

import time

import pytest

from foxglove_client import FoxgloveClient, connect, free_port, stalled_client, start_sim, stop
from ptz_testing import wait_until

RATE_HZ = 10.0  # the tracker's publish_rate_hz (config/tracker.yaml)


@pytest.mark.ros
@pytest.mark.slow
def test_slow_gone_and_extra_clients_do_not_stall_the_graph(ros, tmp_path):
    from ptz_msgs.msg import TrackArray

    port = free_port()
    proc, log = start_sim(
        ros, tmp_path, "--scenario", "hallway", "--view", "--view-port", str(port), "--duration", "600"
    )
    try:
        probe = ros.make_node("stall_probe")
        tracks = ros.collect(probe, TrackArray, "/tracks", 50)
        first = connect(port, proc, log)
        wait_until(lambda: first.received("/scene/tracks"), 120.0, "the view to serve tracks")
        stalled = stalled_client(port)  # subscribed to every channel, never reads again
        gone = FoxgloveClient(f"ws://127.0.0.1:{port}")
        wait_until(lambda: gone.received("/scene/cameras"), 30.0, "the leaving client's first messages")
        gone.ws.socket.close()  # mid-stream, without a close handshake
        second = FoxgloveClient(f"ws://127.0.0.1:{port}")
        n0, served0 = len(tracks.messages), len(first.received("/scene/tracks"))
        t0 = tracks.messages[-1].header.stamp
        # 150 more grid stamps of /tracks (15 s of sim time at rate 1) while the stalled client's queue fills
        wait_until(
            lambda: len(tracks.messages) >= n0 + 150 or proc.poll() is not None, 180.0, "150 more /tracks"
        )
        assert proc.poll() is None, log.read_text()[-3000:]
        got = tracks.messages[n0:]
        span_s = (got[-1].header.stamp.sec - t0.sec) + (got[-1].header.stamp.nanosec - t0.nanosec) * 1e-9
        # every grid stamp of the span arrived: none skipped while the view served its clients
        assert len(got) >= 0.9 * span_s * RATE_HZ, (len(got), span_s)
        served = len(first.received("/scene/tracks")) - served0
        assert served >= 10, f"the reading client got {served} track updates meanwhile"
        assert second.received("/scene/tracks") and second.errors == [] and first.errors == []
        stalled.close()
        first.close()
        second.close()
        time.sleep(1.0)
        assert "/view exited" not in log.read_text()
    finally:
        stop(proc)
