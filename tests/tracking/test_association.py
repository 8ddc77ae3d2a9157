"""Delayed commitment in camera association, sticky GPS unit bindings, and one-camera birth limits."""

import numpy as np
import pytest

from ptz_core.camera import PtzCamera
from ptz_tracking.camera_association import unambiguous
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix
from ptz_tracking.synthetic import DATUM, SyntheticWorld, ring_cameras
from ptz_tracking.tracker import STATUS_CONFIRMED, Tracker, TrackerConfig

BIG = 1e9


def _confirmed_track(tr: Tracker, pos_m: list[float], cov_m2: np.ndarray, unit: str = "u") -> None:
    """A confirmed track at pos_m, as if born from a fix of unit at t = 0; the filter time 0."""
    tr.initiator.birth(tr.state, ("test", tr.n_tracks), 0.0, np.array(pos_m, dtype=float), cov_m2,
                       STATUS_CONFIRMED, unit, "")
    tr.state.t_s = 0.0


def test_unambiguous_pairs():
    """A pair is applied only when it beats each one-step alternative by the margin (2 ln ratio)."""
    margin = 2.0 * np.log(3.0)
    # two tracks, two detections, well separated: both pairs sure
    cost = np.array([[1.0, 40.0], [40.0, 1.0]])
    assert unambiguous(cost, np.array([0, 1]), np.array([0, 1]), margin).all()
    # crossing: the swap costs nearly the same -> neither pair is sure
    cost = np.array([[1.0, 1.5], [1.4, 1.0]])
    assert not unambiguous(cost, np.array([0, 1]), np.array([0, 1]), margin).any()
    # one detection, two tracks in its gate (the other hidden behind): ambiguous
    cost = np.array([[1.0], [1.8]])
    assert not unambiguous(cost, np.array([0]), np.array([0]), margin).any()
    # ... unless the other track is outside the gate
    cost = np.array([[1.0], [BIG]])
    assert unambiguous(cost, np.array([0]), np.array([0]), margin).all()
    # one track, a second detection almost as likely (unassigned): ambiguous
    cost = np.array([[1.0, 2.0]])
    assert not unambiguous(cost, np.array([0]), np.array([0]), margin).any()


def test_unambiguous_per_pair_margin():
    """The margin may differ per pair: the same gap passes the lower bar and fails the higher one."""
    cost = np.array([[1.0, BIG], [BIG, 1.0], [1.0 + 2.0 * np.log(5.0), BIG]])  # track 2 could take det 0
    sure = unambiguous(cost, np.array([0, 1]), np.array([0, 1]), np.array([2.0 * np.log(10.0), 0.0]))
    assert sure.tolist() == [False, True]
    assert unambiguous(cost, np.array([0, 1]), np.array([0, 1]), 2.0 * np.log(3.0)).all()


def test_camera_silent_track_reacquires_only_at_the_higher_ratio():
    """A track no camera has updated for coast_after_s (hidden, GPS alone kept it) takes a detection that a
    second track also gates only at reacquire_likelihood_ratio: that first pairing decides which person it
    follows.  Once a camera updates it again the ordinary ambiguity_likelihood_ratio applies."""
    cfg = TrackerConfig(seed=0, ambiguity_likelihood_ratio=3.0, reacquire_likelihood_ratio=10.0)
    tr = Tracker(ring_cameras(2, radius_m=20.0), cfg, datum=DATUM)
    for k in range(2):
        _confirmed_track(tr, [float(k), 0.0, 0.85], np.eye(3), f"u{k}")
    tr.state.t_s = 2.0
    cost = np.array([[1.0], [1.0 + 2.0 * np.log(5.0)]])  # track 0 five times likelier than track 1
    r, c = np.array([0]), np.array([0])
    assert not tr.associator.sure_pairs(tr.state, cost, r, c, None).any()  # GPS-born, never seen by a camera
    tr.state.meta[0].camera_update_s = 1.9  # a camera updated it 0.1 s ago
    assert tr.associator.sure_pairs(tr.state, cost, r, c, None).all()
    tr.state.meta[0].camera_update_s = 2.0 - cfg.coast_after_s - 0.1  # silent again
    assert not tr.associator.sure_pairs(tr.state, cost, r, c, None).any()


