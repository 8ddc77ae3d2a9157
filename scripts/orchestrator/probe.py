"""The orchestrator's own rclpy node: which nodes are in the ROS graph, the network's sim clock (its
duration account, orchestrator.liveness.SimClockAccount) and every node's heartbeat and loss counts from
the network's /diagnostics (orchestrator.liveness.Heartbeats)."""

from __future__ import annotations

import contextlib
import functools
import threading
import time
from collections.abc import Callable
from typing import Any

from orchestrator.liveness import ClockJump, Heartbeats, SimClockAccount


class GraphProbe:
    """Spun in a thread of its own; its callbacks only record what they see (under a lock)."""

    def __init__(self, use_sim_time: bool, clock_topic: str = "/clock",
                 diagnostics_topic: str = "/diagnostics", rate: float = 1.0, watchdog_s: float = 0.0,
                 on_jump: Callable[[ClockJump], None] | None = None) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock

        self._rclpy = rclpy
        # The orchestrator handles Ctrl-C itself (it must stop the nodes first), so rclpy must not.
        rclpy.init(args=None, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = Node("ptz_orchestrator")
        self._lock = threading.Lock()
        self.sim_time_s: float | None = None
        self.clock = SimClockAccount(rate)
        self.heartbeats = Heartbeats(watchdog_s)
        self.values: dict[str, dict[str, str]] = {}  # the last diagnostics values of each node
        self.camera_heard: dict[str, float] = {}  # watch_cameras: camera id -> monotonic s last heard
        self.camera_fault: dict[str, str] = {}  # watch_cameras: camera id -> fault reason ("" when none)
        self._on_jump = on_jump
        if use_sim_time:
            self.node.create_subscription(Clock, clock_topic, self._on_clock, qos_profile_sensor_data)
        # best effort: a slow orchestrator never holds a node's reliable publisher back
        self.node.create_subscription(DiagnosticArray, diagnostics_topic, self._on_diagnostics,
                                      QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        with contextlib.suppress(ExternalShutdownException):
            self._executor.spin()

    def _on_clock(self, msg: Any) -> None:
        t_s = msg.clock.sec + msg.clock.nanosec * 1e-9
        with self._lock:
            self.sim_time_s = t_s
            jump = self.clock.update(t_s, time.monotonic())
        if jump is not None and self._on_jump is not None:
            self._on_jump(jump)

    def _on_diagnostics(self, msg: Any) -> None:
        now = time.monotonic()
        with self._lock:
            for status in msg.status:
                values = {kv.key: kv.value for kv in status.values}
                self.values[status.name] = values
                self.heartbeats.beat(status.name, now, values.get("heartbeat", ""))

    def elapsed_s(self) -> float | None:
        """Sim time run since the first /clock, jumps not counted (None before the first /clock)."""
        with self._lock:
            return self.clock.elapsed_s if self.clock.started else None

    def clock_source_restarted(self) -> None:
        with self._lock:
            self.clock.source_restarted()

    def watch_cameras(self, topics: dict[str, str]) -> None:
        """Note when each camera's ptz/state (camera id -> topic) is heard (raw: nothing deserialised;
        best effort: matches any driver)."""
        from rclpy.qos import qos_profile_sensor_data

        from ptz_msgs.msg import PtzState

        for cam, topic in topics.items():
            self.node.create_subscription(PtzState, topic, functools.partial(self._on_state, cam),
                                          qos_profile_sensor_data)

    def _on_state(self, camera: str, msg: Any) -> None:
        with self._lock:
            self.camera_heard[camera] = time.monotonic()
            # a driver in fault mode is heard, but its device is not: say why (the driver's reason)
            self.camera_fault[camera] = (msg.fault_reason or "fault") if msg.mode == msg.MODE_FAULT else ""

    def camera_faults(self) -> dict[str, str]:
        """camera id -> the fault reason of its latest ptz/state ("" when not in fault)."""
        with self._lock:
            return dict(self.camera_fault)

    def cameras_heard(self) -> dict[str, float]:
        """camera id -> monotonic s of its latest ptz/state."""
        with self._lock:
            return dict(self.camera_heard)

    def silent(self, fqns: list[str]) -> list[tuple[str, float]]:
        with self._lock:
            return self.heartbeats.silent(time.monotonic(), fqns)

    def forget(self, fqn: str) -> None:
        """A node (re)starts: its heartbeat and values are the new process's from now on."""
        with self._lock:
            self.heartbeats.forget(fqn)
            self.values.pop(fqn, None)

    def node_values(self, fqn: str) -> dict[str, str]:
        with self._lock:
            return dict(self.values.get(fqn, {}))

    def node_up(self, fqn: str) -> bool:
        return fqn in self.node_fqns()

    def node_fqns(self) -> set[str]:
        """The fully qualified names of the nodes on the ROS graph now (this host's and others')."""
        return {(ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name
                for name, ns in self.node.get_node_names_and_namespaces()}

    def close(self) -> None:
        self._rclpy.try_shutdown()  # ends the spin thread with ExternalShutdownException
        self._thread.join(timeout=5.0)
        self._executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
