"""Issue 16, acceptance 1: a GPS-only person whose receiver's altitude drifts tens of metres over minutes
keeps one track id for the whole run, with a horizontal RMSE within 1.5x of the fixes' horizontal error.

The built-in `gps_drift` (400 s; receivers with a Gauss-Markov altitude bias of sigma 15 m, multipath,
burst outages and a wrong reported covariance) is tracked from its GPS fixes alone: as simulated, and
replayed from recorded CSV tracks of the same receivers (the recorded-track path end to end: CSV ->
scenario loader -> world / in-process runner -> tracker).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ptz_core.scenario import Scenario, builtin_scenario_path, load_scenario
from ptz_eval.gps_eval import CarrierTrack, gps_only_tracks
from ptz_eval.runner import RunConfig, run_inprocess
from ptz_sim.scenario_tool import write_gps_tracks
from ptz_tracking.tracker import STATUS_TENTATIVE

SETTLE_S = 5.0  # the first fixes confirm a track


def check(name: str, run: CarrierTrack, gps_only: bool) -> None:
    """The receiver of a GPS-only person (400 s) wandered tens of metres vertically; every carrier: one id; a
    track at 95 % of its seconds; while the receiver reports, horizontal RMSE within 1.5x of the fixes'
    horizontal RMS error; through its outages (coasting), errors within 3 published sigmas at 95 % of the
    seconds (the track says how lost it is)."""
    print(f"{name}: {run.summary()}")
    if gps_only:
        assert run.altitude_span_m > 20.0, f"{name}: the receiver's altitude should wander tens of metres"
    assert len(run.ids) == 1, f"{name}: {len(run.ids)} track ids"
    assert run.coverage >= 0.95, f"{name}: tracked {run.coverage:.0%} of the time"
    assert run.rmse_h_m <= 1.5 * run.fix_rms_h_m, (
        f"{name}: RMSE {run.rmse_h_m:.2f} > 1.5 x {run.fix_rms_h_m:.2f} m"
    )
    assert run.outage_within_3_sigma >= 0.95, f"{name}: coasting errors beyond 3 sigma"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gps_only_people_keep_one_track_while_their_altitude_drifts(seed):
    sc = load_scenario("gps_drift", seed=seed)
    for name, run in gps_only_tracks(sc, seed, settle_s=SETTLE_S)[0].items():
        check(f"seed {seed} {name}", run, sc.target(name).role == "gps_only")


def recorded_scenario(tmp_path, seed: int) -> Scenario:
    """gps_drift with its receivers replaced by recorded CSV tracks of them (simulated with seed+100:
    another realisation than the simulated run's), bound to their carriers for ground truth."""
    sim = load_scenario("gps_drift")
    paths = write_gps_tracks(sim, tmp_path / "tracks", seed=seed + 100)
    doc = yaml.safe_load(builtin_scenario_path("gps_drift").read_text())
    doc.pop("gps_defaults")
    doc["gps_units"] = [
        {"id": u.id, "target_id": u.target_id, "recorded": {"csv": f"tracks/{p.name}"}}
        for u, p in zip(sim.gps_units, paths, strict=True)
    ]
    path = tmp_path / "gps_drift_recorded.yaml"
    path.write_text(yaml.safe_dump(doc))
    sc = load_scenario(path, seed=seed)
    assert all(u.recorded is not None and len(u.recorded) > 300 for u in sc.gps_units[:2])
    return sc


@pytest.mark.parametrize("seed", [0, 1])
def test_recorded_csv_tracks_replay_end_to_end(tmp_path, seed):
    """The same receivers recorded as CSV (t, lat, lon, alt, covariance) and replayed by recorded units."""
    sc = recorded_scenario(tmp_path, seed)
    for name, run in gps_only_tracks(sc, seed, settle_s=SETTLE_S)[0].items():
        check(f"recorded seed {seed} {name}", run, sc.target(name).role == "gps_only")


@pytest.mark.slow
def test_recorded_tracks_through_the_inprocess_graph_loop(tmp_path):
    """The recorded units through the in-process runner (the world node's GpsSimulator at the recorded
    times, the tracker node's feed, cameras and the planner): the GPS-only jogger and sitter each keep
    one track for the whole run: the nearest published track within 5 m horizontally (while the receiver
    reports; through an outage the coasting track may drift farther) is always the same one."""
    sc = recorded_scenario(tmp_path, 0)
    log = run_inprocess(
        str(tmp_path / "gps_drift_recorded.yaml"),
        "static",
        seed=0,
        config=RunConfig(duration_s=sc.duration_s),
    )
    a = log.arrays
    for name in ("jogger", "sitter"):
        fix_t = next(u for u in sc.gps_units if u.target_id == name).recorded.t_s
        ids, errs, reporting = set(), [], 0
        for t in np.arange(SETTLE_S + 1.0, sc.duration_s, 1.0):
            truth = sc.target_state(name, float(t))
            k = int(np.searchsorted(a["trk_t_s"], t + 1e-9)) - 1
            rows = log.tracks_at(k)
            rows = rows[a["trk_status"][rows] != STATUS_TENTATIVE]
            d = (
                np.hypot(*(a["trk_pos_m"][rows, :2] - truth[0][:2]).T)
                if truth is not None and rows.size
                else []
            )
            near = len(d) and d.min() < 5.0
            if near:
                ids.add(int(a["trk_track"][rows[int(np.argmin(d))]]))
            # the receiver reports: a fix in the 1.5 s before the tracker's input horizon (t - input_delay_s)
            horizon = t - RunConfig().tracker_input_delay_s
            if truth is not None and np.any((fix_t <= horizon) & (fix_t > horizon - 1.5)):
                reporting += 1
                errs += [float(d.min())] if near else []
        rmse = np.sqrt(np.mean(np.square(errs)))
        print(f"{name}: ids {len(ids)}, within 5 m {len(errs)}/{reporting} reporting s, rmse_h {rmse:.2f} m")
        assert len(ids) == 1 and len(errs) >= 0.95 * reporting