def _crossing_ids(seed: int, **cfg) -> tuple[list[str], list[str]]:
    """Two targets walk head-on through each other (0.1 m apart at closest, t = 5 s) in front of four
    ring cameras; the ids of the confirmed tracks nearest each target before (2 s) and after (10 s)."""
    cams = ring_cameras(4, radius_m=25.0)
    w = SyntheticWorld(cams, n_targets=2, seed=seed, pixel_sigma_px=1.5)
    w.x[:, :2] = [[-4.0, 0.0], [4.0, 0.1]]
    w.x[:, 3:5] = [[0.8, 0.0], [-0.8, 0.0]]
    w.model = type(w.model)("PV", q=[0.0, 0.0, 0.0])  # straight lines: the crossing itself is the test
    tr = Tracker(cams, TrackerConfig(seed=0, **cfg), datum=DATUM)
    ids_at = {}
    for k in range(150):
        w.step(1.0 / 15.0)
        for c in cams:
            tr.add_camera_frame(w.frame(c))
        if k in (30, 149):
            conf = tr.tracks(include_tentative=False)
            assert len(conf) == 2
            ids_at[k] = [min(conf, key=lambda t, i=i: np.linalg.norm(t.position_m - w.x[i, :3])).id
                         for i in range(2)]
    return ids_at[30], ids_at[149]


def test_crossing_targets_keep_their_ids():
    """People walking through each other keep their ids: the tracks are not merged (one frame gave each
    its own detection) and ambiguous detections at the crossing are not committed to either track."""
    for seed in range(4):
        before, after = _crossing_ids(seed)
        assert before == after and len(set(after)) == 2, seed


def _fix(unit, t, enu, sigma=1.5, gt=""):
    from ptz_core import geodesy
    lat, lon, alt = geodesy.enu_to_wgs84(np.asarray(enu, dtype=float), DATUM)
    return GpsFix(unit, t, float(lat), float(lon), float(alt), np.eye(3) * sigma**2,
                  COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, gt)


def test_newcomer_unit_does_not_steal_an_established_track():
    """A second unit whose first fixes fall next to (and even onto) an established unit's track does not
    take that track over: it starts its own while the holder's fixes still fit its track."""
    tr = Tracker([], TrackerConfig(seed=0), datum=DATUM)
    for k in range(10):
        tr.add_gps_fix(_fix("u1", float(k), [0.0, 0.0, 0.85]))
    (t1,) = tr.tracks()
    # u2 arrives 2.5 m away; its first fix lands right on u1's track, u1 keeps reporting from its place
    tr.add_gps_fix(_fix("u2", 10.0, [0.1, 0.0, 0.85]))
    tr.add_gps_fix(_fix("u1", 10.5, [0.0, 0.0, 0.85]))
    for k in range(1, 4):
        tr.add_gps_fix(_fix("u2", 10.0 + k, [2.5, 0.0, 0.85]))
        tr.add_gps_fix(_fix("u1", 10.5 + k, [0.0, 0.0, 0.85]))
    assert tr.state.units.track_of["u1"] == t1.id
    assert tr.state.units.track_of["u2"] != t1.id


def test_gps_born_track_confirmed_at_second_hit():
    """A track born from a unit's first fix is tentative (not reported as confirmed: one 1.5 m fix can put it
    on a neighbour's spot) but lives on like a confirmed track: it outlasts tentative_delete_after_s until
    the next fix at 1 Hz, and camera frames that see it without a detection do not kill it by M of N.  Its
    second hit (here the next fix) confirms it; with gps_birth_confirm_hits 1 it is confirmed at birth."""
    cam = PtzCamera("cam", np.array([-20.0, 0.0, 2.0]))
    pan, tilt = cam.look_at(np.array([0.0, 0.0, 0.85]))
    cfg = TrackerConfig(seed=0, gps_birth_confirm_hits=2)
    tr = Tracker([cam], cfg, datum=DATUM)
    tr.add_gps_fix(_fix("u1", 0.0, [0.0, 0.0, 0.85]))
    (t0,) = tr.tracks()
    assert t0.status != STATUS_CONFIRMED
    for k in range(1, 2 * cfg.confirm_window):  # empty frames with the track in view, 0.05 .. 0.45 s
        tr.add_camera_frame(CameraFrame("cam", 0.05 * k, float(pan), float(tilt), 1.0, np.zeros((0, 2)),
                                        np.zeros((0, 2, 2))))
    tr.add_gps_fix(_fix("u2", 0.9, [30.0, 0.0, 0.85]))  # housekeeping past tentative_delete_after_s
    assert t0.id in [t.id for t in tr.tracks()]
    tr.add_gps_fix(_fix("u1", 1.0, [0.2, 0.0, 0.85]))
    (t1,) = [t for t in tr.tracks() if t.id == t0.id]
    assert t1.status == STATUS_CONFIRMED
    once = Tracker([cam], TrackerConfig(seed=0, gps_birth_confirm_hits=1), datum=DATUM)
    once.add_gps_fix(_fix("u1", 0.0, [0.0, 0.0, 0.85]))
    assert once.tracks()[0].status == STATUS_CONFIRMED


