"""World stepping and GPS fix simulation (ROS-free)."""

import numpy as np

from ptz_core import geodesy
from ptz_core.scenario import load_scenario
from ptz_core.world import GpsSimulator, World


def test_gps_fixes_rate_noise_dropouts_and_wgs84():
    sc = load_scenario("exercise")
    gps = GpsSimulator(sc, seed=3)
    fixes = gps.fixes_until(sc.duration_s)
    by_unit = {}
    for f in fixes:
        by_unit.setdefault(f.unit_id, []).append(f)
    assert set(by_unit) == {u.id for u in sc.gps_units}
    errs = []
    for f in fixes:
        enu = geodesy.wgs84_to_enu(f.lat_deg, f.lon_deg, f.alt_m, sc.datum)
        np.testing.assert_allclose(enu, f.enu_m, atol=1e-3)
        ids, pos, _ = sc.target_states(f.t_s)
        errs.append(f.enu_m - pos[ids.index(f.target_id)])
        np.testing.assert_allclose(np.diag(f.covariance_enu_m2), [1.5**2, 1.5**2, 3.0**2])
    errs = np.array(errs)
    assert abs(errs[:, 0].std() / 1.5 - 1) < 0.1 and abs(errs[:, 2].std() / 3.0 - 1) < 0.1
    # 1 Hz over ~170 s with 5 % dropouts
    n_expected = sum(1 for u in sc.gps_units for k in range(171) if sc.target(u.target_id).start_t_s <= k)
    assert 0.9 * n_expected < len(fixes) < 0.99 * n_expected and gps.dropped > 0
    ts = [f.t_s for f in by_unit["gps_marine1"]]
    assert np.all(np.diff(ts) >= 1.0 - 1e-9)
    # deterministic for a seed
    again = GpsSimulator(sc, seed=3).fixes_until(sc.duration_s)
    assert [(f.unit_id, f.t_s, f.lat_deg) for f in again] == [(f.unit_id, f.t_s, f.lat_deg) for f in fixes]


def test_gps_incremental_calls_equal_one_call():
    sc = load_scenario("lab")
    a = GpsSimulator(sc, seed=1)
    inc = []
    for t in np.arange(0.0, 20.0, 0.37):
        inc += a.fixes_until(t)
    b = GpsSimulator(sc, seed=1).fixes_until(inc[-1].t_s)
    assert [(f.unit_id, f.t_s) for f in inc] == [(f.unit_id, f.t_s) for f in b]


def test_world_visible_from_uses_settings_and_occlusion():
    sc = load_scenario("exercise")
    world = World(sc)
    truth = world.ground_truth(20.0)
    sniper = truth.ids.index("sniper")

    def aimed(cid, zoom=2.0):
        p, t = sc.camera(cid).model.look_at(truth.positions_m[sniper])
        return (float(p), float(t), zoom)

    # aimed at the sniper behind the east container: the east cameras see it, the west pole cannot
    vis = world.visible_from(truth, {"cam4": aimed("cam4"), "cam6": aimed("cam6"), "cam5": aimed("cam5")})
    assert sorted(vis[sniper]) == ["cam4", "cam6"]
    # looking the other way, cam6 does not see it
    p, t, z = aimed("cam6")
    assert world.visible_from(truth, {"cam6": (p + 2.0, t, z)})[sniper] == []
    # the hallway: a camera aimed at H1 sees it
    hw = World(load_scenario("hallway"))
    tr = hw.ground_truth(3.0)
    c = hw.scenario.camera("cam1").model
    p, t = c.look_at(tr.positions_m[0])
    assert "cam1" in hw.visible_from(tr, {"cam1": (float(p), float(t), 1.0)})[0]


def test_loop_wraps_scenario_time():
    w = World(load_scenario("hallway"), loop=True)
    a, b = w.ground_truth(5.0), w.ground_truth(5.0 + w.scenario.duration_s)
    np.testing.assert_allclose(a.positions_m, b.positions_m)
