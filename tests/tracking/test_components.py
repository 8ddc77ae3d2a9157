"""The tracker's components on their own: track store, ids, replay, camera association, initiation, GPS
binding and track management (the composed Tracker is tested in test_tracker_core / test_association)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
import pytest

from ptz_core import geodesy
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.camera_association import CameraAssociator, CameraUpdater
from ptz_tracking.gps_binding import GpsBinder, gps_measurement
from ptz_tracking.initiation import Initiator
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix
from ptz_tracking.replay import OutOfOrderReplay
from ptz_tracking.synthetic import DATUM
from ptz_tracking.track_management import TrackManager
from ptz_tracking.track_store import TrackIds, TrackMeta, TrackState
from ptz_tracking.tracker_config import STATUS_COASTING, STATUS_CONFIRMED, STATUS_TENTATIVE, TrackerConfig

MODEL = MotionModel("PV", q=[1.0, 1.0, 0.001])
CENTRE = np.array([0.0, 0.0, 0.85])


def _state_with(positions: list[list[float]], sigma_m: float = 0.1, status: int = STATUS_CONFIRMED,
                units: list[str | None] | None = None) -> TrackState:
    """A state at t = 0 with one still track per position (ids t0, t1, ...), optionally bound to units."""
    st = TrackState.empty(MODEL.state_dim, DATUM)
    for k, p in enumerate(positions):
        x = MODEL.initial_state(np.array(p, dtype=float))
        P = MODEL.initial_covariance(np.eye(3) * sigma_m**2, velocity_sigma_m_s=0.1)
        st.append(x, P, TrackMeta(f"t{k}", 0.0, status, [True], 1, 0.0))
        if units is not None and units[k] is not None:
            st.units.track_of[units[k]] = f"t{k}"
    st.t_s = 0.0
    return st


# ------------------------------------------------------------------ track store and ids
def test_state_copy_is_independent_and_restore_keeps_the_snapshot_usable():
    st = _state_with([[0.0, 0.0, 0.85], [3.0, 0.0, 0.85]], units=["u1", None])
    st.units.scores["u1"] = {"t0": 1.0}
    snap = st.copy()
    st.X[0, 0] = 9.0
    st.meta[0].history.append(False)
    st.units.scores["u1"]["t0"] = 5.0
    st.t_s = 4.0
    assert snap.X[0, 0] == 0.0 and snap.meta[0].history == [True] and snap.units.scores["u1"]["t0"] == 1.0
    st.restore(snap)
    assert st.t_s == 0.0 and st.X[0, 0] == 0.0 and st.units.scores == {"u1": {"t0": 1.0}}
    st.X[1, 0] = 7.0  # the restored state is a copy: the snapshot stays as it was
    assert snap.X[1, 0] == 3.0


def test_delete_removes_rows_and_the_gps_bindings_of_gone_tracks():
    st = _state_with([[0.0, 0.0, 0.85], [3.0, 0.0, 0.85], [6.0, 0.0, 0.85]], units=["u1", "u2", None])
    st.units.scores = {"u1": {"t0": 1.0, "t1": 2.0}, "u2": {"t1": 0.5}}
    assert st.delete(np.array([False, True, False])) == 1
    assert st.ids() == ["t0", "t2"] and st.X.shape[0] == st.P.shape[0] == 2
    assert st.X[1, 0] == 6.0
    assert st.units.track_of == {"u1": "t0"} and st.units.scores == {"u1": {"t0": 1.0}, "u2": {}}


def test_ids_are_uuids_repeated_per_birth_key_and_reproducible_with_a_seed():
    a, b = TrackIds(3), TrackIds(3)
    first = a.issue(("gp", "cam1", 0.1, 0), 0.1)
    assert len(first) == 36 and first == b.issue(("gp", "cam1", 0.1, 0), 0.1)
    assert a.issue(("gp", "cam1", 0.1, 0), 0.1) == first  # the same birth again (a replay)
    second = a.issue(("gp", "cam1", 0.2, 0), 0.2)
    assert second != first
    a.rename(second, first)
    assert a.issue(("gp", "cam1", 0.2, 0), 0.2) == first
    assert TrackIds(4).issue(("gp", "cam1", 0.1, 0), 0.1) != first


# ------------------------------------------------------------------ out-of-order replay
@dataclass
class _Stamped:
    t_s: float


def _log_in(state: TrackState, meas: _Stamped) -> None:
    """A toy measurement step whose result depends on the order: it appends the stamp as a track."""
    state.t_s = max(state.t_s, meas.t_s)
    n = MODEL.state_dim
    state.append(np.full(n, meas.t_s), np.eye(n), TrackMeta(str(meas.t_s), meas.t_s))


@pytest.mark.parametrize("order", [[0, 1, 2, 3, 4, 5], [0, 2, 1, 3, 5, 4], [1, 0, 3, 2, 5, 4]])
def test_replay_applies_in_time_order_whatever_the_arrival_order(order):
    cfg = TrackerConfig(max_lag_s=1.0, snapshot_period_s=0.1)
    stamps = [0.0, 0.15, 0.3, 0.45, 0.6, 0.75]
    st = TrackState.empty(MODEL.state_dim, None)
    stats: Counter = Counter()
    rp = OutOfOrderReplay(cfg, st, TrackIds(0), stats)
    for i in order:
        rp.submit(st, stamps[i], _Stamped(stamps[i]), _log_in)
    assert st.X[:, 0].tolist() == stamps
    assert stats["replays"] == sum(order[k] < max(order[:k], default=-1) for k in range(len(order)))


def test_replay_forgets_what_is_older_than_the_lag():
    cfg = TrackerConfig(max_lag_s=0.2, snapshot_period_s=0.05)
    st = TrackState.empty(MODEL.state_dim, None)
    rp = OutOfOrderReplay(cfg, st, TrackIds(0), Counter())
    for k in range(40):
        rp.submit(st, 0.1 * k, _Stamped(0.1 * k), _log_in)
    assert len(rp) <= 4  # bounded by the lag, not by the run
    rp.submit(st, 3.75, _Stamped(3.75), _log_in)  # within the lag: still in order
    assert st.X[-4:, 0].tolist() == [0.1 * 37, 3.75, 0.1 * 38, 0.1 * 39]


# ------------------------------------------------------------------ camera association and update
CAM = PtzCamera("cam", np.array([-20.0, 0.0, 2.0]))
PAN, TILT = CAM.look_at(CENTRE)


def _frame(points_m: np.ndarray, offset_px: float = 0.0) -> CameraFrame:
    uv, _ = CAM.project(points_m, PAN, TILT, 1.0)
    uv = uv + np.array([offset_px, 0.0])
    R = np.repeat(np.eye(2)[None] * 4.0, len(uv), axis=0)
    return CameraFrame("cam", 0.0, float(PAN), float(TILT), 1.0, uv, R)


def _associate(st: TrackState, fr: CameraFrame, **cfg):
    stats: Counter = Counter()
    a = CameraAssociator(TrackerConfig(**cfg), MODEL, stats)
    Z, R = np.asarray(fr.uv_px, dtype=float), np.asarray(fr.cov_px2, dtype=float)
    return a.associate(st, fr, CAM, Z, R), stats


def test_gnn_pairs_each_track_with_its_detection():
    st = _state_with([[0.0, -2.0, 0.85], [0.0, 2.0, 0.85]])
    fr = _frame(np.array([[0.0, 2.0, 0.85], [0.0, -2.0, 0.85], [0.0, 0.0, 5.0]]))  # reversed, plus one far
    a, _ = _associate(st, fr)
    assert a.inside.tolist() == [True, True]
    assert dict(zip(a.pairs.tracks.tolist(), a.pairs.dets.tolist(), strict=True)) == {0: 1, 1: 0}
    assert a.explained.tolist() == [True, True, False]  # the far detection may start a track
    opp, hit, gts = a.opportunities(["p2", "p1", ""])
    assert opp.tolist() == [0, 1] and hit.all() and gts == ["p1", "p2"]


def test_a_detection_between_two_close_tracks_is_not_committed():
    st = _state_with([[0.0, -0.15, 0.85], [0.0, 0.15, 0.85]], sigma_m=0.3)
    a, stats = _associate(st, _frame(CENTRE[None]))
    assert a.hit_tracks.size == 1 and a.pairs.tracks.size == 0  # a hit (M of N) but no update
    assert stats["camera_ambiguous"] == 1
    a, _ = _associate(st, _frame(CENTRE[None]), ambiguity_likelihood_ratio=1.0)  # delayed commitment off
    assert a.pairs.tracks.size == 1


def test_student_t_update_pulls_less_than_gaussian_far_out_in_the_gate():
    shifts = {}
    for nu in (1.0, float("inf")):
        st = _state_with([CENTRE.tolist()], sigma_m=0.05)
        fr = _frame(CENTRE[None], offset_px=6.0)
        a, _ = _associate(st, fr, camera_noise_dof=nu)
        stats: Counter = Counter()
        CameraUpdater(TrackerConfig(camera_noise_dof=nu), stats).update(
            st, a.pairs, np.asarray(fr.uv_px), np.asarray(fr.cov_px2), 0.0)
        assert stats["camera_updates"] == 1 and st.meta[0].camera_update_s == 0.0
        shifts[nu] = np.linalg.norm(st.X[0, :3] - CENTRE)
    assert 0.0 < shifts[1.0] < 0.7 * shifts[float("inf")]


# ------------------------------------------------------------------ initiation
def _initiator(cams: list[PtzCamera], **cfg) -> tuple[Initiator, Counter]:
    stats: Counter = Counter()
    return Initiator(TrackerConfig(**cfg), MODEL, {c.camera_id: c for c in cams}, TrackIds(0), stats), stats


def test_two_cameras_triangulate_a_pending_detection():
    a, b = PtzCamera("a", np.array([-20.0, 0.0, 6.0])), PtzCamera("b", np.array([0.0, -20.0, 6.0]))
    person = np.array([1.0, 2.0, 1.6])  # well above the centre height: only triangulation gets z
    ini, stats = _initiator([a, b], birth_ground_plane=False)
    st = TrackState.empty(MODEL.state_dim, DATUM)
    for k, cam in enumerate((a, b)):
        pan, tilt = cam.look_at(person)
        uv, _ = cam.project(person[None], pan, tilt, 1.0)
        fr = CameraFrame(cam.camera_id, 0.01 * k, float(pan), float(tilt), 1.0, uv, np.eye(2)[None] * 1.0)
        ini.from_detections(st, fr, cam, np.array([0]), uv, np.eye(2)[None] * 1.0)
        assert st.n == k and len(st.pending) == 1 - k  # the first ray waits, the second meets it
    assert stats["births_triangulation"] == 1 and st.meta[0].updated_by == {"a": 0.0, "b": 0.01}
    # the centre-height prior pulls z down a little, within its sigma
    assert np.linalg.norm(st.X[0, :2] - person[:2]) < 0.1 and 0.85 < st.X[0, 2] < 1.6
    assert st.merge_pending and st.meta[0].status == STATUS_TENTATIVE


def test_gps_birth_fuses_the_altitude_with_the_centre_height_prior():
    ini, stats = _initiator([], gps_birth_confirm_hits=2)
    st = TrackState.empty(MODEL.state_dim, DATUM)
    fix = GpsFix("u1", 0.0, 0.0, 0.0, 0.0, np.eye(3), COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, "p1")
    m = ini.from_gps(st, fix, np.array([1.0, 2.0, 3.0]), np.diag([1.0, 1.0, 4.0]), has_alt=True)
    vh = TrackerConfig().center_height_sigma_m ** 2
    assert st.X[0, 2] == pytest.approx((3.0 * vh + 0.85 * 4.0) / (vh + 4.0))
    assert st.P[0, 2, 2] == pytest.approx(vh * 4.0 / (vh + 4.0))
    assert m.gps_born and m.status == STATUS_TENTATIVE and stats["births_gps"] == 1


# ------------------------------------------------------------------ GPS binding
def _fix(unit: str, t_s: float, enu: list[float]) -> GpsFix:
    lat, lon, alt = geodesy.enu_to_wgs84(np.asarray(enu, dtype=float), DATUM)
    return GpsFix(unit, t_s, float(lat), float(lon), float(alt), np.eye(3), COVARIANCE_TYPE_DIAGONAL_KNOWN, 0,
                  "")


def test_gps_unit_keeps_its_track_and_a_newcomer_cannot_take_it():
    cfg = TrackerConfig(gps_takeover_min_fixes=3)
    stats: Counter = Counter()
    binder = GpsBinder(cfg, stats)
    st = _state_with([CENTRE.tolist(), [10.0, 0.0, 0.85]], sigma_m=0.5)

    def fix(unit: str, t_s: float, x_m: float) -> int | None:
        return binder.associate(st, unit, gps_measurement(_fix(unit, t_s, [x_m, 0.0, 0.85]), st, cfg, MODEL))

    assert fix("u1", 0.0, 0.1) == 0 and st.units.track_of == {"u1": "t0"}
    # u2's first fixes land on u1's track while u1 still fits it: u2 gets nothing (it would start its own)
    assert [fix("u2", k, 0.0) for k in range(3)] == [None] * 3
    assert st.units.track_of == {"u1": "t0"} and stats["gps_taken_over"] == 0
    # u1's carrier walks off: its fix outside the gate but inside the own track's looser one keeps the binding
    # and records that it left; then the seasoned u2 takes the track over
    assert fix("u1", 3.0, 7.0) == 0 and st.units.fit["u1"] >= binder.gate2[3]
    assert fix("u2", 4.0, 0.0) == 0
    assert st.units.track_of == {"u2": "t0"} and stats["gps_taken_over"] == 1


def test_gps_measurement_sets_the_datum_and_drops_a_missing_altitude():
    st = TrackState.empty(MODEL.state_dim, None)
    fix = GpsFix("u1", 0.0, 35.0, -79.0, float("nan"), np.eye(3) * 4.0, COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, "")
    gm = gps_measurement(fix, st, TrackerConfig(), MODEL)
    assert st.datum == (35.0, -79.0, 0.0)
    assert not gm.has_alt and gm.z.shape == (2,) and gm.H.shape == (2, MODEL.state_dim)
    np.testing.assert_allclose(gm.z, 0.0, atol=1e-9)


# ------------------------------------------------------------------ track management
def _manager(**cfg) -> tuple[TrackManager, Counter]:
    stats: Counter = Counter()
    return TrackManager(TrackerConfig(**cfg), MODEL, {"cam": CAM}, stats), stats


def test_m_of_n_confirms_or_deletes_a_tentative_track():
    mgr, stats = _manager(confirm_hits=3, confirm_window=5)
    st = _state_with([CENTRE.tolist(), [5.0, 0.0, 0.85]], status=STATUS_TENTATIVE)
    both = np.array([0, 1])
    mgr.record(st, both, np.array([True, False]), 0.1, "cam")
    mgr.record(st, both, np.array([True, False]), 0.2, "cam")
    assert [m.status for m in st.meta] == [STATUS_CONFIRMED, STATUS_TENTATIVE]  # [T, T, T]: 3 of 3
    mgr.record(st, both, np.array([False, False]), 0.3, "cam")
    mgr.record(st, both, np.array([False, False]), 0.4, "cam")  # t1 can no longer reach 3 of 5
    assert st.ids() == ["t0"] and stats["deleted"] == 1


def test_advance_predicts_coasts_and_deletes_silent_tracks():
    mgr, stats = _manager(coast_after_s=0.5, delete_after_s=2.0)
    st = _state_with([CENTRE.tolist(), [5.0, 0.0, 0.85]])
    st.X[0, 3] = 1.0  # 1 m/s in x
    st.meta[1].last_update_s = -1.9
    mgr.advance(st, 1.0)
    assert st.t_s == 1.0 and st.X[0, 0] == pytest.approx(1.0)
    assert st.ids() == ["t0"] and st.meta[0].status == STATUS_COASTING and stats["deleted"] == 1
    fresh = TrackMeta("x", 0.0, STATUS_CONFIRMED, [True], 1, last_update_s=1.0)
    assert mgr.existence(st.meta[0], 1.0) < mgr.existence(fresh, 1.0)  # silence lowers it


def test_a_tentative_duplicate_merges_into_the_confirmed_track_and_two_units_never_merge():
    mgr, stats = _manager()
    st = _state_with([CENTRE.tolist(), [0.05, 0.0, 0.85]], units=["u1", None])
    st.meta[1].status = STATUS_TENTATIVE
    mgr.merge_duplicates(st)
    assert st.ids() == ["t0"] and stats["merged"] == 1 and st.units.track_of == {"u1": "t0"}
    mgr, stats = _manager()
    st = _state_with([CENTRE.tolist(), [0.05, 0.0, 0.85]], units=["u1", "u2"])
    mgr.merge_duplicates(st)
    assert st.n == 2 and stats["merged"] == 0