def test_grazing_one_camera_birth_declined():
    """A far camera looking across the ground at a shallow angle does not start a track on its own (the
    height prior places the person within metres only); a near, steep one does."""
    far = PtzCamera("far", np.array([-70.0, 0.0, 6.0]))
    near = PtzCamera("near", np.array([-10.0, 0.0, 6.0]))
    target = np.array([[0.0, 0.0, 0.85]])
    for cam, births in ((far, 0), (near, 1)):
        tr = Tracker([cam], TrackerConfig(seed=0, birth_triangulation=False), datum=DATUM)
        pan, tilt = cam.look_at(target[0])
        uv, _ = cam.project(target, pan, tilt, 1.0)
        tr.add_camera_frame(CameraFrame(cam.camera_id, 0.0, float(pan), float(tilt), 1.0, uv,
                                        np.eye(2)[None] * 4.0))
        assert tr.stats["births_ground_plane"] == births
        assert tr.n_tracks == births


def _loose_track(tr: Tracker, pos: list[float], var_m2: float = 4.0) -> None:
    """A confirmed track (say GPS-only) with horizontal sigma sqrt(var_m2) at pos; filter time 0."""
    _confirmed_track(tr, pos, np.diag([var_m2, var_m2, 0.02]))


def test_zoomed_view_of_a_loose_track_prefers_the_false_alarm():
    """A detection updates a track only where the track's predicted pixel density beats the clutter density
    (clutter_per_frame over the image).  The same detection, 1 m beside a track known to 2 m, is applied
    through a wide lens and not through a zoom-8 one, whose pixels the 2 m spread over hundreds of px."""
    cam = PtzCamera("cam", np.array([-15.0, 0.0, 15.0]))
    pan, tilt = cam.look_at(np.array([0.0, 0.0, 0.85]))
    person = np.array([[0.0, 1.0, 0.85]])
    applied = {}
    for zoom, clutter in ((1.0, 1.0), (8.0, 1.0), (8.0, 0.0)):
        cfg = TrackerConfig(seed=0, clutter_per_frame=clutter, birth_ground_plane=False,
                            birth_triangulation=False)
        tr = Tracker([cam], cfg, datum=DATUM)
        _loose_track(tr, [0.0, 0.0, 0.85])
        uv, _ = cam.project(person, pan, tilt, zoom)
        assert cam.in_frustum(person, pan, tilt, zoom)[0]
        tr.add_camera_frame(CameraFrame("cam", 0.0, float(pan), float(tilt), zoom, uv, np.eye(2)[None] * 4.0))
        applied[(zoom, clutter)] = tr.stats["camera_updates"] == 1
        assert applied[(zoom, clutter)] == (abs(tr.state.X[0, 1] - 1.0) < 0.1)
    assert applied == {(1.0, 1.0): True, (8.0, 1.0): False, (8.0, 0.0): True}


def test_track_beside_the_camera_takes_none_of_its_detections():
    """A loose track straddling the camera's plane (1 m in front of it, 2 m sigma) cannot be projected:
    its linearised pixel spread would gate every detection of the frame.  It takes none of them unless it
    is min_depth_sigmas depth sigmas in front of the camera."""
    cam = PtzCamera("cam", np.array([0.0, 0.0, 2.0]))
    far = np.array([[30.0, 0.0, 0.85]])
    pan, tilt = cam.look_at(far[0])
    for k, updates in ((3.0, 0), (0.0, 1)):
        cfg = TrackerConfig(seed=0, min_depth_sigmas=k, clutter_per_frame=0.0, birth_ground_plane=False,
                            birth_triangulation=False)
        tr = Tracker([cam], cfg, datum=DATUM)
        _loose_track(tr, [1.0, 0.5, 0.85])
        uv, _ = cam.project(far, pan, tilt, 1.0)
        tr.add_camera_frame(CameraFrame("cam", 0.0, float(pan), float(tilt), 1.0, uv, np.eye(2)[None] * 4.0))
        assert tr.stats["camera_updates"] == updates


