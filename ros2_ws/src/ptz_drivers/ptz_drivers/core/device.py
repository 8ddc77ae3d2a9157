"""ROS-free core of a real PTZ camera's driver: the plan-step state machine over a device that reports
its position, fault mode and reconnect back-off.  Any protocol back-end (ONVIF: ptz_drivers.onvif_device)
implements ``PtzDevice``; ptz_drivers.core.loop drives it; ptz_drivers.driver_node adapts it to ROS.

A command is validated by the one command semantics of every driver (ptz_core.driver.commands) and
laid on the plan-step timeline of ptz_core.driver.axes.PtzAxes (the same as the simulated head's):
the move is sent to the device at the step's transition_start (``due_move``), the head is
transitioning until the device reports it has arrived (within ``settle_tolerance`` of the goal, or the
device idle past the planned transition time), then dwelling until dwell_end, then idle.  The current
setting is the device's last reported one (at most one poll period old).  No answer for
``fault_after_s`` puts the head in fault mode with the reason; the next answer recovers it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.driver.axes import MODE_DWELLING, MODE_FAULT, MODE_IDLE, MODE_TRANSITIONING, PtzAxes
from ptz_core.driver.commands import (
    CommandBounds,
    CommandOutcome,
    CommandRequest,
    Rejection,
    interpret_command,
)
from ptz_drivers.calibration import PtzCalibration
from ptz_drivers.core.history import StateHistory


class DeviceError(Exception):
    """A device request that failed; ``kind`` is the diagnostics key (unreachable, timeout, auth,
    protocol)."""

    def __init__(self, kind: str, text: str) -> None:
        super().__init__(f"{kind}: {text}")
        self.kind, self.text = kind, text


@dataclass(frozen=True)
class DeviceInfo:
    """What connecting found: the profile driven and the native ranges (pan, tilt, zoom) (min, max)."""

    profile: str
    ranges: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    description: str = ""


@dataclass(frozen=True)
class DeviceStatus:
    """A status answer: native (pan, tilt, zoom) and whether the device says it moves (None: unknown)."""

    native: tuple[float, float, float]
    moving: bool | None


class PtzDevice(Protocol):
    """A protocol back-end (async; each call raises DeviceError on failure)."""

    async def connect(self) -> DeviceInfo: ...
    async def move(self, native_goal: FloatArray, native_speeds: FloatArray) -> None: ...
    async def stop(self) -> None: ...
    async def status(self) -> DeviceStatus: ...
    async def close(self) -> None: ...


class Backoff:
    """Reconnect delays: min_s, doubled after each failure, at most max_s; reset on success."""

    def __init__(self, min_s: float, max_s: float) -> None:
        self.min_s, self.max_s = float(min_s), max(float(min_s), float(max_s))
        self._next = self.min_s

    def next_s(self) -> float:
        d = self._next
        self._next = min(self._next * 2.0, self.max_s)
        return d

    def reset(self) -> None:
        self._next = self.min_s


@dataclass(frozen=True)
class Move:
    """A move to send: goal (3,) pan_rad, tilt_rad, zoom (clipped) and speeds (3,), 0 = the max."""

    goal_ptz: FloatArray
    speeds: FloatArray
    start_t_s: float


@dataclass(frozen=True)
class HeadState:
    """What ptz/state says at one instant."""

    t_s: float
    current: FloatArray
    goal: FloatArray
    mode: int
    time_to_goal_s: float
    dwell_end_s: float
    fault_reason: str
    velocity: FloatArray


class DeviceHead:
    """The state machine of one real camera (module doc); thread-safe (the device loop and the ROS
    callbacks run in different threads)."""

    def __init__(self, cam: PtzCamera, t_s: float, bounds: CommandBounds | None = None,
                 settle_tolerance: float = 0.01, fault_after_s: float = 2.0) -> None:
        self.cam = cam
        self.bounds = bounds or CommandBounds()
        self.settle_tolerance = float(settle_tolerance)
        self.fault_after_s = float(fault_after_s)
        self.calibration: PtzCalibration | None = None
        self.history = StateHistory()
        self._lock = threading.Lock()
        self._plan: PtzAxes | None = None  # the plan-step timeline, from the first status on
        self._pending: Move | None = None  # waiting for its transition start
        self._active: Move | None = None  # sent, not yet arrived
        self._sent_t_s = 0.0
        self._planned_s = 0.0  # the active move's planned transition time, s
        self._current: FloatArray | None = None
        self._velocity = np.zeros(3)
        self._last_ok_s: float | None = None
        self._created_s = float(t_s)
        self._fault = "not connected yet"
        self._last_failure = ""

    # ------------------------------------------------------------------ commands
    def command(self, req: CommandRequest, camera_id: str, now_s: float) -> CommandOutcome:
        """Validate ``req`` and queue its move for the step's transition start."""
        cmd, rejections = interpret_command(req, camera_id, self.cam, now_s, self.bounds)
        out = CommandOutcome(rejections=rejections)
        if cmd is None:
            return out
        goal, clipped = self.cam.clip_goal(list(cmd.goal_ptz))
        if clipped:
            pan, tilt, zoom = cmd.goal_ptz
            out.rejections.append(Rejection("out_of_limit", f"goal ({pan:.3f}, {tilt:.3f}, {zoom:.3f}) "
                                                            f"clipped to {goal.round(3)}"))
        with self._lock:
            if self._plan is None:
                here = self._current if self._current is not None else goal
                self._plan = PtzAxes(self.cam, here, t_s=now_s)
            res = self._plan.command(goal, now_s, cmd.speeds, cmd.transition_start_s, cmd.dwell_end_s)
            self._pending = Move(res.goal_ptz, np.asarray(cmd.speeds, dtype=float), res.start_t_s)
        out.goal_ptz = goal
        return out

    def due_move(self, now_s: float) -> Move | None:
        """The move to send now (its transition start has come), once; the loop sends it."""
        with self._lock:
            m = self._pending
            if m is None or now_s < m.start_t_s:
                return None
            self._pending, self._active, self._sent_t_s = None, m, now_s
            self._planned_s = self._plan.transition_end_s - m.start_t_s if self._plan is not None else 0.0
            return m

    def move_due(self, now_s: float) -> bool:
        with self._lock:
            return self._pending is not None and now_s >= self._pending.start_t_s

    def resend_move(self) -> Move | None:
        """After a reconnect: the move that had not arrived (sent again)."""
        with self._lock:
            return self._active

    # ------------------------------------------------------------------ device answers
    def on_status(self, now_s: float, ptz: FloatArray, moving: bool | None) -> None:
        p = np.asarray(ptz, dtype=float).reshape(3)
        with self._lock:
            if self._current is not None and self._last_ok_s is not None and now_s > self._last_ok_s:
                self._velocity = (p - self._current) / (now_s - self._last_ok_s)
            self._current, self._last_ok_s, self._fault = p, now_s, ""
            if self._plan is None:
                self._plan = PtzAxes(self.cam, p, t_s=now_s)
            if self._active is not None and self._arrived(now_s, p, moving):
                self._active = None
                self._velocity = np.zeros(3)
            is_moving = self._active is not None
        self.history.add(now_s, p, is_moving)

    def _arrived(self, now_s: float, p: FloatArray, moving: bool | None) -> bool:
        assert self._active is not None and self._plan is not None
        err = np.abs(p - self._active.goal_ptz)
        if self.cam.endless_pan:
            err[0] = abs((p[0] - self._active.goal_ptz[0] + np.pi) % (2 * np.pi) - np.pi)
        if np.all(err <= self.settle_tolerance) and moving is not True:
            return True
        planned_s = self._planned_s
        # a device that says it is idle well past the planned time will not get closer (its limits)
        return moving is False and now_s - self._sent_t_s > 2.0 * planned_s + 1.0

    def on_failure(self, now_s: float, error: DeviceError) -> None:
        with self._lock:
            self._last_failure = str(error)
            if self._last_ok_s is None:  # never connected: say why at once
                self._fault = f"cannot connect to the device ({error})"
            elif now_s - self._last_ok_s >= self.fault_after_s:
                self._fault = f"device not answering for {now_s - self._last_ok_s:.1f} s ({error})"

    def check_silence(self, now_s: float) -> None:
        """Fault mode when nothing has answered for fault_after_s (a request hung, not failed)."""
        with self._lock:
            if self._last_ok_s is not None and now_s - self._last_ok_s >= self.fault_after_s:
                why = f" (last error: {self._last_failure})" if self._last_failure else ""
                self._fault = f"device not answering for {now_s - self._last_ok_s:.1f} s{why}"

    # ------------------------------------------------------------------ state
    @property
    def fault_reason(self) -> str:
        with self._lock:
            return self._fault

    def state(self, now_s: float) -> HeadState:
        self.check_silence(now_s)
        with self._lock:
            current = self._current.copy() if self._current is not None else np.full(3, np.nan)
            plan = self._plan
            goal = plan.goal_ptz if plan is not None else current.copy()
            dwell_end = plan.dwell_end_s if plan is not None else 0.0
            ttg = 0.0
            if self._fault:
                mode = MODE_FAULT
            elif self._active is not None:
                mode = MODE_TRANSITIONING
                v = np.where(self._active.speeds > 0, self._active.speeds, self.cam.axis_speeds)
                ttg = float(np.max(np.abs(self._active.goal_ptz - current) / v))
            elif self._pending is not None:
                assert plan is not None
                mode = plan.mode_at(now_s)  # waiting for the transition start: the previous dwell or idle
                ttg = plan.time_to_goal_s(now_s)
                dwell_end = 0.0
            elif now_s < dwell_end:
                mode = MODE_DWELLING
            else:
                mode = MODE_IDLE
            vel = self._velocity.copy() if mode == MODE_TRANSITIONING else np.zeros(3)
            return HeadState(now_s, current, goal, mode, ttg, dwell_end if mode == MODE_DWELLING else 0.0,
                             self._fault, vel)
