"""GPS receivers as real ones behave (ptz_core.gps): the simulated error processes, the scenario keys of
GPS units, and units that replay a recorded track (CSV here; the bag reader in tests/bag)."""

import math

import numpy as np
import pytest
import yaml

from ptz_core import geodesy
from ptz_core.gps import (
    COVARIANCE_TYPE_DIAGONAL_KNOWN,
    COVARIANCE_TYPE_KNOWN,
    COVARIANCE_TYPE_UNKNOWN,
    GpsErrorModel,
    GpsErrorProcess,
    RecordedTrack,
    read_track_csv,
    write_track_csv,
)
from ptz_core.scenario import ScenarioError, load_scenario
from ptz_core.world import GpsSimulator

DATUM = (47.0, 8.0, 400.0)
# a small site as its YAML says it: one camera, one person walking for 100 s
SCENARIO = yaml.safe_load("""
name: gps
duration_s: 100.0
extent_m: [0, 50, 0, 50]
datum: [47.0, 8.0, 400.0]
cameras: [{id: c1, position_m: [0, 0, 5], mount_yaw_toward_m: [10, 5]}]
targets: [{id: a, height_m: 1.8, waypoints: [[0, 0, 0], [100, 40, 20]]}]
""")


def write(tmp_path, doc):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path / "s.yaml"


def process(seed=0, **kw):
    return GpsErrorProcess(GpsErrorModel(**kw), 1.0, 2.0, np.random.default_rng(seed))


def test_defaults_are_the_iid_receiver():
    """A unit that asks for no error process gives the former simulator's fixes: truth + iid noise drawn
    from the unit's stream (dropout draw, then three normals), the white noise's covariance."""
    sc = load_scenario("exercise")
    fixes = GpsSimulator(sc, seed=5).fixes_until(60.0)
    for k, unit in enumerate(sc.gps_units):
        rng = np.random.default_rng([5, 7, k])
        mine = [f for f in fixes if f.unit_id == unit.id]
        n = 0
        for i in range(61):
            drop = rng.random() < unit.dropout_prob
            noise = rng.standard_normal(3) * [unit.noise_std_m, unit.noise_std_m, unit.vertical_noise_std_m]
            state = sc.target_state(unit.target_id, float(i))
            if state is None or drop:
                continue
            f = mine[n]
            n += 1
            assert f.t_s == i and np.array_equal(f.enu_m, state[0] + noise)
            assert np.array_equal(
                f.covariance_enu_m2, np.diag([unit.noise_std_m**2] * 2 + [unit.vertical_noise_std_m**2])
            )
            assert f.covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN
        assert n == len(mine)
    off = process().at(3.0)
    assert not off.offset_m.any() and not off.outage


def test_gauss_markov_bias_wanders_with_its_sigma_and_correlation_time():
    p = process(
        seed=1, bias_sigma_m=0.5, bias_tau_s=20.0, vertical_bias_sigma_m=15.0, vertical_bias_tau_s=300.0
    )
    t = np.arange(0.0, 60000.0, 1.0)
    b = np.array([p.at(float(x)).offset_m for x in t])
    assert b[:, 2].std() == pytest.approx(15.0, rel=0.15)
    assert b[:, :2].std(axis=0) == pytest.approx([0.5, 0.5], rel=0.1)
    # first order: correlation e^(-lag / tau)
    for axis, tau in ((0, 20.0), (2, 300.0)):
        lag = int(tau)
        r = np.corrcoef(b[:-lag, axis], b[lag:, axis])[0, 1]
        assert r == pytest.approx(math.exp(-1.0), abs=0.08)
    # over a few minutes the altitude wanders by tens of metres, the horizontal by about a metre
    five_min = b[:300]
    assert np.ptp(five_min[:, 2]) > 5 * np.ptp(five_min[:, 0])


