"""Peer process of the interface round-trip test: publishes every ptz_msgs type and serves its services.

Run by tests/graph/test_interfaces.py in the test's own ROS domain; exits on SIGINT.
"""

from __future__ import annotations

import sys
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from msg_fill import all_ptz_message_classes, filled
from ptz_msgs.srv import Seek, SetRate


def main() -> None:
    rclpy.init()
    node = Node("roundtrip_peer")
    classes = all_ptz_message_classes()
    pubs = [(node.create_publisher(c, f"/roundtrip/{c.__name__}", 10), filled(c, seed=i))
            for i, c in enumerate(classes)]

    def tick() -> None:
        for pub, msg in pubs:
            pub.publish(msg)

    node.create_timer(0.1, tick)
    def seek(req: Seek.Request, res: Seek.Response) -> Seek.Response:
        res.success, res.message = True, f"{req.time.sec}.{req.time.nanosec}"
        return res

    def set_rate(req: SetRate.Request, res: SetRate.Response) -> SetRate.Response:
        res.success, res.message = req.rate > 0, repr(req.rate)
        return res

    node.create_service(Seek, "/roundtrip/seek", seek)
    node.create_service(SetRate, "/roundtrip/set_rate", set_rate)
    print("peer ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
