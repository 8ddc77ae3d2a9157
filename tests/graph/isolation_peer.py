"""Peer of the isolation test: a 'test process' that leases its own domain, talks on a topic, reports.

Prints one line `HEARD <comma-separated tokens>` after listening for a while.
argv: token, listen_s, [forced domain id]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from std_msgs.msg import String

from ptz_testing import RosHarness


def main() -> None:
    token, listen_s = sys.argv[1], float(sys.argv[2])
    if len(sys.argv) > 3:  # control experiment: both peers forced into one domain
        os.environ["PTZ_TEST_FORCE_DOMAIN"] = sys.argv[3]
    ros = RosHarness(Path(tempfile.mkdtemp()))
    node = ros.make_node(f"isolation_{token}")
    heard = ros.collect(node, String, "/isolation_probe")
    pub = node.create_publisher(String, "/isolation_probe", 10)
    deadline = time.monotonic() + listen_s
    while time.monotonic() < deadline:
        pub.publish(String(data=token))
        time.sleep(0.05)
    tokens = sorted({m.data for m in heard.messages})
    print(f"DOMAIN {ros.domain_id}", flush=True)
    print("HEARD " + ",".join(tokens), flush=True)
    ros.shutdown()


if __name__ == "__main__":
    main()
