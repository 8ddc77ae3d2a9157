"""The one `main()` pattern every ptz-network node uses (Jazzy: rclpy.init() returns None, no `with`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def run_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Init rclpy, build the node, spin it until Ctrl-C or external shutdown, then clean up.

    Returns a process exit code (0 on a clean stop), so `main()` can `return run_node(...)`.
    """
    rclpy.init(args=list(args) if args is not None else None)
    node: Node | None = None
    code = 0
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - report why the node stopped, exit non-zero
        if not rclpy.ok():
            # Errors raised while the context is shutting down (Ctrl-C mid-callback) are a clean stop.
            return code
        if node is not None:
            node.get_logger().fatal(f"stopped by an unexpected error: {exc!r}")
        else:
            rclpy.logging.get_logger("ptz").fatal(f"node could not start: {exc!r}")
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
