"""WGS-84 <-> ENU: known values, round trip, vectorisation."""

import numpy as np
import pytest

from ptz_core import geodesy

DATUM = (35.9049, -79.0469, 80.0)  # Chapel Hill


def test_datum_is_origin_and_axes():
    np.testing.assert_allclose(geodesy.wgs84_to_enu(*DATUM, DATUM), 0.0, atol=1e-6)
    # one arc-second of latitude north is ~30.8 m north, not east
    e, n, u = geodesy.wgs84_to_enu(DATUM[0] + 1 / 3600, DATUM[1], DATUM[2], DATUM)
    assert n == pytest.approx(30.83, abs=0.05) and abs(e) < 1e-6 and abs(u) < 1e-3
    e, n, u = geodesy.wgs84_to_enu(DATUM[0], DATUM[1] + 1 / 3600, DATUM[2], DATUM)
    # east arc = N cos(lat) dlon with N the prime-vertical radius of curvature
    s = np.sin(np.radians(DATUM[0]))
    N = geodesy.WGS84_A_M / np.sqrt(1 - geodesy.WGS84_E2 * s * s) + DATUM[2]
    assert e == pytest.approx(N * np.cos(np.radians(DATUM[0])) * np.radians(1 / 3600), rel=1e-6)
    assert abs(n) < 1e-3
    assert geodesy.wgs84_to_enu(*DATUM[:2], DATUM[2] + 10.0, DATUM)[2] == pytest.approx(10.0)


def test_ecef_known_value():
    np.testing.assert_allclose(geodesy.geodetic_to_ecef(0.0, 0.0, 0.0), [6378137.0, 0.0, 0.0])
    np.testing.assert_allclose(geodesy.geodetic_to_ecef(90.0, 0.0, 0.0), [0, 0, 6356752.314245], atol=1e-5)


def test_round_trip_vectorised():
    rng = np.random.default_rng(0)
    enu = rng.uniform(-5000, 5000, size=(1000, 3))
    enu[:, 2] = rng.uniform(-50, 500, size=1000)
    lat, lon, alt = geodesy.enu_to_wgs84(enu, DATUM)
    assert lat.shape == (1000,)
    back = geodesy.wgs84_to_enu(lat, lon, alt, DATUM)
    np.testing.assert_allclose(back, enu, atol=1e-6)
