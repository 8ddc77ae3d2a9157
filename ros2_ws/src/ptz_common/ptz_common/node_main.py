"""The one `main()` pattern every ptz-network node uses (Jazzy: rclpy.init() returns None, no `with`)."""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

STOP_POLL_S = 0.1  # with stop_on_signal: longest wait before a stop request is seen while idle
FORCE_AFTER_S = 1.0  # a repeated signal this long after the first forces the stop (sooner: ignored)
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
# Set by the orchestrator (scripts/orchestrator/supervision.py) in each node's environment: its pid.
SUPERVISOR_PID_ENV = "PTZ_SUPERVISOR_PID"
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_supervisor() -> bool:
    """A node the orchestrator started gets SIGTERM when the orchestrator's process dies, even by
    SIGKILL (Linux PR_SET_PDEATHSIG), so no orphan keeps publishing into a graph nobody supervises.

    Each node runs in a session of its own (the orchestrator signals nodes one by one), so a killed
    orchestrator's process group does not reach them. Returns whether the request is in place; a
    supervisor already gone by now (the race before prctl) stops the node at once.
    """
    expected = os.environ.get(SUPERVISOR_PID_ENV, "")
    if not expected.isdigit() or not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != int(expected):
        os.kill(os.getpid(), signal.SIGTERM)
    return True


class _StopRequestedError(Exception):
    """Raised by the stop timer to end spin() between two callbacks."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _StopRequest:
    """SIGINT/SIGTERM handlers that only note a stop request.

    Python runs them in the main thread between two bytecodes, possibly inside a callback: noting a
    flag there changes nothing the callback is doing, unlike rclpy's default (a KeyboardInterrupt
    raised at that bytecode, and the context shut down from rclpy's signal thread). A signal repeated
    FORCE_AFTER_S or more after the first raises KeyboardInterrupt (the user insists); sooner, it is
    taken as the same request delivered twice (a terminal's Ctrl-C and a supervisor's SIGINT).
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._first_s = 0.0
        self._previous: dict[int, Any] = {}
        for sig in _STOP_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is None:
            self.signum = signum
            self._first_s = time.monotonic()
        elif time.monotonic() - self._first_s >= FORCE_AFTER_S:
            raise KeyboardInterrupt  # asked again: stop now, wherever that is

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def run_node(
    node_factory: Callable[[], Node],
    args: Sequence[str] | None = None,
    *,
    stop_on_signal: bool = False,
) -> int:
    """Init rclpy, build the node, spin it until Ctrl-C or external shutdown, then clean up.

    Returns a process exit code (0 on a clean stop), so `main()` can `return run_node(...)`.

    stop_on_signal (opt-in; the default keeps rclpy's handlers): SIGINT and SIGTERM only request a
    stop, which is taken between two callbacks (within STOP_POLL_S when idle); the context is still
    up while `destroy_node()` runs. A signal repeated FORCE_AFTER_S after the first raises
    KeyboardInterrupt wherever the process is (forced stop). Started by the orchestrator, the node
    stops (SIGTERM) when the orchestrator's process dies (die_with_supervisor).
    """
    stop = _StopRequest() if stop_on_signal else None  # before init: no window for a KeyboardInterrupt
    die_with_supervisor()
    try:
        rclpy.init(
            args=list(args) if args is not None else None,
            signal_handler_options=SignalHandlerOptions.NO if stop_on_signal else None,
        )
        return _spin(node_factory, stop)
    finally:
        if stop is not None:
            stop.restore()


def _spin(node_factory: Callable[[], Node], stop: _StopRequest | None) -> int:
    node: Node | None = None
    code = 0
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if stop is not None:
            # a steady timer wakes the wait (a Python signal handler cannot) and ends spin() at a
            # callback boundary once a stop was requested
            def _check_stop() -> None:
                if stop.signum is not None:
                    raise _StopRequestedError(stop.signum)

            node.create_timer(STOP_POLL_S, _check_stop, clock=Clock(clock_type=ClockType.STEADY_TIME))
        executor.spin()
    except _StopRequestedError as stopped:
        if node is not None:
            node.get_logger().info(f"stopping on {signal.Signals(stopped.signum).name}")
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