def test_swapped_units_exchange_their_tracks():
    """Two units 3 m apart whose bindings were swapped (say while their carriers walked close together),
    each track held on its person by the cameras: neither fix leaves the other's gate, so the one-sided
    takeover never repairs it; the exchanged pairing, clearly likelier over a few fixes, is taken."""
    for margin, repaired in ((6.0, True), (float("inf"), False)):
        tr = Tracker([], TrackerConfig(seed=0, gps_swap_margin=margin), datum=DATUM)
        for k in range(5):
            tr.add_gps_fix(_fix("u1", float(k), [0.0, 0.0, 0.85]))
            tr.add_gps_fix(_fix("u2", k + 0.5, [3.0, 0.0, 0.85]))
        a, b = tr.state.units.track_of["u1"], tr.state.units.track_of["u2"]
        assert a != b
        tr.state.units.track_of["u1"], tr.state.units.track_of["u2"] = b, a
        for k in range(5, 12):
            for i in range(2):  # the cameras hold each track on its person
                tr.state.X[i] = [3.0 * i, 0.0, 0.85, 0.0, 0.0, 0.0]
                tr.state.P[i] = np.eye(6) * 0.01**2
            tr.add_gps_fix(_fix("u1", float(k), [0.0, 0.0, 0.85]))
            tr.add_gps_fix(_fix("u2", k + 0.5, [3.0, 0.0, 0.85]))
        bound = tr.state.units.track_of
        assert (bound["u1"], bound["u2"]) == ((a, b) if repaired else (b, a))
        assert tr.stats["gps_swapped"] == int(repaired)


def _one_pairing(dof: float, offset_px: float) -> tuple[Tracker, np.ndarray, float]:
    """A track (5 cm sigma) 20 m in front of a camera and one detection offset_px beside its prediction;
    returns the tracker after the frame, the track's position before it and the innovation's d2."""
    cam = PtzCamera("cam", np.array([-20.0, 0.0, 2.0]))
    pan, tilt = cam.look_at(np.array([0.0, 0.0, 0.85]))
    cfg = TrackerConfig(seed=0, camera_noise_dof=dof, birth_ground_plane=False, birth_triangulation=False)
    tr = Tracker([cam], cfg, datum=DATUM)
    _confirmed_track(tr, [0.0, 0.0, 0.85], np.eye(3) * 0.05**2)
    uv, _, J = cam.project_with_jacobian(tr.state.X[:1, :3], pan, tilt, 1.0)
    R = np.eye(2) * 4.0
    S = J[0] @ tr.state.P[0, :3, :3] @ J[0].T + R
    z = uv + np.array([[offset_px, 0.0]])
    d2 = float((z - uv)[0] @ np.linalg.solve(S, (z - uv)[0]))
    before = tr.state.X[0, :3].copy()
    tr.add_camera_frame(CameraFrame("cam", 0.0, float(pan), float(tilt), 1.0, z, R[None]))
    assert tr.stats["camera_updates"] == 1
    return tr, before, d2


def test_student_t_pixel_noise_downweights_far_pairings():
    """With Student-t pixel noise (camera_noise_dof nu) a pairing far out in the gate updates with R scaled by
    (nu + d2) / (nu + 2): it pulls the track less than a Gaussian update (a far-off detection inside a crowd
    is often someone else's); a pairing near the prediction (d2 <= 2) updates exactly as before."""
    for offset, far in ((1.0, False), (6.0, True)):
        g, before, d2 = _one_pairing(float("inf"), offset)
        t, _, _ = _one_pairing(1.0, offset)
        assert (d2 > 2.0) == far and d2 < 11.8  # inside the 99.73% gate either way
        shift_g = np.linalg.norm(g.state.X[0, :3] - before)
        shift_t = np.linalg.norm(t.state.X[0, :3] - before)
        if far:
            assert shift_t < 0.7 * shift_g
            assert t.stats["camera_downweighted"] == 1
            # the posterior is less certain than the Gaussian one (R inflated), never more
            assert np.trace(t.state.P[0, :3, :3]) > np.trace(g.state.P[0, :3, :3])
        else:
            assert shift_t == pytest.approx(shift_g, rel=1e-12)
            assert t.stats["camera_downweighted"] == 0
