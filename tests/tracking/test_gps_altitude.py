"""The tracker and real GPS receivers: an altitude that wanders tens of metres (gps_altitude), and
outages of seconds (gps_hold_s).  A GPS-only person walks straight; the fixes are the truth plus white
horizontal noise and a vertical bias that ramps from +7 m to -26 m, as the issue's receiver did."""

import numpy as np
import pytest

from ptz_core import geodesy
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, GpsFix
from ptz_tracking.tracker import STATUS_TENTATIVE, Tracker, TrackerConfig

DATUM = (35.9, -79.0, 80.0)
CENTRE_M = 0.85


def fixes(duration_s=200.0, bias=lambda t: 7.0 - 33.0 * t / 200.0, gaps=(), seed=0, sigma_m=1.0):
    """1 Hz fixes of a person walking east at 1.2 m/s (centre 0.85 m up), stated sigma 1 m / 2.5 m."""
    rng = np.random.default_rng(seed)
    out = []
    for t in np.arange(0.0, duration_s, 1.0):
        if any(a <= t < b for a, b in gaps):
            continue
        truth = np.array([1.2 * t, 5.0, CENTRE_M])
        enu = truth + np.r_[rng.normal(0.0, sigma_m, 2), bias(t) + rng.normal(0.0, 1.0)]
        lat, lon, alt = geodesy.enu_to_wgs84(enu, DATUM)
        cov = np.diag([sigma_m**2, sigma_m**2, 2.5**2])
        out.append(
            GpsFix(
                "rx",
                float(t),
                float(lat),
                float(lon),
                float(alt),
                cov,
                COVARIANCE_TYPE_DIAGONAL_KNOWN,
                0,
                "walker",
            )
        )
    return out


def track(stream, **config):
    """Feed the fixes; (ids of the non-tentative tracks seen at each fix, tracker, final z)."""
    tr = Tracker([], TrackerConfig(seed=0, **config), datum=DATUM)
    seen = []
    for f in stream:
        assert tr.add_gps_fix(f) is None
        tr.advance_to(f.t_s)
        seen += [t.id for t in tr.tracks() if t.status != STATUS_TENTATIVE]
    return seen, tr


def test_3d_track_follows_the_receivers_altitude():
    """The former behaviour (gps_altitude 3d): the track's z follows the receiver's wandering altitude
    (tens of metres below the person: its 3D position is wrong by as much), since the altitude is taken
    as reported."""
    _, tr = track(fixes(), gps_altitude="3d")
    (t,) = tr.tracks()
    assert t.position_m[2] < CENTRE_M - 10.0


@pytest.mark.parametrize("mode", ["ground", "horizontal"])
def test_horizontal_gate_keeps_one_track_through_the_drift(mode):
    seen, tr = track(fixes(), gps_altitude=mode)
    assert len(set(seen)) == 1 and tr.stats["births"] == 1 and tr.stats["gps_updates"] == 199
    (t,) = tr.tracks()
    assert abs(t.position_m[0] - 1.2 * 199) < 1.5 and abs(t.position_m[1] - 5.0) < 1.5
    # z stays on the person, not on the receiver's -26 m
    assert abs(t.position_m[2] - CENTRE_M) < 0.2


def test_ground_prior_holds_z_and_its_sigma():
    """gps_altitude ground: the ground-plane prior keeps a GPS-only track's z sigma at the centre-height
    spread (not below: it is one piece of knowledge, not one per fix); horizontal leaves z a random walk
    whose sigma grows with time."""
    _, ground = track(fixes(), gps_altitude="ground")
    _, horiz = track(fixes(), gps_altitude="horizontal")
    sz_ground = np.sqrt(ground.tracks()[0].covariance[2, 2])
    sz_horiz = np.sqrt(horiz.tracks()[0].covariance[2, 2])
    sigma_h = TrackerConfig().center_height_sigma_m
    assert sz_ground == pytest.approx(sigma_h, rel=0.05) and sz_horiz > 2 * sigma_h
    assert abs(ground.tracks()[0].position_m[2] - CENTRE_M) < 0.05


def test_ground_prior_leaves_a_better_known_z_alone():
    """A z the cameras know better than the prior (variance below its) is not pulled by it."""
    from ptz_tracking.gps_binding import ground_prior_update
    from ptz_tracking.track_store import TrackState

    st = TrackState.empty(6, DATUM)
    tr = Tracker([], TrackerConfig(seed=0), datum=DATUM)
    x = tr.model.initial_state(np.array([0.0, 0.0, 1.1]))
    for pzz, expect_sigma in ((0.01**2, 0.01), (2.0**2, 0.15)):
        P = tr.model.initial_covariance(np.diag([1.0, 1.0, pzz]))
        st.X, st.P = x[None].copy(), P[None].copy()
        ground_prior_update(st, 0, CENTRE_M, 0.15)
        assert np.sqrt(st.P[0, 2, 2]) == pytest.approx(expect_sigma)
        if expect_sigma < 0.15:
            assert st.X[0, 2] == 1.1
        else:  # pulled toward the prior by the gain (P - sigma^2) / P
            assert st.X[0, 2] == pytest.approx(1.1 + (CENTRE_M - 1.1) * (4.0 - 0.0225) / 4.0)


def test_a_vertical_excursion_does_not_break_a_good_horizontal_track():
    """One multipath fix 60 m too low: the 3D gate refuses it (a second track is born); gated
    horizontally it is a good fix."""

    def bias(t):
        return -60.0 if t == 50.0 else 0.0

    _, tr3 = track(fixes(100.0, bias=bias), gps_altitude="3d")
    assert tr3.stats["births"] == 2
    seen, tr = track(fixes(100.0, bias=bias), gps_altitude="ground")
    assert tr.stats["births"] == 1 and len(set(seen)) == 1


@pytest.mark.parametrize("hold_s, ids", [(3.0, 2), (30.0, 1)])
def test_a_gps_track_outlives_an_outage_of_its_receiver(hold_s, ids):
    """An outage of 15 s: with gps_hold_s 30 s the unit's track coasts through it (deleted neither for
    the silence nor for its growing sigma) and the next fix updates it; with 3 s it is gone and a new id
    starts."""
    seen, tr = track(
        fixes(100.0, bias=lambda t: 0.0, gaps=[(40.0, 55.0)]), gps_altitude="ground", gps_hold_s=hold_s
    )
    assert len(set(seen)) == ids
    assert tr.n_tracks == 1


def test_a_gps_track_is_deleted_after_its_hold():
    """The hold ends: a receiver silent for longer than gps_hold_s loses its track (and coasts before)."""
    tr = Tracker([], TrackerConfig(seed=0, gps_altitude="ground", gps_hold_s=20.0), datum=DATUM)
    for f in fixes(30.0, bias=lambda t: 0.0):
        tr.add_gps_fix(f)
    for t in np.arange(30.0, 60.0, 0.5):
        tr.advance_to(float(t))
        if t < 49.0:
            assert tr.n_tracks == 1 and (t < 31.0 or tr.tracks()[0].status != 1)
    assert tr.n_tracks == 0
