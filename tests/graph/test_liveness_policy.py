"""The orchestrator's ROS-free run bookkeeping (scripts/orchestrator/liveness.py): the restart policy, the
heartbeat watchdog's guards, the sim-time account that never counts a clock jump, the recorder's losses,
the summary and exit code; and the start gate / transport choices of the composition (issue 15)."""

from __future__ import annotations

import argparse

import ptz_network as cli
import pytest

from orchestrator.compose import recorder_spec, records_gps
from orchestrator.graph import TRANSPORT, node_env
from orchestrator.liveness import (
    Action,
    CameraHearing,
    Heartbeats,
    NodeRecord,
    SimClockAccount,
    exit_action,
    lost_from_line,
    lost_from_values,
    restart_delay_s,
    starved,
    summary,
)


def _action(code: int, critical: bool = True, ends_run: bool = False, watchdog: bool = False,
            restarts: int = 0, max_restarts: int = 3) -> Action:
    return exit_action(code, critical=critical, ends_run=ends_run, watchdog=watchdog, restarts=restarts,
                       max_restarts=max_restarts)


def test_restart_policy():
    assert _action(0) is Action.LEAVE  # a clean exit is a requested stop
    assert _action(0, critical=False) is Action.LEAVE
    assert _action(-9) is Action.RESTART
    assert _action(1, restarts=2) is Action.RESTART
    assert _action(1, restarts=3) is Action.FAIL  # a critical node that keeps failing ends the run
    assert _action(1, critical=False, restarts=3) is Action.GIVE_UP  # a recorder never does
    assert _action(0, watchdog=True) is Action.RESTART  # the watchdog stopped it: whatever its code
    assert _action(-9, watchdog=True, restarts=3, critical=False) is Action.GIVE_UP
    assert _action(0, ends_run=True) is Action.FINISH
    assert _action(1, ends_run=True) is Action.FAIL
    assert _action(-9, ends_run=True, watchdog=True) is Action.FAIL  # a replay is not replayed twice
    assert [restart_delay_s(n) for n in range(6)] == [0.0, 1.0, 2.0, 4.0, 8.0, 8.0]


def test_heartbeats_watch_from_the_first_beat_and_spare_a_stalled_orchestrator():
    hb = Heartbeats(deadline_s=10.0)
    nodes = ["/a", "/b"]
    assert hb.silent(0.0, nodes) == []
    hb.beat("/a", 0.0)
    hb.beat("/b", 0.0)
    for t in range(1, 13):  # /b beats on, /a froze at t = 0
        hb.beat("/b", float(t))
        silent = hb.silent(float(t), nodes)
    assert silent == [("/a", 12.0)]
    hb.forget("/a")  # restarted: unwatched until it beats again
    assert hb.silent(13.0, nodes) == []
    # the orchestrator itself was not scheduled for 30 s: nobody is silent for that
    hb.beat("/a", 13.0)
    hb.beat("/b", 13.0)
    assert hb.silent(43.0, nodes) == []
    assert hb.silent(43.1, nodes) == []
    # nothing at all heard for longer than the deadline: the orchestrator's reception is in doubt
    for t in range(44, 61):
        assert hb.silent(float(t), nodes) == []
    assert Heartbeats(deadline_s=0.0).silent(1e9, nodes) == []  # --watchdog-s 0: no watchdog


def test_a_starved_node_is_told_from_a_frozen_or_hung_one():
    assert starved(cpu_s=0.05, wait_s=12.0, silent_s=16.0)  # wanted a CPU, hardly got one: the load
    assert not starved(cpu_s=0.0, wait_s=0.0, silent_s=16.0)  # SIGSTOP, or blocked in a lock
    assert not starved(cpu_s=0.01, wait_s=0.5, silent_s=16.0)  # asleep: would have beaten if it could
    assert not starved(cpu_s=3.0, wait_s=12.0, silent_s=16.0)  # ran 3 s without a heartbeat: hung in a loop


