"""WGS-84 geodetic <-> local ENU (east, north, up) about a datum, vectorised.

GPS measurements (Ilie & Welch 2012, section 3.1.2: "h transforms (latitude, longitude, altitude)
into a local 3D coordinate system") go geodetic -> ECEF -> ENU with the exact ellipsoid, so there is
no flat-earth error; the inverse uses Bowring's closed form with two refinement iterations
(sub-millimetre at any altitude a person can reach).

datum: (lat_deg, lon_deg, alt_m) of the map origin.  Arrays broadcast together.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Datum = Sequence[float] | NDArray[np.float64]  # (lat_deg, lon_deg, alt_m)

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_EP2 = WGS84_E2 / (1.0 - WGS84_E2)


def geodetic_to_ecef(lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike) -> np.ndarray:
    """Geodetic (deg, deg, m) -> ECEF (..., 3), m."""
    lat = np.radians(np.asarray(lat_deg, dtype=float))
    lon = np.radians(np.asarray(lon_deg, dtype=float))
    h = np.asarray(alt_m, dtype=float)
    s, c = np.sin(lat), np.cos(lat)
    N = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * s * s)
    x = (N + h) * c * np.cos(lon)
    y = (N + h) * c * np.sin(lon)
    z = (N * (1.0 - WGS84_E2) + h) * s
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(ecef_m: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ECEF (..., 3) -> (lat_deg, lon_deg, alt_m), each (...)."""
    e = np.asarray(ecef_m, dtype=float)
    x, y, z = e[..., 0], e[..., 1], e[..., 2]
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    # Bowring's initial value, then Newton-like refinement of the latitude
    theta = np.arctan2(z * WGS84_A_M, p * WGS84_B_M)
    lat = np.arctan2(
        z + WGS84_EP2 * WGS84_B_M * np.sin(theta) ** 3, p - WGS84_E2 * WGS84_A_M * np.cos(theta) ** 3
    )
    for _ in range(2):
        s = np.sin(lat)
        N = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * s * s)
        h = np.where(np.abs(np.cos(lat)) > 1e-9, p / np.cos(lat) - N, np.abs(z) - WGS84_B_M)
        lat = np.arctan2(z, p * (1.0 - WGS84_E2 * N / (N + h)))
    s = np.sin(lat)
    N = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * s * s)
    h = np.where(np.abs(np.cos(lat)) > 1e-9, p / np.cos(lat) - N, np.abs(z) - WGS84_B_M)
    return np.degrees(lat), np.degrees(lon), h


def _R_enu_ecef(lat0_deg: float, lon0_deg: float) -> np.ndarray:
    """Rotation ECEF -> ENU at the datum (3, 3)."""
    lat, lon = np.radians(lat0_deg), np.radians(lon0_deg)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


def wgs84_to_enu(
    lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike, datum: Datum
) -> np.ndarray:
    """Geodetic -> local ENU about datum (lat_deg, lon_deg, alt_m); returns (..., 3) [e, n, u], m."""
    lat0, lon0, alt0 = (float(v) for v in datum)
    d = geodetic_to_ecef(lat_deg, lon_deg, alt_m) - geodetic_to_ecef(lat0, lon0, alt0)
    return d @ _R_enu_ecef(lat0, lon0).T


def enu_to_wgs84(
    enu_m: ArrayLike, datum: Datum
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local ENU (..., 3) about datum -> (lat_deg, lon_deg, alt_m), each (...)."""
    lat0, lon0, alt0 = (float(v) for v in datum)
    ecef = np.asarray(enu_m, dtype=float) @ _R_enu_ecef(lat0, lon0) + geodetic_to_ecef(lat0, lon0, alt0)
    return ecef_to_geodetic(ecef)