def test_multipath_episodes_hold_one_offset_and_cover_their_share_of_time():
    p = process(
        seed=2,
        multipath_rate_hz=0.02,
        multipath_std_m=3.0,
        multipath_vertical_std_m=9.0,
        multipath_duration_s=10.0,
    )
    t = np.arange(0.0, 50000.0, 1.0)
    off = np.array([p.at(float(x)).offset_m for x in t])
    on = np.any(off != 0, axis=1)
    # alternating exponential times: busy share = r d / (1 + r d)
    assert on.mean() == pytest.approx(0.2 / 1.2, abs=0.03)
    starts = np.flatnonzero(np.diff(on.astype(int)) == 1) + 1
    assert p.multipath.started == pytest.approx(50000 * 0.02 / 1.2, rel=0.1)
    k = starts[0]
    run = off[k : k + int(np.argmin(on[k:]))]
    assert len(run) >= 1 and np.all(run == run[0])  # one offset per episode
    ep = off[on]
    assert ep[:, 2].std() / ep[:, 0].std() == pytest.approx(3.0, rel=0.25)


def test_outages_come_in_bursts():
    """Burst outages lose runs of consecutive fixes (mean run = duration x rate), not single ones."""
    p = process(seed=3, outage_rate_hz=0.01, outage_duration_s=8.0)
    lost = np.array([p.at(float(x)).outage for x in range(100000)])
    assert lost.mean() == pytest.approx(0.08 / 1.08, abs=0.015)
    edges = np.diff(np.r_[0, lost.astype(int), 0])
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    assert runs.mean() == pytest.approx(8.0, rel=0.2) and runs.max() > 20


def test_reported_covariance_is_scaled_and_jitters_blind_to_the_real_error():
    p = process(
        seed=4, reported_noise_std_m=0.5, reported_vertical_noise_std_m=1.0, vertical_bias_sigma_m=20.0
    )
    e = p.at(0.0)
    assert np.allclose(e.reported_cov_m2, np.diag([0.25, 0.25, 1.0])) and abs(e.offset_m[2]) > 0
    j = process(seed=5, reported_std_jitter=0.3)
    s = np.array([np.sqrt(np.diag(j.at(float(t)).reported_cov_m2)) for t in range(4000)])
    assert np.std(np.log(s[:, 0])) == pytest.approx(0.3, rel=0.1)
    assert np.allclose(s[:, 2] / s[:, 0], 2.0)  # one factor per fix (a DOP), the stated shape kept


def test_error_processes_leave_other_draws_alone():
    """Switching a unit's processes on changes that unit's errors only: the iid draws and the other
    units' fixes stay the same."""
    base = {
        **SCENARIO,
        "targets": [
            *SCENARIO["targets"],
            {"id": "b", "height_m": 1.7, "waypoints": [[0, 5, 5], [100, 5, 45]]},
        ],
        "gps_units": [{"id": "ga", "target_id": "a"}, {"id": "gb", "target_id": "b"}],
    }
    from ptz_core.scenario import scenario_from_dict

    plain = GpsSimulator(scenario_from_dict(base), 0).fixes_until(100.0)
    doc = {
        **base,
        "gps_units": [
            {"id": "ga", "target_id": "a", "vertical_bias_sigma_m": 10.0},
            {"id": "gb", "target_id": "b"},
        ],
    }
    drift = GpsSimulator(scenario_from_dict(doc), 0).fixes_until(100.0)
    assert [(f.unit_id, f.t_s) for f in plain] == [(f.unit_id, f.t_s) for f in drift]
    for f, g in zip(plain, drift, strict=True):
        d = g.enu_m - f.enu_m
        if f.unit_id == "gb":
            assert not d.any()
        else:
            assert np.allclose(d[:2], 0) and abs(d[2]) > 0