def _run_clock(acc: SimClockAccount, t0: float, wall0: float, rate: float, wall_s: float,
               step_s: float = 0.01) -> tuple[float, float]:
    t = t0
    n = round(wall_s / step_s)
    for i in range(1, n + 1):
        t = t0 + rate * i * step_s
        acc.update(t, wall0 + i * step_s)
    return t, wall0 + wall_s


def test_sim_clock_account_never_counts_a_jump():
    """The issue's run: rate 0.5, the world restarted at another time: /clock jumped forward 80 s and
    `--duration 90` ended at once ("142.0/90.0 s")."""
    acc = SimClockAccount(rate=0.5)
    t, wall = _run_clock(acc, 1000.0, 0.0, 0.5, 62.0)  # 31 s of sim time
    assert acc.elapsed_s == pytest.approx(31.0, abs=0.02)
    acc.source_restarted()  # the world died; it came back 5 s later with its clock 80 s ahead
    jump = acc.update(t + 80.0, wall + 5.0)
    assert jump is not None and "forward" in jump.describe()
    _run_clock(acc, t + 80.0, wall + 5.0, 0.5, 10.0)
    assert acc.elapsed_s == pytest.approx(36.0, abs=0.05)
    assert len(acc.jumps) == 1


def test_sim_clock_account_across_a_resume_and_backwards():
    acc = SimClockAccount(rate=1.0)
    t, wall = _run_clock(acc, 0.0, 0.0, 1.0, 10.0)
    acc.source_restarted()  # a world that resumed from its last published time: no jump
    assert acc.update(t - 0.2, wall + 4.0) is None
    t2, wall2 = _run_clock(acc, t - 0.2, wall + 4.0, 1.0, 3.0)
    assert acc.elapsed_s == pytest.approx(12.8, abs=0.02)  # the 0.2 s re-run is not counted twice
    assert acc.update(t2 - 5.0, wall2 + 0.01) is not None  # backwards without a restart: a jump
    _run_clock(acc, t2 - 5.0, wall2 + 0.01, 1.0, 7.0)
    assert acc.elapsed_s == pytest.approx(14.8, abs=0.05)  # counted again only past the furthest time


def test_sim_clock_account_follows_a_rate_change():
    acc = SimClockAccount(rate=1.0)
    t, wall = _run_clock(acc, 0.0, 0.0, 1.0, 5.0)
    _run_clock(acc, t, wall, 8.0, 10.0, step_s=0.1)  # /world/set_rate 8 (0.8 s per 0.1 s message)
    assert acc.jumps == []
    assert acc.elapsed_s == pytest.approx(85.0, abs=0.1)


def test_recorder_losses_from_diagnostics_and_log():
    assert lost_from_values({"count.lost": "12", "dropped": "3"}) == 12
    assert lost_from_values({"dropped": "930"}) == 930
    assert lost_from_values({"recorded": "5"}) is None
    assert lost_from_line("[ERROR] [record]: 930 message(s) were lost: middleware {...}") == 930
    assert lost_from_line("[INFO] [record]: bag closed; lost 7 messages") == 7
    assert lost_from_line("[INFO] [record]: bag x: 100 messages on 3 topics") is None
    rec = NodeRecord("/record", records=True)
    rec.note_lost(5)
    rec.note_lost(3)  # an older diagnostics message: the larger count holds
    rec.new_run()  # restarted into a new split
    rec.note_lost(2)
    assert rec.lost == 7


def test_summary_and_exit():
    clean = [NodeRecord("/tracker"), NodeRecord("/record", records=True)]
    lines, degraded = summary(clean, [])
    assert lines[:3] == ["restarts: none", "watchdog actions: 0", "messages lost: 0 (recorder: /record 0)"]
    assert not degraded
    left = [NodeRecord("/planner", left="exited cleanly")]
    assert not summary(left, [])[1]  # a requested stop is no loss
    restarted = NodeRecord("/cam1/driver", restarts=["watchdog"], watchdog_actions=1)
    lines, degraded = summary([restarted], [])
    assert "restarts: /cam1/driver x1 (watchdog)" in lines and "watchdog actions: 1" in lines
    assert "messages lost: n/a (no recorder)" in lines
    assert degraded
    lossy = NodeRecord("/record", records=True, lost_now=930)
    assert summary([lossy], [])[1]
    assert summary([NodeRecord("/record", records=True, left="kept failing")], [])[1]


