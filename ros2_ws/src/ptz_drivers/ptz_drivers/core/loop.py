"""ROS-free device loop of a real PTZ driver (asyncio): connect, then every poll period send the move that
is due (ptz_drivers.core.device.DeviceHead.due_move) and poll the status; on a failure close, wait the
back-off and reconnect (sending again a move that had not arrived).  It runs in its own thread
(``DeviceThread``) beside the ROS executor; ``clock`` gives the driver's (ROS) time in seconds."""

from __future__ import annotations

import asyncio
import contextlib
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import TypeVar

from ptz_drivers.calibration import PtzCalibration
from ptz_drivers.core.device import Backoff, DeviceError, DeviceHead, DeviceInfo, Move, PtzDevice

T = TypeVar("T")


@dataclass
class LoopStats:
    """What the loop did (diagnostics): connects, failures by kind, moves sent, polls answered."""

    connects: int = 0
    moves_sent: int = 0
    polls: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    info: DeviceInfo | None = None
    last_error: str = ""


class DeviceLoop:
    """One device, one head (module doc)."""

    def __init__(self, head: DeviceHead, device: PtzDevice, clock: Callable[[], float], poll_period_s: float,
                 timeout_s: float, backoff: Backoff,
                 calibrate: Callable[[DeviceInfo], PtzCalibration]) -> None:
        self.head, self.device, self.clock = head, device, clock
        self.poll_period_s, self.timeout_s, self.backoff = poll_period_s, timeout_s, backoff
        self.calibrate = calibrate
        self.stats = LoopStats()
        self.stopping = False
        self.on_event: Callable[[str, str], None] = lambda kind, text: None  # (kind, text) for the node's log

    async def _call(self, coro: Awaitable[T], timeout_s: float | None = None) -> T:
        limit = self.timeout_s if timeout_s is None else timeout_s
        try:
            return await asyncio.wait_for(coro, limit)
        except TimeoutError as exc:
            raise DeviceError("timeout", f"no answer within {limit:g} s") from exc

    def _fail(self, err: DeviceError) -> None:
        self.stats.failures[err.kind] = self.stats.failures.get(err.kind, 0) + 1
        self.stats.last_error = str(err)
        self.head.on_failure(self.clock(), err)
        self.on_event(err.kind, str(err))

    async def _send(self, move: Move, cal: PtzCalibration) -> None:
        await self._call(self.device.move(cal.to_native(move.goal_ptz), cal.native_speeds(move.speeds)))
        self.stats.moves_sent += 1

    async def run(self) -> None:
        while not self.stopping:
            try:
                # connecting is several requests and, the first time, reading the WSDL files
                info = await self._call(self.device.connect(), max(5.0, 5.0 * self.timeout_s))
            except DeviceError as err:
                self._fail(err)
                await self._close()
                await self._sleep(self.backoff.next_s())
                continue
            self.stats.connects += 1
            self.stats.info = info
            cal = self.calibrate(info)
            self.head.calibration = cal
            self.on_event("connected", f"profile {info.profile} {info.description}".strip())
            try:
                again = self.head.resend_move()
                if again is not None:
                    await self._send(again, cal)
                await self._poll(cal)
            except DeviceError as err:
                self._fail(err)
            await self._close()
            if not self.stopping:
                await self._sleep(self.backoff.next_s())

    async def _poll(self, cal: PtzCalibration) -> None:
        next_t = time.monotonic()
        while not self.stopping:
            move = self.head.due_move(self.clock())
            if move is not None:
                await self._send(move, cal)
            st = await self._call(self.device.status())
            self.head.on_status(self.clock(), cal.to_ptz(st.native), st.moving)
            self.stats.polls += 1
            self.backoff.reset()
            next_t += self.poll_period_s
            next_t = max(next_t, time.monotonic())  # late (a loaded machine): no burst of polls
            # a move due before the next poll is sent at its transition start, not at the poll
            await self._sleep(next_t - time.monotonic(), wake=lambda: self.head.move_due(self.clock()))

    async def _sleep(self, dt_s: float, wake: Callable[[], bool] = lambda: False) -> None:
        end = time.monotonic() + max(0.0, dt_s)
        while not self.stopping and time.monotonic() < end and not wake():
            await asyncio.sleep(min(0.01, max(0.0, end - time.monotonic())))

    async def _close(self) -> None:
        with contextlib.suppress(TimeoutError, DeviceError, OSError):
            await asyncio.wait_for(self.device.close(), self.timeout_s)


class DeviceThread:
    """Runs a DeviceLoop in a daemon thread with its own event loop; ``stop`` ends it."""

    def __init__(self, loop: DeviceLoop) -> None:
        self.loop = loop
        self._thread = threading.Thread(target=self._main, name="ptz-device", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _main(self) -> None:
        asyncio.run(self.loop.run())

    def stop(self, timeout_s: float = 3.0) -> None:
        self.loop.stopping = True
        self._thread.join(timeout_s)
