"""Tracker parameters, track status codes and the constants the tracker's components share."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from scipy.special import chdtri

from ptz_core.parameters import load_schema

STATUS_TENTATIVE = 0
STATUS_CONFIRMED = 1
STATUS_COASTING = 2

#: the tracker node's parameters (params/tracker.yaml): every TrackerConfig default is declared there
PARAMS = load_schema("ptz_tracking", "tracker")
_d = PARAMS.default
#: TrackerConfig fields whose parameter has another name
FIELD_PARAMS = {"motion_order": "motion_model", "q_horizontal_m2_s3": "q_horizontal",
                "q_vertical_m2_s3": "q_vertical"}
#: fields whose parameter value >= 1e9 means inf (a parameter file cannot hold inf)
INF_PARAMS = ("gps_swap_margin", "camera_noise_dof")
#: fields fixed for a tracker's life (the motion model and the state layout; the track-id seed)
FIXED_FIELDS = ("motion_order", "q_horizontal_m2_s3", "q_vertical_m2_s3", "vertical_model",
                "vertical_velocity_sigma_m_s", "ground_plane", "target_center_height_m",
                "center_height_sigma_m", "seed")

#: how a GPS fix's altitude is used (TrackerConfig.gps_altitude; ptz_tracking.gps_binding.gps_measurement)
GPS_ALTITUDE_MODES = ("ground", "horizontal", "3d")

BIG_COST = 1e9  # assignment cost of a pair outside its gate (linear_sum_assignment needs finite costs)


def chi2_quantile(dof: int, probability: float) -> float:
    """The chi-square gate on a squared Mahalanobis distance with dof degrees of freedom.

    chdtri(k, 1 - p) = chi2.ppf(p, k); scipy.special, not scipy.stats, whose import costs about 0.35 s
    per process.
    """
    return float(chdtri(dof, 1.0 - probability))


@dataclass
class TrackerConfig:
    """Tracker tunables; each default is its parameter's (params/tracker.yaml), ``from_params`` maps the
    node's values. ``seed`` is not one: the node's ``seed`` parameter seeds the feed, which derives it."""

    motion_order: str = _d("motion_model")
    q_horizontal_m2_s3: float = _d("q_horizontal")  # white-noise density of the highest derivative, x and y
    # ... and z (people keep their height); m^2/s with vertical_model P
    q_vertical_m2_s3: float = _d("q_vertical")
    # "P": z is a random walk (Table I's P model, density q_vertical) in the PV state, vz held at 0 with
    # sigma vertical_velocity_sigma_m_s; "same": z follows motion_order like x and y
    vertical_model: str = _d("vertical_model")
    vertical_velocity_sigma_m_s: float = _d("vertical_velocity_sigma_m_s")
    ground_plane: bool = _d("ground_plane")  # fix z at target_center_height_m in the motion model
    # reference point (centre) height above ground
    target_center_height_m: float = _d("target_center_height_m")
    center_height_sigma_m: float = _d("center_height_sigma_m")  # spread of that height (ground-plane birth)
    gate_probability: float = _d("gate_probability")  # chi-square gate for camera innovations (2 dof)
    # a detection this close to a track never births
    birth_suppress_probability: float = _d("birth_suppress_probability")
    gps_gate_probability: float = _d("gps_gate_probability")  # chi-square gate for GPS association
    # "ground": east/north only, z held by the ground-plane prior; "horizontal": east/north only; "3d": the
    # altitude as reported
    gps_altitude: str = _d("gps_altitude")
    confirm_hits: int = _d("confirm_hits")  # M
    confirm_window: int = _d("confirm_window")  # N
    coast_after_s: float = _d("coast_after_s")
    delete_after_s: float = _d("delete_after_s")
    tentative_delete_after_s: float = _d("tentative_delete_after_s")
    max_position_sigma_m: float = _d("max_position_sigma_m")
    # a GPS unit's track is kept this long through its receiver's outages (not deleted for its sigma then)
    gps_hold_s: float = _d("gps_hold_s")
    max_lag_s: float = _d("max_lag_s")
    max_future_s: float = _d("max_future_s")
    max_age_s: float = _d("max_age_s")  # with a clock (now_s): stamps older than now - max_age_s are dropped
    # bounded work per input: a frame above the cap is refused whole; births per frame and tracks in all
    max_detections_per_frame: int = _d("max_detections_per_frame")
    max_births_per_frame: int = _d("max_births_per_frame")
    max_tracks: int = _d("max_tracks")
    # plausibility: pixels this far outside the image, fixes this far from the datum are rejected
    off_image_margin_px: float = _d("off_image_margin_px")
    gps_max_distance_m: float = _d("gps_max_distance_m")
    # the feed's input buffer (ptz_tracking.feed): all sources together, and per source
    max_buffered_inputs: int = _d("max_buffered_inputs")
    max_buffered_per_source: int = _d("max_buffered_per_source")
    snapshot_period_s: float = _d("snapshot_period_s")
    gps_default_sigma_m: float = _d("gps_default_sigma_m")
    gps_birth_confirmed: bool = _d("gps_birth_confirmed")
    # ... once it has this many hits (its birth fix is the first; camera pairings and the unit's later fixes
    # count).  One 1.5 m fix places a person only roughly: in a column it can land on a neighbour's spot, and
    # a track published from it would take that neighbour's identity.  Until then the track is tentative
    # (not published as confirmed) but kept, gated and merged like a confirmed one.  1: confirmed at birth
    gps_birth_confirm_hits: int = _d("gps_birth_confirm_hits")
    # per-fix forgetting of the unit -> track association score
    gps_score_forgetting: float = _d("gps_score_forgetting")
    birth_from_gps: bool = _d("birth_from_gps")
    birth_triangulation: bool = _d("birth_triangulation")
    birth_ground_plane: bool = _d("birth_ground_plane")
    birth_window_s: float = _d("birth_window_s")
    # one-camera births only when this well placed horizontally
    birth_ground_plane_max_sigma_m: float = _d("birth_ground_plane_max_sigma_m")
    birth_max_ray_gap_m: float = _d("birth_max_ray_gap_m")
    birth_min_depth_m: float = _d("birth_min_depth_m")
    birth_max_depth_m: float = _d("birth_max_depth_m")
    birth_z_range_m: tuple[float, float] = (_d("birth_z_min_m"), _d("birth_z_max_m"))  # plausible centre
    #   heights of a triangulated birth
    initial_velocity_sigma_m_s: float = _d("initial_velocity_sigma_m_s")
    # ... of vz (people keep their centre height)
    initial_vertical_velocity_sigma_m_s: float = _d("initial_vertical_velocity_sigma_m_s")
    merge_gate_probability: float = _d("merge_gate_probability")
    # coasting / deletion / duplicate checks at most this often
    housekeeping_period_s: float = _d("housekeeping_period_s")
    # confirmed tracks merge only when this close (and inside the gate)
    merge_max_distance_m: float = _d("merge_max_distance_m")
    # ... and not if one camera frame this recent saw both
    merge_coobserved_window_s: float = _d("merge_coobserved_window_s")
    # a camera detection updates its GNN track only when that pairing is at least this many times more
    # likely than the best alternative (a swap with another pair, or the other track / detection in the
    # gate taking it): ambiguous detections inside a crowd do not pull tracks onto each other (<= 1: off)
    ambiguity_likelihood_ratio: float = _d("ambiguity_likelihood_ratio")
    # expected false detections per camera frame (spread over the image): a detection updates a track only
    # where the track's predicted pixel density exceeds that clutter density (0: off)
    clutter_per_frame: float = _d("clutter_per_frame")
    # a track takes detections of a camera only when it is this many depth sigmas in front of it
    min_depth_sigmas: float = _d("min_depth_sigmas")
    # ... and this many times for a track no camera updated for coast_after_s (GPS alone may have): its
    # re-acquisition after a (mutual) occlusion decides which person the track follows
    reacquire_likelihood_ratio: float = _d("reacquire_likelihood_ratio")
    # a unit needs this many fixes before it may take another unit's track
    gps_takeover_min_fixes: int = _d("gps_takeover_min_fixes")
    # two seasoned units exchange their tracks when the exchanged pairing's forgotten-average GPS cost
    # (d^2 + ln det S per fix) is lower by this much (inf: never)
    gps_swap_margin: float = _d("gps_swap_margin")
    # camera pixel noise as Student-t with this many degrees of freedom (nu) instead of Gaussian: an applied
    # pairing with squared Mahalanobis innovation d2 updates with R scaled by max(1, (nu + d2) / (nu + 2))
    # (the Student-t filter's weight, Roth et al. 2013, never below R).  A far-off detection of a crowd is
    # often someone else's (an untracked newcomer, or a neighbour whose own detection was missed), and a
    # full-weight update pulls the track along its loosely known depth onto that person.  Dimensionless,
    # >= 0; inf: Gaussian (every pairing at full weight)
    camera_noise_dof: float = _d("camera_noise_dof")
    seed: int | None = None  # UUID generator seed (None: OS entropy); tests fix it

    def __post_init__(self) -> None:
        if self.gps_altitude not in GPS_ALTITUDE_MODES:
            raise ValueError(f"gps_altitude {self.gps_altitude!r} is not one of {GPS_ALTITUDE_MODES}")
        lo, hi = self.birth_z_range_m
        if lo > hi:
            raise ValueError(f"birth_z_min_m {lo} is above birth_z_max_m {hi}")
        if self.birth_min_depth_m >= self.birth_max_depth_m:
            raise ValueError(f"birth_min_depth_m {self.birth_min_depth_m} is not below birth_max_depth_m "
                             f"{self.birth_max_depth_m}")

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> TrackerConfig:
        """The tracker node's parameter values (every one of params/tracker.yaml) -> TrackerConfig, seed
        None (the node seeds the feed). A parameter cannot be inf: >= 1e9 stands for it."""
        kw = {f.name: values[FIELD_PARAMS.get(f.name, f.name)] for f in fields(cls)
              if f.name not in ("seed", "birth_z_range_m")}
        kw.update({f: math.inf for f in INF_PARAMS if kw[f] >= 1e9})
        return cls(birth_z_range_m=(values["birth_z_min_m"], values["birth_z_max_m"]), seed=None, **kw)
