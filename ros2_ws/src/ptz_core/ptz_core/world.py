"""ROS-free ground truth stepping and GPS fix simulation of a scenario (used by the world node and by
in-process evaluation loops).

GPS (Ilie & Welch 2012 section 3.1.2: the GPS measurement is a geodetic point turned into local ENU by
a linear transform): each simulated unit reports its carrier's reference point (centre) every
1 / rate_hz s while the carrier is present, with independent Gaussian noise (horizontal noise_std_m per
axis, vertical vertical_noise_std_m), drops a fix with probability dropout_prob, and adds the error
processes its scenario entry asks for (ptz_core.gps: wandering bias, multipath, outages, a wrong
reported covariance). A recorded unit replays its track's fixes at their times (every scenario period
again when the world loops). Fixes are converted to WGS-84 about the scenario's datum; the covariance
is reported in ENU (as NavSatFix, REP-145, expects).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ptz_core import geodesy, surrogate
from ptz_core.camera import FloatArray
from ptz_core.gps import COVARIANCE_TYPE_DIAGONAL_KNOWN, GpsErrorProcess, RecordedTrack, error_rng
from ptz_core.measurement import centre_in_view_and_visibility_many
from ptz_core.scenario import Scenario


@dataclass
class GroundTruth:
    """All present targets at one time."""

    t_s: float
    ids: list[str]
    positions_m: FloatArray  # (M, 3) centres
    velocities_m_s: FloatArray  # (M, 3)
    heights_m: FloatArray  # (M,)


@dataclass
class GpsFix:
    """One simulated (or replayed) GPS fix; target_id "" for a recorded unit that stands alone."""

    unit_id: str
    target_id: str
    t_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    enu_m: FloatArray  # (3,) the noisy position in the map frame
    covariance_enu_m2: FloatArray  # (3, 3)
    covariance_type: int = COVARIANCE_TYPE_DIAGONAL_KNOWN  # NavSatFix position_covariance_type


class GpsSimulator:
    """Emits the fixes of every GPS unit of a scenario in time order (deterministic for a seed).

    loop: a recorded unit's track repeats every scenario duration (the world's loop)."""

    def __init__(self, scenario: Scenario, seed: int = 0, loop: bool = False) -> None:
        self.scenario = scenario
        self.loop = loop
        self.units = list(scenario.gps_units)
        self._rngs = [np.random.default_rng([int(seed), 7, k]) for k in range(len(self.units))]
        self._errors = [GpsErrorProcess(u.errors, u.noise_std_m, u.vertical_noise_std_m, error_rng(seed, k))
                        for k, u in enumerate(self.units)]
        # (the loader refuses GPS units on a site without a datum)
        self._recorded_enu = [None if u.recorded is None or scenario.datum is None
                              else u.recorded.enu_m(scenario.datum) for u in self.units]
        self._next_k = [0] * len(self.units)
        self.dropped = 0

    def reset(self) -> None:
        self._next_k = [0] * len(self.units)

    def next_fix_time_s(self, unit_index: int) -> float:
        """Elapsed time of the unit's next fix (inf once a recorded track ended, unless the world loops)."""
        unit, k = self.units[unit_index], self._next_k[unit_index]
        rec = unit.recorded
        if rec is None:
            return k / unit.rate_hz
        cycle, j = divmod(k, len(rec))
        if cycle and not self.loop:
            return math.inf
        return cycle * self.scenario.duration_s + float(rec.t_s[j])

    def fix_times_until(self, unit_index: int, t_s: float) -> FloatArray:
        """Elapsed times of a recorded unit's fixes up to t_s (inclusive), without consuming them."""
        rec = self.units[unit_index].recorded
        if rec is None:
            raise ValueError(f"GPS unit {self.units[unit_index].id} is simulated: its fixes are on its grid")
        n_cycles = int(t_s // self.scenario.duration_s) + 1 if self.loop else 1
        times = (np.arange(n_cycles)[:, None] * self.scenario.duration_s + rec.t_s[None, :]).ravel()
        return times[times <= t_s]

    def fixes_until(self, t_s: float, time_map: Callable[[float], float] | None = None) -> list[GpsFix]:
        """All fixes due at times <= t_s since the last call, sorted by time.

        time_map: elapsed time -> scenario time (World.scenario_time_s when looping); identity if None.
        """
        out: list[GpsFix] = []
        for k, unit in enumerate(self.units):
            rng = self._rngs[k]
            while self.next_fix_time_s(k) <= t_s:
                tf = self.next_fix_time_s(k)
                j = self._next_k[k]
                self._next_k[k] += 1
                if unit.recorded is not None:
                    out.append(self._recorded_fix(k, j % len(unit.recorded), tf))
                    continue
                fix = self._fix(k, tf, tf if time_map is None else time_map(tf), rng)
                if fix is not None:
                    out.append(fix)
        out.sort(key=lambda f: f.t_s)
        return out

    def _fix(self, k: int, t_s: float, scenario_t_s: float, rng: np.random.Generator) -> GpsFix | None:
        unit = self.units[k]
        state = self.scenario.target_state(unit.target_id, scenario_t_s)
        # draw the random numbers first so that presence does not shift the stream of other fixes
        drop = rng.random() < unit.dropout_prob
        noise = rng.standard_normal(3) * [unit.noise_std_m, unit.noise_std_m, unit.vertical_noise_std_m]
        err = self._errors[k].at(t_s)
        if state is None:
            return None
        if drop or err.outage:
            self.dropped += 1
            return None
        enu = state[0] + noise + err.offset_m
        assert self.scenario.datum is not None  # the loader refuses GPS units on a site without one
        lat, lon, alt = geodesy.enu_to_wgs84(enu, self.scenario.datum)
        return GpsFix(unit.id, unit.target_id, t_s, float(lat), float(lon), float(alt), enu,
                      err.reported_cov_m2)

    def _recorded_fix(self, k: int, j: int, t_s: float) -> GpsFix:
        """Fix j of recorded unit k, at elapsed time t_s."""
        unit = self.units[k]
        rec = unit.recorded
        enu = self._recorded_enu[k]
        assert rec is not None and enu is not None
        return GpsFix(unit.id, unit.target_id, t_s, float(rec.lat_deg[j]), float(rec.lon_deg[j]),
                      float(rec.alt_m[j]), enu[j].copy(), rec.cov_enu_m2[j].copy(),
                      int(rec.covariance_type[j]))


def recorded_track(fixes: list[GpsFix], source: str = "simulated") -> RecordedTrack:
    """One unit's fixes (time order) as the recorded track a replaying unit reads (ptz_core.gps
    write_track_csv writes it): e.g. a simulated drifting receiver, to replay as if recorded."""
    return RecordedTrack(source, np.array([f.t_s for f in fixes], dtype=float),
                         np.array([f.lat_deg for f in fixes], dtype=float),
                         np.array([f.lon_deg for f in fixes], dtype=float),
                         np.array([f.alt_m for f in fixes], dtype=float),
                         np.array([f.covariance_enu_m2 for f in fixes], dtype=float).reshape(-1, 3, 3),
                         np.array([f.covariance_type for f in fixes], dtype=int))


class World:
    """Ground truth of a scenario at any time, plus which cameras see which target."""

    def __init__(self, scenario: Scenario, seed: int = 0, loop: bool = False) -> None:
        self.scenario = scenario
        self.loop = loop
        self.gps = GpsSimulator(scenario, seed, loop)
        self._last_truth: GroundTruth | None = None

    def scenario_time_s(self, t_s: float) -> float:
        """Scenario time of elapsed time t_s (wraps when looping)."""
        if self.loop and t_s >= self.scenario.duration_s:
            return float(t_s % self.scenario.duration_s)
        return float(t_s)

    def ground_truth(self, t_s: float) -> GroundTruth:
        """All present targets at elapsed time t_s. The last sample is kept: asking again for the same
        time returns the same object (treat it as read-only)."""
        last = self._last_truth
        if last is not None and last.t_s == t_s:
            return last
        ts = self.scenario_time_s(t_s)
        ids, pos, vel, h = self.scenario.target_states_with_heights(ts)
        self._last_truth = GroundTruth(t_s, ids, pos, vel, h)
        return self._last_truth

    def visible_from(
        self,
        truth: GroundTruth,
        camera_settings: dict[str, tuple[float, float, float]],
        threshold: float = surrogate.DEFAULT_OCCLUSION_THRESHOLD,
    ) -> list[list[str]]:
        """For each target (M), the ids of cameras whose frustum holds its centre with surrogate
        visibility >= threshold at the given settings (camera id -> (pan, tilt, zoom))."""
        out: list[list[str]] = [[] for _ in truth.ids]
        if not truth.ids:
            return out
        sc = self.scenario
        cams, setts, cids = [], [], []
        for cid, setting in camera_settings.items():
            try:
                cams.append(sc.camera(cid).model)
            except KeyError:
                continue
            pan, tilt, zoom = (float(v) for v in setting)
            setts.append((pan, tilt, zoom))
            cids.append(cid)
        # all cameras in one pass (the same values as centre_in_view_and_visibility per camera)
        centre_in, vis = centre_in_view_and_visibility_many(
            cams, setts, truth.positions_m, sc.static_occluders, centre_only=True
        )
        ok = centre_in & (vis >= threshold)  # (C, M)
        for k, i in zip(*np.nonzero(ok.T), strict=True):  # target-major: each list in camera order
            out[k].append(cids[i])
        return out
