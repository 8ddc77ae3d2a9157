"""The ROS-free real-driver core: plan-step state machine over a device that reports its position, fault
mode, back-off; the state history; the command semantics shared with the simulated driver."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from ptz_core.driver.axes import MODE_DWELLING, MODE_FAULT, MODE_IDLE, MODE_TRANSITIONING
from ptz_core.driver.commands import CommandBounds, CommandRequest
from ptz_core.parameters import load_schema
from ptz_core.scenario import load_scenario
from ptz_drivers.calibration import PtzCalibration
from ptz_drivers.core.device import Backoff, DeviceError, DeviceHead, DeviceInfo, DeviceStatus
from ptz_drivers.core.history import StateHistory
from ptz_drivers.core.loop import DeviceLoop


@pytest.fixture
def cam():
    return load_scenario("hallway").camera("cam1").model


def test_the_simulated_and_real_drivers_share_the_command_bounds():
    sim, real = load_schema("ptz_sim", "camera_driver"), load_schema("ptz_drivers", "device_driver")
    for name in ("min_speed_fraction", "max_step_lead_s"):
        assert (sim[name].default, sim[name].min, sim[name].max) == \
            (real[name].default, real[name].min, real[name].max)
    defaults = real.default("min_speed_fraction"), real.default("max_step_lead_s")
    assert CommandBounds() == CommandBounds(*defaults)


def test_the_simulated_driver_uses_the_one_core():
    import ptz_core.driver.axes as core_axes
    import ptz_core.driver.commands as core_commands
    import ptz_sim.driver.axes as sim_axes
    import ptz_sim.driver.commands as sim_commands

    assert sim_axes.PtzAxes is core_axes.PtzAxes
    assert sim_commands.interpret_command is core_commands.interpret_command


def test_plan_step_waits_moves_dwells(cam):
    head = DeviceHead(cam, 0.0, fault_after_s=2.0)
    head.on_status(0.0, [0.0, 0.0, 1.0], False)
    assert head.state(0.0).mode == MODE_IDLE
    out = head.command(CommandRequest("cam1", (0.5, -0.1, 1.0, 0.0), transition_start_s=1.0,
                                      dwell_end_s=4.0), "cam1", 0.1)
    assert out.goal_ptz is not None and not out.rejections
    assert head.due_move(0.5) is None  # waits for the transition start
    assert head.state(0.5).mode == MODE_IDLE
    assert head.move_due(1.0)
    move = head.due_move(1.0)
    assert move is not None and move.goal_ptz == pytest.approx([0.5, -0.1, 1.0])
    assert head.due_move(1.1) is None  # once
    head.on_status(1.2, [0.2, -0.05, 1.0], True)
    st = head.state(1.2)
    assert st.mode == MODE_TRANSITIONING and st.time_to_goal_s > 0
    head.on_status(2.0, [0.5, -0.1, 1.0], False)
    assert head.state(2.0).mode == MODE_DWELLING
    assert head.state(2.0).dwell_end_s == pytest.approx(4.0)
    head.on_status(4.05, [0.5, -0.1, 1.0], False)
    assert head.state(4.05).mode == MODE_IDLE


def test_bad_commands_are_refused_and_clipped(cam):
    head = DeviceHead(cam, 0.0)
    head.on_status(0.0, [0.0, 0.0, 1.0], False)
    out = head.command(CommandRequest("cam1", (float("nan"), 0.0, 1.0, 0.0)), "cam1", 1.0)
    assert out.goal_ptz is None and out.rejections[0].reason == "non_finite_goal"
    out = head.command(CommandRequest("cam2", (0.0, 0.0, 1.0, 0.0)), "cam1", 1.0)
    assert out.rejections[0].reason == "camera_id_mismatch"
    out = head.command(CommandRequest("cam1", (9.0, 0.0, 1.0, 0.0)), "cam1", 1.0)
    assert out.goal_ptz is not None and [r.reason for r in out.rejections] == ["out_of_limit"]


def test_silence_is_a_fault_and_an_answer_recovers(cam):
    head = DeviceHead(cam, 0.0, fault_after_s=2.0)
    assert head.state(0.0).mode == MODE_FAULT  # nothing heard yet
    head.on_status(1.0, [0.0, 0.0, 1.0], False)
    assert head.state(2.5).mode == MODE_IDLE
    head.on_failure(2.5, DeviceError("timeout", "no answer"))
    assert head.state(2.6).mode == MODE_IDLE  # one failed request is not yet silence
    st = head.state(3.1)
    assert st.mode == MODE_FAULT and "not answering" in st.fault_reason
    head.on_status(5.0, [0.0, 0.0, 1.0], False)
    assert head.state(5.0).mode == MODE_IDLE


def test_backoff_doubles_to_its_max_and_resets():
    b = Backoff(0.5, 3.0)
    assert [b.next_s() for _ in range(5)] == [0.5, 1.0, 2.0, 3.0, 3.0]
    b.reset()
    assert b.next_s() == 0.5


def test_history_interpolates_and_marks_moves():
    h = StateHistory()
    h.add(0.0, [0.0, 0.0, 1.0], False)
    h.add(0.1, [0.0, 0.0, 1.0], False)
    h.add(0.2, [0.1, 0.0, 1.0], True)
    s = h.at(0.05)
    assert s is not None and not s.moving and s.ptz == pytest.approx([0, 0, 1])
    s = h.at(0.15)
    assert s is not None and s.moving and s.ptz[0] == pytest.approx(0.05)
    assert h.at(-1.0) is None and h.at(5.0) is None
    assert not h.add(0.1, [0, 0, 1], False)  # out of order


class ScriptedDevice:
    """A device that fails its first connects, then answers with a fixed position."""

    def __init__(self, fail_connects: int) -> None:
        self.fail_connects = fail_connects
        self.connect_times: list[float] = []
        self.moves: list[np.ndarray] = []

    async def connect(self) -> DeviceInfo:
        self.connect_times.append(asyncio.get_running_loop().time())
        if len(self.connect_times) <= self.fail_connects:
            raise DeviceError("unreachable", "connection refused")
        return DeviceInfo("p", ((-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0)))

    async def move(self, native_goal, native_speeds) -> None:
        self.moves.append(np.asarray(native_goal))

    async def stop(self) -> None:
        pass

    async def status(self) -> DeviceStatus:
        return DeviceStatus((0.0, 0.0, 0.0), False)

    async def close(self) -> None:
        pass


def test_the_loop_reconnects_with_backoff(cam):
    dev = ScriptedDevice(fail_connects=3)
    head = DeviceHead(cam, 0.0)
    t = [0.0]
    loop = DeviceLoop(head, dev, lambda: t[0], 0.01, 1.0, Backoff(0.05, 1.0),
                      lambda info: PtzCalibration.linear(cam))

    async def run() -> None:
        task = asyncio.ensure_future(loop.run())
        while loop.stats.polls < 3:
            await asyncio.sleep(0.01)
        loop.stopping = True
        await task

    asyncio.run(asyncio.wait_for(run(), 30))
    gaps = np.diff(dev.connect_times)
    assert len(dev.connect_times) == 4 and loop.stats.failures == {"unreachable": 3}
    assert np.all(gaps[1:] >= gaps[:-1] * 1.5)  # each wait about twice the last: 0.05, 0.1, 0.2 s
    assert gaps[0] >= 0.05 and head.state(0.0).mode == MODE_IDLE
