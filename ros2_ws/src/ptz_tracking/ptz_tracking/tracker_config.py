"""Tracker parameters, track status codes and the constants the tracker's components share."""

from __future__ import annotations

from dataclasses import dataclass

from scipy.special import chdtri

STATUS_TENTATIVE = 0
STATUS_CONFIRMED = 1
STATUS_COASTING = 2

BIG_COST = 1e9  # assignment cost of a pair outside its gate (linear_sum_assignment needs finite costs)


def chi2_quantile(dof: int, probability: float) -> float:
    """The chi-square gate on a squared Mahalanobis distance with dof degrees of freedom.

    chdtri(k, 1 - p) = chi2.ppf(p, k); scipy.special, not scipy.stats, whose import costs about 0.35 s
    per process.
    """
    return float(chdtri(dof, 1.0 - probability))


@dataclass
class TrackerConfig:
    """Tracker parameters (the node declares each with a description and range)."""

    motion_order: str = "PV"
    q_horizontal_m2_s3: float = 1.0  # white-noise density of the highest derivative, x and y
    q_vertical_m2_s3: float = 0.001  # ... and z (people keep their height); m^2/s with vertical_model P
    # "P": z is a random walk (Table I's P model, density q_vertical) in the PV state, vz held at 0 with
    # sigma vertical_velocity_sigma_m_s; "same": z follows motion_order like x and y
    vertical_model: str = "P"
    vertical_velocity_sigma_m_s: float = 0.05
    ground_plane: bool = False  # fix z at target_center_height_m in the motion model
    target_center_height_m: float = 0.85  # reference point (centre) height above ground
    center_height_sigma_m: float = 0.15  # spread of that height (ground-plane birth)
    gate_probability: float = 0.9973  # chi-square gate for camera innovations (2 dof)
    birth_suppress_probability: float = 0.99999  # a detection this close to a track never births
    gps_gate_probability: float = 0.9999  # chi-square gate for GPS association (3 dof)
    confirm_hits: int = 3  # M
    confirm_window: int = 5  # N
    coast_after_s: float = 0.5
    delete_after_s: float = 3.0
    tentative_delete_after_s: float = 0.5
    max_position_sigma_m: float = 5.0
    max_lag_s: float = 0.5
    max_future_s: float = 0.5
    max_age_s: float = 5.0  # with a clock (now_s): stamps older than now - max_age_s are dropped
    snapshot_period_s: float = 0.1
    gps_default_sigma_m: float = 3.0
    gps_birth_confirmed: bool = True
    # ... once it has this many hits (its birth fix is the first; camera pairings and the unit's later fixes
    # count).  One 1.5 m fix places a person only roughly: in a column it can land on a neighbour's spot, and
    # a track published from it would take that neighbour's identity.  Until then the track is tentative
    # (not published as confirmed) but kept, gated and merged like a confirmed one.  1: confirmed at birth
    gps_birth_confirm_hits: int = 2
    gps_score_forgetting: float = 0.7  # per-fix forgetting of the unit -> track association score
    birth_from_gps: bool = True
    birth_triangulation: bool = True
    birth_ground_plane: bool = True
    birth_window_s: float = 0.25
    birth_ground_plane_max_sigma_m: float = 2.0  # one-camera births only when this well placed horizontally
    birth_max_ray_gap_m: float = 0.5
    birth_min_depth_m: float = 0.5
    birth_max_depth_m: float = 300.0
    birth_z_range_m: tuple[float, float] = (0.2, 2.5)  # plausible centre heights of a triangulated birth
    initial_velocity_sigma_m_s: float = 1.5
    initial_vertical_velocity_sigma_m_s: float = 0.2  # ... of vz (people keep their centre height)
    merge_gate_probability: float = 0.99
    housekeeping_period_s: float = 0.05  # coasting / deletion / duplicate checks at most this often
    merge_max_distance_m: float = 2.0  # confirmed tracks merge only when this close (and inside the gate)
    merge_coobserved_window_s: float = 0.5  # ... and not if one camera frame this recent saw both
    # a camera detection updates its GNN track only when that pairing is at least this many times more
    # likely than the best alternative (a swap with another pair, or the other track / detection in the
    # gate taking it): ambiguous detections inside a crowd do not pull tracks onto each other (<= 1: off)
    ambiguity_likelihood_ratio: float = 3.0
    # expected false detections per camera frame (spread over the image): a detection updates a track only
    # where the track's predicted pixel density exceeds that clutter density (0: off)
    clutter_per_frame: float = 0.02
    # a track takes detections of a camera only when it is this many depth sigmas in front of it
    min_depth_sigmas: float = 3.0
    # ... and this many times for a track no camera updated for coast_after_s (GPS alone may have): its
    # re-acquisition after a (mutual) occlusion decides which person the track follows
    reacquire_likelihood_ratio: float = 10.0
    gps_takeover_min_fixes: int = 3  # a unit needs this many fixes before it may take another unit's track
    # two seasoned units exchange their tracks when the exchanged pairing's forgotten-average GPS cost
    # (d^2 + ln det S per fix) is lower by this much (inf: never)
    gps_swap_margin: float = 6.0
    # camera pixel noise as Student-t with this many degrees of freedom (nu) instead of Gaussian: an applied
    # pairing with squared Mahalanobis innovation d2 updates with R scaled by max(1, (nu + d2) / (nu + 2))
    # (the Student-t filter's weight, Roth et al. 2013, never below R).  A far-off detection of a crowd is
    # often someone else's (an untracked newcomer, or a neighbour whose own detection was missed), and a
    # full-weight update pulls the track along its loosely known depth onto that person.  Dimensionless,
    # >= 0; inf: Gaussian (every pairing at full weight)
    camera_noise_dof: float = 1.0
    seed: int | None = None  # UUID generator seed (None: OS entropy); tests fix it

