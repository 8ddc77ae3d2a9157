"""GPS-only tracking of a scenario's receivers, scored per carrier (ROS-free; issue 16's acceptance 1).

The scenario's GPS fixes alone (ptz_eval.tracker_eval.measurement_stream: simulated error processes or
recorded tracks) feed a Tracker; every second each carrier's published track (the confirmed or coasting
one whose ground-truth id is the carrier's, by its fixes) is compared with the truth horizontally.  A
second counts as "fresh" while the receiver reports (a fix within ``fresh_s``), as an outage otherwise:
the fixes' own error is defined only while there are fixes, and through an outage the track coasts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core import geodesy
from ptz_core.scenario import Scenario
from ptz_eval.tracker_eval import measurement_stream
from ptz_tracking.measurements import GpsFix
from ptz_tracking.tracker import STATUS_TENTATIVE, Tracker, TrackerConfig


@dataclass
class CarrierTrack:
    """One carrier's track every second and its receiver's fixes.

    samples: (age of the unit's last fix s, horizontal error m, published horizontal sigma m) per second
    with a track; present: seconds the carrier was there (after the settling time)."""

    ids: set[str] = field(default_factory=set)
    samples: list[tuple[float, float, float]] = field(default_factory=list)
    present: int = 0
    fix_err_h_m: list[float] = field(default_factory=list)
    fix_err_up_m: list[float] = field(default_factory=list)
    fresh_s: float = 1.5

    def _s(self) -> np.ndarray:
        return np.array(self.samples, dtype=float).reshape(-1, 3)

    @property
    def fresh(self) -> np.ndarray:
        """Samples while the receiver reports."""
        s = self._s()
        return s[s[:, 0] <= self.fresh_s]

    @property
    def outage(self) -> np.ndarray:
        """Samples through the receiver's outages (the track coasts)."""
        s = self._s()
        return s[s[:, 0] > self.fresh_s]

    @property
    def coverage(self) -> float:
        """Share of the carrier's seconds with a track."""
        return len(self.samples) / max(self.present, 1)

    @property
    def rmse_h_m(self) -> float:
        """Horizontal RMSE of the track while the receiver reports, m."""
        f = self.fresh
        return float(np.sqrt(np.mean(f[:, 1] ** 2))) if len(f) else float("nan")

    @property
    def outage_rmse_h_m(self) -> float:
        o = self.outage
        return float(np.sqrt(np.mean(o[:, 1] ** 2))) if len(o) else float("nan")

    @property
    def outage_within_3_sigma(self) -> float:
        """Share of the outage seconds whose error is within 3 published sigmas (1 without outages)."""
        o = self.outage
        return float(np.mean(o[:, 1] <= 3.0 * o[:, 2])) if len(o) else 1.0

    @property
    def fix_rms_h_m(self) -> float:
        """Horizontal RMS error of the receiver's fixes (white noise, bias, multipath), m."""
        return float(np.sqrt(np.mean(np.square(self.fix_err_h_m)))) if self.fix_err_h_m else float("nan")

    @property
    def altitude_span_m(self) -> float:
        """How far the fixes' altitude error wandered over the run (max - min), m."""
        return float(np.ptp(self.fix_err_up_m)) if self.fix_err_up_m else 0.0

    def summary(self) -> str:
        ratio = self.rmse_h_m / self.fix_rms_h_m
        out = (len(self.outage), self.outage_rmse_h_m, self.outage_within_3_sigma)
        return (f"ids {len(self.ids)}, track {len(self.samples)}/{self.present} s, rmse_h "
                f"{self.rmse_h_m:.2f} m, fixes {self.fix_rms_h_m:.2f} m (x{ratio:.2f}); {out[0]} s in "
                f"outages: rmse_h {out[1]:.2f} m, {out[2]:.0%} within 3 sigma; altitude error span "
                f"{self.altitude_span_m:.0f} m")


def gps_only_tracks(sc: Scenario, seed: int = 0, config: TrackerConfig | None = None, settle_s: float = 5.0,
                    fresh_s: float = 1.5) -> tuple[dict[str, CarrierTrack], Tracker]:
    """Track the scenario's GPS fixes alone (config: the tracker's defaults, seeded); score each carrier
    every second from settle_s after it appears (its first fixes confirm a track)."""
    if sc.datum is None:
        raise ValueError(f"scenario {sc.name} has no datum (and so no GPS units)")
    datum = sc.datum
    tr = Tracker([c.model for c in sc.cameras], config or TrackerConfig(seed=seed), datum=tuple(datum))
    stream = measurement_stream(sc, use_cameras=False, use_gps=True, seed=seed)
    runs = {g.target_id: CarrierTrack(fresh_s=fresh_s) for g in sc.gps_units if g.target_id}
    last_fix_s: dict[str, float] = {}
    k = 0
    for t in np.arange(1.0, sc.duration_s, 1.0):
        while k < len(stream) and stream[k].t_s <= t:
            fix = stream[k]
            k += 1
            if not isinstance(fix, GpsFix) or tr.add_gps_fix(fix) is not None or fix.gt_id not in runs:
                continue
            last_fix_s[fix.gt_id] = fix.t_s
            truth = sc.target_state(fix.gt_id, fix.t_s)
            if truth is not None:
                e = geodesy.wgs84_to_enu(fix.lat_deg, fix.lon_deg, fix.alt_m, datum) - truth[0]
                runs[fix.gt_id].fix_err_h_m.append(float(np.hypot(e[0], e[1])))
                runs[fix.gt_id].fix_err_up_m.append(float(e[2]))
        tr.advance_to(float(t))
        tracks = [x for x in tr.tracks(float(t)) if x.status != STATUS_TENTATIVE]
        for tid, run in runs.items():
            truth = sc.target_state(tid, float(t))
            if truth is None or t - sc.target(tid).start_t_s < settle_s:
                continue
            run.present += 1
            mine = [x for x in tracks if x.ground_truth_id == tid]
            run.ids.update(x.id for x in mine)
            if mine:
                sigma = float(np.sqrt(np.linalg.eigvalsh(mine[0].covariance[:2, :2]).max()))
                d = mine[0].position_m[:2] - truth[0][:2]
                run.samples.append((t - last_fix_s.get(tid, -np.inf), float(np.hypot(d[0], d[1])), sigma))
    return runs, tr