def test_scenario_gps_keys_and_their_errors(tmp_path):
    doc = {
        **SCENARIO,
        "gps_defaults": {"vertical_bias_sigma_m": 15.0, "outage_rate_hz": 0.01},
        "gps_units": [{"id": "g", "target_id": "a", "multipath_rate_hz": 0.1, "reported_noise_std_m": 0.7}],
    }
    g = load_scenario(write(tmp_path, doc)).gps_units[0]
    assert g.errors == GpsErrorModel(
        vertical_bias_sigma_m=15.0, outage_rate_hz=0.01, multipath_rate_hz=0.1, reported_noise_std_m=0.7
    )
    for bad, key in (
        ({"bias_tau_s": 0.0}, "bias_tau_s"),
        ({"vertical_bias_sigma_m": -1}, "vertical_bias_sigma_m"),
        ({"reported_std_jitter": "x"}, "reported_std_jitter"),
        ({"multipath_rate_hz": 1e3}, "multipath_rate_hz"),
    ):
        d = {**SCENARIO, "gps_units": [{"id": "g", "target_id": "a", **bad}]}
        with pytest.raises(ScenarioError, match=rf"s\.yaml: gps_units\[0\]\.{key}: "):
            load_scenario(write(tmp_path, d))
    with pytest.raises(ScenarioError, match=r"gps_units\[0\]: missing key 'target_id'"):
        load_scenario(write(tmp_path, {**SCENARIO, "gps_units": [{"id": "g"}]}))
    with pytest.raises(ScenarioError, match=r"gps_defaults: unknown key\(s\) \['vertical_drift'\]"):
        load_scenario(write(tmp_path, {**SCENARIO, "gps_defaults": {"vertical_drift": 1}}))


def track_of(t, alt=None, cov=None, ctype=None):
    t = np.asarray(t, dtype=float)
    n = t.size
    enu = np.c_[t * 0.4, t * 0.2, np.zeros(n)]
    lat, lon, h = geodesy.enu_to_wgs84(enu, DATUM)
    return RecordedTrack(
        "mem",
        t,
        np.asarray(lat),
        np.asarray(lon),
        np.asarray(h) if alt is None else np.asarray(alt),
        np.zeros((n, 3, 3)) if cov is None else cov,
        np.full(n, COVARIANCE_TYPE_UNKNOWN) if ctype is None else ctype,
    )


