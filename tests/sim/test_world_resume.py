"""The world's resume state (ptz_sim.world_resume, ROS-free): atomic file, refusals, and the bound that
keeps a restarted clock from jumping back or far forward."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ptz_core.scenario import load_scenario
from ptz_core.world import GpsSimulator
from ptz_sim import world_resume
from ptz_sim.world_resume import RESUME_PERIOD_S, ResumeError, ResumeState, ResumeWriter

STATE = ResumeState("exercise", 0, False, True, False, t0_ns=1_700_000_000 * 10**9, t_ns=0, rate=0.5,
                    started=False)


def test_save_and_load_round_trip_leave_no_temporary_file(tmp_path: Path):
    path = tmp_path / "run" / "world.resume.json"  # the folder is made
    world_resume.save(path, replace(STATE, t_ns=12_345_678_901, started=True))
    got = world_resume.load(path)
    assert got == replace(STATE, t_ns=12_345_678_901, started=True)
    assert got.t_s == pytest.approx(12.345678901) and got.t0_s == 1.7e9
    assert [p.name for p in path.parent.iterdir()] == [path.name]
    assert world_resume.load(tmp_path / "none.json") is None  # no file: a first start


@pytest.mark.parametrize("text", [
    "", "{", "[]", '{"version": 1}',
    json.dumps({"version": 2, **{k: getattr(STATE, k) for k in STATE.__dataclass_fields__}}),
    json.dumps({"version": 1, **{k: getattr(STATE, k) for k in STATE.__dataclass_fields__}, "t_ns": -5}),
    json.dumps({"version": 1, **{k: getattr(STATE, k) for k in STATE.__dataclass_fields__}, "t_ns": 1.5}),
    json.dumps({"version": 1, **{k: getattr(STATE, k) for k in STATE.__dataclass_fields__}, "rate": 0}),
    json.dumps({"version": 1, **{k: getattr(STATE, k) for k in STATE.__dataclass_fields__}, "extra": 1}),
])
def test_a_malformed_file_is_refused_with_the_reason(tmp_path: Path, text: str):
    path = tmp_path / "w.json"
    path.write_text(text)
    with pytest.raises(ResumeError, match=r"w\.json"):
        world_resume.load(path)


def test_a_file_of_another_run_is_refused():
    STATE.check(scenario="exercise", seed=0, lockstep=False)
    with pytest.raises(ResumeError, match="scenario: file 'exercise', node 'lab'"):
        STATE.check(scenario="lab", seed=0)
    with pytest.raises(ResumeError, match="seed"):
        STATE.check(seed=3)


def test_the_file_always_covers_what_was_published_and_is_written_rarely(tmp_path: Path):
    """A world killed at any tick resumes at the file's bound: never before what it published (no
    backward /clock step), at most rate x period after it (the forward step), and the file is written
    about once per period of wall time, not per tick."""
    path = tmp_path / "w.json"
    rate, tick_s = 0.5, 0.01
    writer = ResumeWriter(path, STATE)
    assert world_resume.load(path) == STATE  # written at once, before the first tick
    rng = np.random.default_rng(0)
    wall, sim, steps = 0.0, 0.0, []
    for k in range(2000):  # 20 s of wall time, ticks delayed now and then as on a loaded machine
        dt = tick_s + (rng.exponential(0.05) if k % 97 == 0 else 0.0)
        wall += dt
        sim += rate * dt
        writer.allow(sim, rate)
        bound = world_resume.load(path).t_s  # what a restart right after this publish would resume at
        steps.append(bound - sim)
    steps = np.array(steps)
    assert steps.min() >= -1e-9  # never behind: no backward jump
    assert steps.max() <= rate * RESUME_PERIOD_S + 1e-9  # the largest forward step over a restart
    assert writer.writes <= math.ceil(wall / RESUME_PERIOD_S) + 2


def test_start_hold_rate_change_and_restart_of_the_writer(tmp_path: Path):
    path = tmp_path / "w.json"
    writer = ResumeWriter(path, STATE)
    writer.allow(0.0, 0.5, started=False)  # holding at scenario t = 0: nothing to write
    assert writer.writes == 1 and not world_resume.load(path).started
    writer.allow(0.01, 0.5)
    got = world_resume.load(path)
    assert got.started and got.t_s == pytest.approx(0.01 + 0.5 * RESUME_PERIOD_S)
    writer.allow(0.02, 2.0)  # a ~/set_rate: the new rate is in the file at once
    got = world_resume.load(path)
    assert got.rate == 2.0 and got.t_s == pytest.approx(0.02 + 2.0 * RESUME_PERIOD_S)  # at the new rate
    # the restarted world's writer starts from the loaded state: its bound never goes back
    again = ResumeWriter(path, got)
    again.allow(got.t_s, 2.0)
    assert again.writes == 1 and world_resume.load(path) == got
    again.allow(got.t_s + 0.001, 2.0)
    assert world_resume.load(path).t_s == pytest.approx(got.t_s + 0.001 + 2.0 * RESUME_PERIOD_S)


def test_skipping_gps_to_the_resume_time_keeps_the_noise_stream():
    """What the world does on resume (fixes_until(t) unsent): the fixes after t are the ones an
    uninterrupted run publishes, none twice."""
    sc = load_scenario("exercise")
    whole = GpsSimulator(sc, seed=4).fixes_until(60.0)
    resumed = GpsSimulator(sc, seed=4)
    resumed.fixes_until(30.2)
    after = resumed.fixes_until(60.0)
    assert [(f.unit_id, f.t_s, f.lat_deg) for f in after] == \
        [(f.unit_id, f.t_s, f.lat_deg) for f in whole if f.t_s > 30.2]
