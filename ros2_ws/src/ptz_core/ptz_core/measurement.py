"""Simulated image-plane measurements of people by a PTZ camera (ROS-free; used by the driver node and
by any in-process evaluation loop, so both produce the same measurements).

Per frame and target (Ilie & Welch 2012 sections 3.1.2 and 6.1.1; Ilie, Welch & Macenko 2008 section 4):
1. the reference point (the person's centre) is projected with the camera model (Eq. 9-13); it must
   lie in the frustum;
2. the surrogate's 14 sample points (two stacked 1 m cubes, 7 points each, weights 1/2 and 1/12) are
   clipped to the frustum and tested for static occlusion (rays against occluder boxes) and dynamic
   occlusion (rays against the other people's cubes); the weighted fraction visible is the visibility;
3. detection probability ``p = p_detect_max * s(height_px) * s(visibility)`` falls linearly to zero as the
   apparent height drops from full_height_px to min_height_px and as visibility drops to min_visibility;
4. the measurement is the projected centre plus Gaussian noise with covariance R = sum of the 2008
   paper's factors: R0 = base_noise_px^2 I (detector), R1 = k_D D^2 cos(alpha) I (distance / incidence,
   Eq. 11), R2 = diag((ccd w cos theta)^2, (ccd h cos theta)^2) (sensor, Eq. 12-13) and R3 = cc^2 I
   (focus: circle of confusion, Eq. 14-15); R is reported with each detection;
5. false positives: a Poisson number per frame, uniform in the image, without ground-truth id.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ptz_core import occlusion, surrogate
from ptz_core.camera import (
    FloatArray,
    PtzCamera,
    camera_origins,
    project_in_frustum_many,
    rotation_cached,
)

PERSON_WIDTH_M = 0.5  # shoulder width used for the apparent width of a detection


@dataclass
class DetectionModel:
    """Parameters of the simulated detector and of the measurement noise factors (see module doc)."""

    p_detect_max: float = 0.95
    min_height_px: float = 12.0
    full_height_px: float = 40.0
    min_visibility: float = 0.25
    false_positives_per_frame: float = 0.02
    base_noise_px: float = 1.0  # R0: detector localisation noise, px (std)
    distance_noise_px2_per_m2: float = 2.5e-3  # R1 = k_D * D^2 * cos(alpha), px^2 (Eq. 11)
    ccd_noise: float = 3e-4  # R2: sensor black-level noise as a fraction of the sensor size (Eq. 12-13)
    f_number: float = 2.0  # R3: aperture a = f / N (Eq. 14)
    focal_length_mm_wide: float = 4.7  # R3: physical focal length at zoom 1 (scales with zoom)
    dynamic_occlusion: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "dynamic_occlusion":
                continue
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{f.name} must be a finite number >= 0, got {v}")
        if self.p_detect_max > 1:
            raise ValueError(f"p_detect_max must be in [0, 1], got {self.p_detect_max}")
        if self.min_visibility >= 1:
            raise ValueError(f"min_visibility must be < 1, got {self.min_visibility}")
        if self.full_height_px <= self.min_height_px:
            raise ValueError("full_height_px must be greater than min_height_px")
        if self.f_number <= 0 or self.focal_length_mm_wide <= 0:
            raise ValueError("f_number and focal_length_mm_wide must be > 0")


@dataclass
class FrameDetections:
    """One simulated frame. Detections (K of them, true ones first, then false positives) and, for
    evaluation, per-target truth (M = number of targets passed in)."""

    uv_px: FloatArray  # (K, 2)
    covariance_px2: FloatArray  # (K, 2, 2)
    height_px: FloatArray  # (K,)
    width_px: FloatArray  # (K,)
    confidence: FloatArray  # (K,)
    ground_truth_ids: list[str]  # K entries, "" for false positives
    target_index: np.ndarray  # (K,) index into the targets passed in, -1 for false positives
    truth_uv_px: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))  # (M, 2) noiseless centres
    visibility: FloatArray = field(default_factory=lambda: np.zeros(0))  # (M,) in [0, 1]
    p_detect: FloatArray = field(default_factory=lambda: np.zeros(0))  # (M,)

    def __len__(self) -> int:
        return len(self.ground_truth_ids)


def noise_covariance_px2(
    cam: PtzCamera,
    model: DetectionModel,
    pan: float,
    tilt: float,
    zoom: float,
    points_m: FloatArray,
    focus_distance_m: float | None = None,
) -> FloatArray:
    """Measurement noise covariance R (N, 2, 2), px^2, of points (N, 3) at one setting (see module doc).

    focus_distance_m: where the lens is focused (None: every point in focus, R3 = 0).
    """
    P = np.asarray(points_m, dtype=float).reshape(-1, 3)
    ray = P - cam.position_m
    D = np.maximum(np.sqrt(np.add.reduce(ray * ray, axis=-1)), 1e-9)  # np.linalg.norm's own formula
    # alpha: between the ray and a person's (vertical) surface normal facing the camera
    cos_alpha = np.hypot(ray[:, 0], ray[:, 1]) / D
    scalar = _scalar_setting(pan, tilt)
    axis = rotation_cached(cam, pan, tilt)[2] if scalar else cam.optical_axis_map(pan, tilt)
    cos_theta = np.minimum(np.maximum(ray @ axis / D, 0.0), 1.0)  # off-axis angle, clipped to [0, 1]
    r_uu = model.base_noise_px**2 + model.distance_noise_px2_per_m2 * D**2 * cos_alpha
    r_vv = r_uu.copy()
    r_uu = r_uu + (model.ccd_noise * cam.width_px * cos_theta) ** 2
    r_vv = r_vv + (model.ccd_noise * cam.height_px * cos_theta) ** 2
    if focus_distance_m is not None:
        cc = circle_of_confusion_px(cam, model, zoom, D, focus_distance_m)
        r_uu = r_uu + cc**2
        r_vv = r_vv + cc**2
    R = np.zeros((len(P), 2, 2))
    R[:, 0, 0] = r_uu
    R[:, 1, 1] = r_vv
    return R


def circle_of_confusion_px(
    cam: PtzCamera, model: DetectionModel, zoom: float, distance_m: FloatArray, focus_distance_m: float
) -> FloatArray:
    """Blur diameter, px (2008 Eq. 14): cc = (a / ps) (f / (d - f)) |D - d| / D with a = f / N.

    a / ps = (f / N) / (f / f_px) = f_px / N, so only the focal length in px and metres are needed.
    """
    f_m = model.focal_length_mm_wide * 1e-3 * float(zoom)
    f_px = float(cam.focal_px(zoom))
    d = max(float(focus_distance_m), 2.0 * f_m)
    D = np.maximum(np.asarray(distance_m, dtype=float), 1e-9)
    return (f_px / model.f_number) * (f_m / (d - f_m)) * np.abs(D - d) / D


def predicted_pixel_std(
    cam: PtzCamera,
    model: DetectionModel,
    pan: float,
    tilt: float,
    zoom: float,
    points_m: FloatArray,
    focus_distance_m: float | None = None,
) -> FloatArray:
    """The model's predicted per-axis pixel error std (N, 2), px (sqrt of R's diagonal)."""
    R = noise_covariance_px2(cam, model, pan, tilt, zoom, points_m, focus_distance_m)
    return np.sqrt(np.stack([R[:, 0, 0], R[:, 1, 1]], axis=-1))


def target_visibility(
    cam: PtzCamera,
    pan: float,
    tilt: float,
    zoom: float,
    positions_m: FloatArray,
    occluder_min_m: FloatArray | None = None,
    occluder_max_m: FloatArray | None = None,
    dynamic: bool = True,
) -> FloatArray:
    """Visible fraction in [0, 1] of each person's surrogate (M,) from one camera setting.

    Both cubes' 7 sample points count with the section 6.1.1 weights (each cube's weights sum to 1;
    the two cubes are averaged); a sample is visible when it is inside the frustum, not behind a
    static box and (dynamic=True) not behind another person's cubes.
    """
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0)
    pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
    seen = cam.in_frustum(pts.reshape(-1, 3), pan, tilt, zoom).reshape(M, 2, 7)
    return _visibility(cam, pos, pts, seen, occluder_min_m, occluder_max_m, dynamic)


def centre_in_view_and_visibility(
    cam: PtzCamera,
    pan: float,
    tilt: float,
    zoom: float,
    positions_m: FloatArray,
    occluder_min_m: FloatArray | None = None,
    occluder_max_m: FloatArray | None = None,
    dynamic: bool = True,
) -> tuple[np.ndarray, FloatArray]:
    """(centre in frustum (M,) bool, target_visibility (M,)) with one projection (world's visible_from)."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    pts = surrogate.sample_points_m(pos)
    _, _, inside = cam.project_in_frustum(np.concatenate([pos, pts.reshape(-1, 3)]), pan, tilt, zoom)
    vis = _visibility(cam, pos, pts, inside[M:].reshape(M, 2, 7), occluder_min_m, occluder_max_m, dynamic)
    return inside[:M], vis


def _visibility(
    cam: PtzCamera,
    pos: FloatArray,
    pts: FloatArray,
    seen: np.ndarray,
    occluder_min_m: FloatArray | None,
    occluder_max_m: FloatArray | None,
    dynamic: bool,
) -> FloatArray:
    """Visibility (M,) from the sample points pts (M, 2, 7, 3) and their in-frustum flags seen (M, 2, 7)."""
    M = len(pos)
    seen = seen.copy()
    active = seen.any(axis=(1, 2))
    if np.any(active):
        idx = np.flatnonzero(active)
        sub = pts[idx]  # (A, 2, 7, 3)
        blocked = np.zeros(sub.shape[:-1], dtype=bool)
        if occluder_min_m is not None and np.size(occluder_min_m) > 0:
            blocked |= occlusion.segments_hit_boxes(cam.position_m, sub, occluder_min_m, occluder_max_m)
        if dynamic and M > 1:
            blocked |= _dynamic_occlusion(cam.position_m, pos, idx, sub)
        seen[idx] &= ~blocked
    return surrogate.cube_visibility_from_samples(seen).mean(axis=-1)


# Bounds used to cull person pairs before the exact slab test: sample points lie within this distance
# of a person's reference point, and a person's cubes within _BOX_REACH_M of it.
_SAMPLE_REACH_M = float(np.sqrt(0.5**2 + 1.0**2))
_BOX_REACH_M = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))
_PAIR_REACH_M = _SAMPLE_REACH_M + _BOX_REACH_M