def _args(*argv: str) -> argparse.Namespace:
    return cli.build_parser().parse_args(list(argv))


@pytest.mark.parametrize(("argv", "gps"), [
    (("sim", "--scenario", "hallway"), False),  # no recorder
    (("record", "bag", "--scenario", "exercise"), True),  # every topic
    (("record", "bag", "--scenario", "exercise", "--topics", "/tracks", "/plan"), False),
    (("record", "bag", "--scenario", "exercise", "--topics", "/tracks", "gps/.*"), True),
    (("record", "bag", "--scenario", "exercise", "--topics", "/gps/gps_civilian/fix"), True),
    (("record", "bag", "--scenario", "exercise", "--namespace", "a", "--topics", "gps/gps_sniper/fix"),
     True),
    (("record", "bag", "--scenario", "exercise", "--namespace", "a", "--topics", "/tracks"), False),
])
def test_the_start_gate_counts_the_recorder_only_when_it_records_gps(argv, gps):
    args = _args(*argv)
    if args.command == "record":
        args.record = args.bag_dir
    assert records_gps(args) is gps


def test_the_recorder_is_not_critical_and_restarts_into_the_same_bag(tmp_path):
    args = _args("record", str(tmp_path / "bag"), "--scenario", "hallway")
    args.record = args.bag_dir
    spec = recorder_spec(args)
    assert not spec.critical and spec.recorder
    assert spec.params["output"] == str((tmp_path / "bag").resolve())


def test_nodes_get_the_chosen_transport_unless_the_user_chose(monkeypatch):
    monkeypatch.delenv("FASTDDS_BUILTIN_TRANSPORTS", raising=False)
    env = node_env()
    assert env["FASTDDS_BUILTIN_TRANSPORTS"] == TRANSPORT == "UDPv4"
    assert env["PYTHONUNBUFFERED"] == "1"
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "SHM")
    assert node_env()["FASTDDS_BUILTIN_TRANSPORTS"] == "SHM"


def test_camera_hearing_says_who_is_heard_who_is_waited_for_and_who_fell_silent():
    h = CameraHearing(["cam1", "cam2"], silent_s=5.0, every_s=5.0)
    assert h.report(0.0) == []  # a first chance to hear them
    assert h.report(4.9) == []
    assert h.report(5.0) == ["heard 0 of 2 cameras; waiting for cam1, cam2 (is its driver running, in this "
                             "namespace and domain?)"]
    h.heard("cam1", 6.0)
    assert h.report(6.0) == ["cam1 heard (its ptz/state)"]
    assert h.report(10.0) == ["heard 1 of 2 cameras; waiting for cam2 (is its driver running, in this "
                              "namespace and domain?)"]
    h.heard("cam2", 10.5)
    assert h.report(10.5) == ["cam2 heard (its ptz/state)"]
    h.heard("cam1", 11.0)
    h.heard("cam2", 15.0)
    assert h.report(15.9) == [] and h.report(16.2)[0] == "cam1 is silent: no ptz/state for 5.2 s"
    h.heard("cam1", 17.0)
    assert h.report(17.0) == ["cam1 heard again"]


def test_camera_hearing_says_when_a_heard_cameras_device_stops_and_starts_answering():
    h = CameraHearing(["cam1"], silent_s=5.0, every_s=5.0)
    h.heard("cam1", 0.0)
    h.fault("cam1", "")  # answering from the start: nothing to say
    assert h.report(0.0) == ["cam1 heard (its ptz/state)"]
    h.fault("cam1", "device not answering for 2.0 s")
    h.fault("cam1", "device not answering for 2.0 s")  # said once
    assert h.report(1.0) == ["cam1: its device does not answer: device not answering for 2.0 s"]
    h.fault("cam1", "")
    assert h.report(2.0) == ["cam1: its device answers"]