def test_csv_track_forms(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text(
        "# a receiver's log\nt,lat,lon,alt,std_e_m,std_n_m,std_u_m\n"
        "0.5,47.0,8.0,401.0,1,1,3\n1.7,47.00001,8.0,,1,1,3\n\n9.2,47.00002,8.00001,nan,2,2,5\n"
    )
    tr = read_track_csv(p)
    assert tr.t_s.tolist() == [0.5, 1.7, 9.2] and np.isnan(tr.alt_m[1:]).all()
    assert np.allclose(tr.cov_enu_m2[2], np.diag([4.0, 4.0, 25.0]))
    assert (tr.covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN).all()
    q = tmp_path / "b.csv"
    q.write_text("t_s,lat_deg,lon_deg\n0,47,8\n3,47,8\n3,47,8\n")
    tb = read_track_csv(q)
    assert (tb.covariance_type == COVARIANCE_TYPE_UNKNOWN).all() and np.isnan(tb.alt_m).all()
    cov = np.tile(np.array([[1.0, 0.2, 0], [0.2, 2.0, 0], [0, 0, 9.0]]), (3, 1, 1))
    full = track_of([0.0, 1.0, 4.5], cov=cov, ctype=np.full(3, COVARIANCE_TYPE_KNOWN))
    back = read_track_csv(write_track_csv(tmp_path / "c.csv", full))
    for f in ("t_s", "lat_deg", "lon_deg", "alt_m", "cov_enu_m2", "covariance_type"):
        assert np.array_equal(getattr(back, f), getattr(full, f)), f


@pytest.mark.parametrize(
    "text, problem",
    [
        ("t_s,lat_deg\n0,47\n", r"line 1: header \['t_s', 'lat_deg'\] lacks column\(s\) \['lon_deg'\]"),
        ("t_s,lat_deg,lon_deg\n0,47,8\n1,north,8\n", r"line 3: lat_deg 'north' is not a number"),
        ("t_s,lat_deg,lon_deg\n0,47,8\n# gap\n5,47,8\n4,47,8\n", r"line 5: time 4.0 goes back from 5.0"),
        ("t_s,lat_deg,lon_deg\n0,47,8,3\n", r"line 2: 4 fields, the header has 3"),
        ("t_s,lat_deg,lon_deg\n0,95,8\n", r"line 2: lat/lon \(95.0, 8.0\) out of range"),
        ("t_s,lat_deg,lon_deg,std_e_m\n0,47,8,1\n", r"line 1: a covariance needs all of"),
        ("t_s,lat_deg,lon_deg\n", r"holds no fix"),
        ("", r"is empty"),
    ],
)
def test_csv_errors_name_the_file_the_key_and_the_line(tmp_path, text, problem):
    (tmp_path / "rx.csv").write_text(text)
    doc = {**SCENARIO, "gps_units": [{"id": "rx", "recorded": {"csv": "rx.csv"}}]}
    with pytest.raises(
        ScenarioError, match=r"s\.yaml: gps_units\[0\]\.recorded\.csv: \S*rx\.csv: " + problem
    ):
        load_scenario(write(tmp_path, doc))


def test_recorded_unit_keys_and_errors(tmp_path):
    write_track_csv(tmp_path / "rx.csv", track_of([10.0, 11.0, 13.5, 40.0]))
    ok = {"id": "rx", "target_id": "a", "recorded": {"csv": "rx.csv"}}
    cases = [
        ({**ok, "noise_std_m": 1.0}, r"gps_units\[0\]: a recorded unit replays its track: \['noise_std_m'\]"),
        (
            {**ok, "recorded": {"csv": "rx.csv", "bag": "b"}},
            r"gps_units\[0\]\.recorded: give exactly one of csv",
        ),
        (
            {**ok, "recorded": {"csv": "rx.csv", "topic": "/fix"}},
            r"gps_units\[0\]\.recorded\.topic: only a bag has topics",
        ),
        (
            {**ok, "recorded": {"csv": "rx.csv", "start_t_s": 0, "time_offset_s": 1}},
            r"gps_units\[0\]\.recorded: give start_t_s or time_offset_s",
        ),
        (
            {**ok, "recorded": {"csv": "nothere.csv"}},
            r"gps_units\[0\]\.recorded\.csv: \S*nothere\.csv: cannot read",
        ),
        (
            {**ok, "recorded": {"csv": "rx.csv", "time_offset_s": 500}},
            r"gps_units\[0\]\.recorded: \S*rx\.csv: no fix lies within the scenario's 0..100 s",
        ),
        (
            {**ok, "recorded": {"csv": "rx.csv", "speed": 1}},
            r"gps_units\[0\]\.recorded: unknown key\(s\) \['speed'\]",
        ),
        ({**ok, "target_id": "zz"}, r"gps_units\[0\]\.target_id: unknown target 'zz'"),
    ]
    for unit, problem in cases:
        with pytest.raises(ScenarioError, match=r"s\.yaml: " + problem):
            load_scenario(write(tmp_path, {**SCENARIO, "gps_units": [unit]}))
    # gps_defaults do not apply to a recorded unit; alone (no target) is fine; start_t_s shifts the track
    doc = {
        **SCENARIO,
        "gps_defaults": {"noise_std_m": 0.3},
        "gps_units": [{"id": "rx", "recorded": {"csv": "rx.csv", "start_t_s": 71.0}}],
    }
    u = load_scenario(write(tmp_path, doc)).gps_units[0]
    assert u.target_id == "" and u.recorded.t_s.tolist() == [71.0, 72.0, 74.5]  # 101 s lies beyond the end
    assert u.rate_hz == pytest.approx(2 / 3.5) and u.noise_std_m == 3.0  # no stated covariance


def test_simulator_replays_a_recorded_track_at_its_times(tmp_path):
    write_track_csv(
        tmp_path / "rx.csv", track_of([0.0, 0.9, 2.2, 2.2, 7.5, 60.0], alt=[401, 402, np.nan, 380, 390, 399])
    )
    doc = {
        **SCENARIO,
        "gps_units": [
            {"id": "rx", "target_id": "a", "recorded": {"csv": "rx.csv"}},
            {"id": "g", "target_id": "a"},
        ],
    }
    sc = load_scenario(write(tmp_path, doc))
    gps = GpsSimulator(sc, seed=0)
    first = [f for f in gps.fixes_until(5.0) if f.unit_id == "rx"]
    assert [f.t_s for f in first] == [0.0, 0.9, 2.2, 2.2]
    later = [f for f in gps.fixes_until(100.0) if f.unit_id == "rx"]
    assert [f.t_s for f in later] == [7.5, 60.0] and gps.next_fix_time_s(0) == math.inf
    f = first[1]
    assert f.target_id == "a" and f.alt_m == 402.0 and f.covariance_type == COVARIANCE_TYPE_UNKNOWN
    assert np.allclose(f.enu_m, [0.36, 0.18, 2.0], atol=1e-6)
    assert math.isnan(first[2].alt_m) and np.isfinite(first[2].enu_m).all()  # a 2D fix
    # a looping world replays it every scenario period
    loop = GpsSimulator(sc, seed=0, loop=True)
    assert loop.fix_times_until(0, 210.0).tolist() == [
        0.0,
        0.9,
        2.2,
        2.2,
        7.5,
        60.0,
        100.0,
        100.9,
        102.2,
        102.2,
        107.5,
        160.0,
        200.0,
        200.9,
        202.2,
        202.2,
        207.5,
    ]
    assert [f.t_s for f in loop.fixes_until(201.0) if f.unit_id == "rx"][-3:] == [160.0, 200.0, 200.9]


def test_a_simulated_unit_written_as_csv_replays_the_same_fixes(tmp_path):
    """Recorded-track round trip: the simulated fixes of a drifting receiver, written in the CSV format,
    come back from a recorded unit bound to the same target as the same fixes."""
    doc = {
        **SCENARIO,
        "gps_units": [
            {
                "id": "g",
                "target_id": "a",
                "vertical_bias_sigma_m": 15.0,
                "outage_rate_hz": 0.05,
                "reported_std_jitter": 0.3,
            }
        ],
    }
    sc = load_scenario(write(tmp_path, doc))
    sim = GpsSimulator(sc, seed=2).fixes_until(100.0)
    track = RecordedTrack(
        "sim",
        np.array([f.t_s for f in sim]),
        np.array([f.lat_deg for f in sim]),
        np.array([f.lon_deg for f in sim]),
        np.array([f.alt_m for f in sim]),
        np.array([f.covariance_enu_m2 for f in sim]),
        np.array([f.covariance_type for f in sim]),
    )
    write_track_csv(tmp_path / "g.csv", track)
    rec = load_scenario(
        write(tmp_path, {**doc, "gps_units": [{"id": "g", "target_id": "a", "recorded": {"csv": "g.csv"}}]})
    )
    again = GpsSimulator(rec, seed=9).fixes_until(100.0)
    assert len(again) == len(sim) < 100  # outages
    for f, g in zip(sim, again, strict=True):
        assert (g.t_s, g.lat_deg, g.lon_deg, g.alt_m, g.target_id) == (
            f.t_s,
            f.lat_deg,
            f.lon_deg,
            f.alt_m,
            "a",
        )
        assert np.allclose(g.enu_m, f.enu_m, atol=1e-6) and np.array_equal(
            g.covariance_enu_m2, f.covariance_enu_m2
        )


def test_episodes_do_not_depend_on_when_they_are_asked():
    """Multipath and outages are drawn in event order from their own streams: a receiver asked every
    second and one asked every 3 s (with a bias and a jittered covariance drawing in between) agree on
    which episodes cover the common times."""
    kw = {
        "multipath_rate_hz": 0.05,
        "multipath_std_m": 3.0,
        "outage_rate_hz": 0.05,
        "outage_duration_s": 5.0,
        "vertical_bias_sigma_m": 10.0,
        "reported_std_jitter": 0.2,
    }
    a, b = process(seed=7, **kw), process(seed=7, **kw)
    ea = {t: a.at(float(t)) for t in range(0, 3000)}
    eb = {t: b.at(float(t)) for t in range(0, 3000, 3)}
    for t, e in eb.items():
        assert e.outage == ea[t].outage
        assert np.array_equal(e.offset_m[:2], ea[t].offset_m[:2])  # multipath only horizontally