def _dynamic_occlusion(origin_m: FloatArray, pos: FloatArray, idx: np.ndarray, sub: FloatArray) -> np.ndarray:
    """Which sample points (A, 2, 7) of the people ``idx`` are hidden by other people's cubes.

    Pairs (hidden i, occluder j) whose occluder cannot touch the cone of i's lines of sight (it lies
    behind i or too far from the line to i's centre) are culled first; the rest get the exact slab test
    (the same semantics as occlusion.segment_box_hits: end points do not count).
    """
    A = len(idx)
    pi, pj = _dynamic_pairs(origin_m, pos, idx)
    blocked = np.zeros((A, 14), dtype=bool)
    if len(pi):
        dmin, dmax = surrogate.cube_boxes_m(pos[pj])  # (P, 2, 3)
        pts = sub[pi].reshape(len(pi), 14, 3)
        hits = _paired_segment_box_hits(origin_m, pts, dmin, dmax)  # (P, 14)
        np.logical_or.at(blocked, pi, hits)
    return blocked.reshape(A, 2, 7)


def _dynamic_pairs(origin_m: FloatArray, pos: FloatArray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidate pairs of _dynamic_occlusion: (row into idx (P,), occluder index into pos (P,))."""
    A = len(idx)
    rel = pos - origin_m  # (M, 3)
    rel2 = np.add.reduce(rel * rel, axis=-1)  # (M,) squared distances
    dist = np.maximum(np.sqrt(rel2), 1e-9)  # np.linalg.norm's own formula
    u = rel[idx] / dist[idx, None]  # (A, 3)
    along = u @ rel.T  # (A, M)
    perp2 = np.maximum(rel2[None, :] - along * along, 0.0)
    cand = (along > 0.0) & (along < dist[idx, None] + _PAIR_REACH_M) & (perp2 < _PAIR_REACH_M**2)
    cand[np.arange(A), idx] = False  # a person's own cubes never hide it
    return cand.nonzero()


def _paired_segment_box_hits(
    origin: FloatArray, points: FloatArray, box_min: FloatArray, box_max: FloatArray, eps: float = 1e-6
) -> np.ndarray:
    """Slab test of segments origin -> points (P, K, 3) against each pair's own boxes (P, Q, 3) -> (P, K)."""
    o = np.asarray(origin, dtype=float)
    d = points[:, :, None, :] - o  # (P, K, 1, 3)
    parallel = np.abs(d) < 1e-9
    safe_d = np.where(parallel, 1.0, d)
    bmin, bmax = box_min[:, None, :, :], box_max[:, None, :, :]  # (P, 1, Q, 3)
    t1 = (bmin - o) / safe_d
    t2 = (bmax - o) / safe_d
    inside_slab = (o >= bmin) & (o <= bmax)
    lo = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    t_near, t_far = lo.max(axis=-1), hi.min(axis=-1)
    return ((t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps)).any(axis=-1)


def apparent_size_px(
    cam: PtzCamera, pan: float, tilt: float, zoom: float, positions_m: FloatArray, heights_m: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Apparent (height_px, width_px) of people (M,): projected head-to-feet distance; width at depth."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    h = np.asarray(heights_m, dtype=float).reshape(-1)
    half = np.zeros_like(pos)
    half[:, 2] = h / 2.0
    uv, depth = cam.project(np.concatenate([pos + half, pos - half, pos]), pan, tilt, zoom)
    M = len(pos)
    height = np.linalg.norm(uv[:M] - uv[M : 2 * M], axis=-1)
    d = depth[2 * M :]
    with np.errstate(divide="ignore", invalid="ignore"):
        width = np.where(d > 0, cam.focal_px(zoom) * PERSON_WIDTH_M / d, np.nan)
    return np.nan_to_num(height, nan=0.0), np.nan_to_num(width, nan=0.0)


def detection_probability(model: DetectionModel, height_px: FloatArray, visibility: FloatArray) -> FloatArray:
    """p = p_max * ramp(height, min -> full) * ramp(visibility, min_visibility -> 1), shape (M,)."""
    s_h = np.clip((height_px - model.min_height_px) / (model.full_height_px - model.min_height_px), 0.0, 1.0)
    s_v = np.clip((visibility - model.min_visibility) / (1.0 - model.min_visibility), 0.0, 1.0)
    return model.p_detect_max * s_h * s_v


def autofocus_distance_m(
    cam: PtzCamera, pan: float, tilt: float, zoom: float, positions_m: FloatArray, visibility: FloatArray
) -> float | None:
    """Focus distance of a contrast-autofocus camera: the visible person nearest the image centre."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    if len(pos) == 0:
        return None
    return _autofocus_from(cam, pos, cam.project(pos, pan, tilt, zoom)[0], visibility)


def _autofocus_from(cam: PtzCamera, pos: FloatArray, uv: FloatArray, visibility: FloatArray) -> float | None:
    if len(pos) == 0 or not np.any(visibility > 0):
        return None
    off = np.linalg.norm(uv - cam.principal_point_px, axis=-1)
    off = np.where((visibility > 0) & np.isfinite(off), off, np.inf)
    k = int(np.argmin(off))
    if not np.isfinite(off[k]):
        return None
    return float(np.linalg.norm(pos[k] - cam.position_m))


def frame_rng(seed: int, camera_id: str, exposure_index: int) -> np.random.Generator:
    """The random stream of one simulated frame, keyed by (seed, camera id, exposure index).

    Counter-based: a frame's draws depend only on its key, not on how many frames came before, so the
    driver node and the in-process runner draw the same noise for the same exposure whatever their
    frame timing. exposure_index k is the frame's slot on the camera's exposure grid t = k / frame_rate
    (scenario time).
    """
    return np.random.default_rng([int(seed), 0x46524D, int(exposure_index), *camera_id.encode()])


def simulate_frame(
    cam: PtzCamera,
    model: DetectionModel,
    pan: float,
    tilt: float,
    zoom: float,
    target_ids: list[str],
    positions_m: FloatArray,
    heights_m: FloatArray,
    occluder_min_m: FloatArray | None,
    occluder_max_m: FloatArray | None,
    rng: np.random.Generator,
    focus_distance_m: float | None = None,
    autofocus: bool = True,
) -> FrameDetections:
    """Simulate one frame's detections (module doc, steps 1-5). positions_m (M, 3) are the people's
    centres at exposure, heights_m (M,). With autofocus, focus_distance_m=None focuses on the visible
    person nearest the image centre (so only the others blur); without it, None means all in focus."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    heights = np.broadcast_to(np.asarray(heights_m, dtype=float), (M,))
    if M:
        # one projection of everything needed: centres, heads, feet and the 14 surrogate samples each
        half = np.zeros_like(pos)
        half[:, 2] = heights / 2.0
        pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
        allp = np.concatenate([pos, pos + half, pos - half, pts.reshape(-1, 3)])
        uv_all, depth_all, inside = cam.project_in_frustum(allp, pan, tilt, zoom)
        uv_true, centre_in = uv_all[:M], inside[:M]
        h_px = np.nan_to_num(np.linalg.norm(uv_all[M : 2 * M] - uv_all[2 * M : 3 * M], axis=-1), nan=0.0)
        d = depth_all[:M]
        with np.errstate(divide="ignore", invalid="ignore"):
            w_px = np.nan_to_num(np.where(d > 0, cam.focal_px(zoom) * PERSON_WIDTH_M / d, 0.0), nan=0.0)
        vis = _visibility(
            cam,
            pos,
            pts,
            inside[3 * M :].reshape(M, 2, 7),
            occluder_min_m,
            occluder_max_m,
            model.dynamic_occlusion,
        )
        p = np.where(centre_in, detection_probability(model, h_px, vis), 0.0)
    else:
        uv_true, vis, p = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
        h_px = w_px = np.zeros(0)
    return _draw_frame(cam, model, pan, tilt, zoom, target_ids, pos, uv_true, h_px, w_px, vis, p, rng,
                       focus_distance_m, autofocus)


def _draw_frame(
    cam: PtzCamera,
    model: DetectionModel,
    pan: float,
    tilt: float,
    zoom: float,
    target_ids: list[str],
    pos: FloatArray,
    uv_true: FloatArray,
    h_px: FloatArray,
    w_px: FloatArray,
    vis: FloatArray,
    p: FloatArray,
    rng: np.random.Generator,
    focus_distance_m: float | None,
    autofocus: bool,
) -> FrameDetections:
    """The random half of simulate_frame (steps 3-5) from the frame's geometry (M targets): every draw
    of a frame, in one order, so that simulate_frame and simulate_frames give the same detections."""
    M = len(pos)
    if M:
        detected = rng.random(M) < p
        if focus_distance_m is None and autofocus:
            focus_distance_m = _autofocus_from(cam, pos, uv_true, vis)
    else:
        detected = np.zeros(0, dtype=bool)
    idx = np.flatnonzero(detected)
    R = noise_covariance_px2(cam, model, pan, tilt, zoom, pos[idx], focus_distance_m)
    noise = np.sqrt(R[:, _DIAG, _DIAG]) * rng.standard_normal((len(idx), 2))
    uv = uv_true[idx] + noise
    conf = np.minimum(np.maximum(p[idx] + 0.05 * rng.standard_normal(len(idx)), 0.05), 1.0)
    gt = [str(target_ids[i]) for i in idx]
    n_fp = int(rng.poisson(model.false_positives_per_frame)) if model.false_positives_per_frame > 0 else 0
    if n_fp:
        uv_fp = rng.uniform([0.0, 0.0], [cam.width_px, cam.height_px], (n_fp, 2))
        h_fp = rng.uniform(model.min_height_px, 3.0 * model.full_height_px, n_fp)
        R_fp = np.zeros((n_fp, 2, 2))
        R_fp[:, 0, 0] = R_fp[:, 1, 1] = model.base_noise_px**2 + 1e-6
        uv = np.concatenate([uv, uv_fp])
        R = np.concatenate([R, R_fp])
        h_det = np.concatenate([h_px[idx], h_fp])
        w_det = np.concatenate([w_px[idx], h_fp * 0.3])
        conf = np.concatenate([conf, rng.uniform(0.2, 0.6, n_fp)])
        gt += [""] * n_fp
        tidx = np.concatenate([idx, -np.ones(n_fp, dtype=int)])
    else:
        h_det, w_det, tidx = h_px[idx], w_px[idx], idx
    return FrameDetections(
        uv_px=uv.reshape(-1, 2),
        covariance_px2=R.reshape(-1, 2, 2),
        height_px=h_det,
        width_px=w_det,
        confidence=conf,
        ground_truth_ids=gt,
        target_index=tidx,
        truth_uv_px=uv_true,
        visibility=vis,
        p_detect=p,
    )


# ----------------------------------------------------------------------------------------------
# Several cameras exposing at the same instant (the in-process runner's hot path)
# ----------------------------------------------------------------------------------------------
_DIAG = np.array([0, 1])  # R[:, _DIAG, _DIAG]: the (K, 2) diagonals of K 2x2 covariances


def _scalar_setting(pan: object, tilt: object) -> bool:
    return isinstance(pan, float | int | np.floating) and isinstance(tilt, float | int | np.floating)


def _geometry_many(
    cams: list[PtzCamera],
    settings: list[tuple[float, float, float]],
    pos: FloatArray,
    heights: FloatArray | None,
    occluder_min_m: FloatArray | None,
    occluder_max_m: FloatArray | None,
    dynamic: list[bool],
) -> dict[str, np.ndarray]:
    """Per-camera geometry of M >= 1 people from C cameras at one instant, each value bit-identical to
    the per-camera code (project_in_frustum's scalar path, _visibility): keys ``uv`` (C, M, 2) centres,
    ``centre_in`` (C, M), ``vis`` (C, M) and, with heights (M,), ``h_px``, ``w_px`` (C, M) px.

    Only elementwise operations run batched (their results do not depend on the batch); the two
    matrix products (camera points, dynamic-occlusion culling) run per camera as in the single path.
    """
    C, M = len(cams), len(pos)
    pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
    if heights is not None:
        half = np.zeros_like(pos)
        half[:, 2] = heights / 2.0
        allp = np.concatenate([pos, pos + half, pos - half, pts.reshape(-1, 3)])
        s0 = 3 * M
    else:
        allp = np.concatenate([pos, pts.reshape(-1, 3)])
        s0 = M
    origins = camera_origins(cams)
    u, v, Z, inside = project_in_frustum_many(cams, settings, allp)  # (C, N) each
    out: dict[str, np.ndarray] = {"uv": np.stack([u[:, :M], v[:, :M]], axis=-1), "centre_in": inside[:, :M]}
    if heights is not None:
        du, dv = u[:, M : 2 * M] - u[:, 2 * M : 3 * M], v[:, M : 2 * M] - v[:, 2 * M : 3 * M]
        out["h_px"] = np.nan_to_num(np.linalg.norm(np.stack([du, dv], axis=-1), axis=-1), nan=0.0)
        d = Z[:, :M]
        f_np = np.array([cam.focal_px(s[2]) for cam, s in zip(cams, settings, strict=True)])[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            out["w_px"] = np.nan_to_num(np.where(d > 0, f_np * PERSON_WIDTH_M / d, 0.0), nan=0.0)
    # visibility (_visibility): static boxes for every camera and person at once (inactive people have
    # no sample in view, so their blocked flags do not matter), dynamic pairs culled per camera
    seen = inside[:, s0:].reshape(C, M, 2, 7)
    active = seen.any(axis=(2, 3))  # (C, M): some sample in the frustum (before any occlusion)
    if occluder_min_m is not None and np.size(occluder_min_m) > 0:
        flat = seen.reshape(-1)
        sel = np.flatnonzero(flat)  # only the samples in the frustum can be hidden
        if len(sel):
            flat = flat.copy()
            cam_of, sample_of = np.divmod(sel, 14 * M)
            flat[sel] = ~occlusion.segments_hit_boxes(origins[cam_of], pts.reshape(-1, 3)[sample_of],
                                                      occluder_min_m, occluder_max_m)
            seen = flat.reshape(C, M, 2, 7)
    if M > 1 and any(dynamic):
        pc, pi, pj = [], [], []
        for k in range(C):
            if not dynamic[k] or not active[k].any():
                continue
            idx = np.flatnonzero(active[k])
            a, b = _dynamic_pairs(cams[k].position_m, pos, idx)
            pc.append(np.full(len(a), k))
            pi.append(idx[a])
            pj.append(b)
        if pc:
            kc, ki, kj = np.concatenate(pc), np.concatenate(pi), np.concatenate(pj)
            if len(kc):
                dmin, dmax = surrogate.cube_boxes_m(pos[kj])  # (P, 2, 3)
                hits = _paired_segment_box_hits(origins[kc][:, None, None, :], pts[ki].reshape(-1, 14, 3),
                                                dmin, dmax)
                blocked = np.zeros((C, M, 14), dtype=bool)
                np.logical_or.at(blocked, (kc, ki), hits)
                seen = seen & ~blocked.reshape(C, M, 2, 7)
    out["vis"] = surrogate.cube_visibility_from_samples(seen).mean(axis=-1)
    return out


def simulate_frames(
    cams: list[PtzCamera],
    models: list[DetectionModel],
    settings: list[tuple[float, float, float]],
    target_ids: list[str],
    positions_m: FloatArray,
    heights_m: FloatArray,
    occluder_min_m: FloatArray | None,
    occluder_max_m: FloatArray | None,
    rngs: list[np.random.Generator],
    autofocus: bool = True,
) -> list[FrameDetections]:
    """simulate_frame for C cameras exposing at the same instant (settings: C (pan, tilt, zoom)):
    exactly the frames of C simulate_frame calls (same values, same draws from each camera's rng),
    with the geometry of all cameras computed in one pass."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0 or not cams:
        return [simulate_frame(c, m, *s, target_ids, pos, heights_m, occluder_min_m, occluder_max_m, r,
                               autofocus=autofocus)
                for c, m, s, r in zip(cams, models, settings, rngs, strict=True)]
    heights = np.broadcast_to(np.asarray(heights_m, dtype=float), (M,))
    g = _geometry_many(cams, settings, pos, heights, occluder_min_m, occluder_max_m,
                       [m.dynamic_occlusion for m in models])
    focus: list[float | None] = [None] * len(cams)
    if autofocus:  # _autofocus_from for every camera at once (it draws nothing)
        pp = np.array([c.principal_point_px for c in cams])[:, None, :]  # (C, 1, 2)
        duv = g["uv"] - pp
        off = np.sqrt(np.add.reduce(duv * duv, axis=-1))  # (C, M), np.linalg.norm's formula
        off = np.where((g["vis"] > 0) & np.isfinite(off), off, np.inf)
        best = np.argmin(off, axis=-1)
        for k, cam in enumerate(cams):
            if np.isfinite(off[k, best[k]]):
                focus[k] = float(np.linalg.norm(pos[best[k]] - cam.position_m))
    frames = []
    for k, (cam, model, s, rng) in enumerate(zip(cams, models, settings, rngs, strict=True)):
        p = np.where(g["centre_in"][k], detection_probability(model, g["h_px"][k], g["vis"][k]), 0.0)
        frames.append(_draw_frame(cam, model, s[0], s[1], s[2], target_ids, pos, g["uv"][k], g["h_px"][k],
                                  g["w_px"][k], g["vis"][k], p, rng, focus[k], False))
    return frames


def centre_in_view_and_visibility_many(
    cams: list[PtzCamera],
    settings: list[tuple[float, float, float]],
    positions_m: FloatArray,
    occluder_min_m: FloatArray | None = None,
    occluder_max_m: FloatArray | None = None,
    dynamic: bool = True,
) -> tuple[np.ndarray, FloatArray]:
    """centre_in_view_and_visibility for C cameras at once: (centre in frustum (C, M) bool, visibility
    (C, M)), the same values as C calls."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    C, M = len(cams), len(pos)
    if M == 0 or C == 0:
        return np.zeros((C, M), dtype=bool), np.zeros((C, M))
    g = _geometry_many(cams, settings, pos, None, occluder_min_m, occluder_max_m, [dynamic] * C)
    return g["centre_in"], g["vis"]
