"""Simulated image-plane measurements of people by a PTZ camera, one frame at a time (ROS-free; used by the
driver node and by any in-process evaluation loop, so both produce the same measurements).

Per frame and target (steps 1-5 of ptz_core.measurement): project the centre (it must lie in the
frustum), measure the surrogate's visibility (visibility.py), draw the detection with the detector's
probability and add Gaussian noise with the detector's covariance R (detector.py), then add Poisson
false positives uniform in the image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core import surrogate
from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.measurement.detection import apparent_size_px
from ptz_core.measurement.detector import DetectionModel, noise_covariance_px2
from ptz_core.measurement.visibility import visibility_from_samples
from ptz_core.occlusion import StaticOccluders

PERSON_WIDTH_M = 0.5  # shoulder width used for the apparent width of a detection
DIAG = np.array([0, 1])  # R[:, DIAG, DIAG]: the (K, 2) diagonals of K 2x2 covariances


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


def view_size_px(cam: PtzCamera, model: DetectionModel, zoom: float, pos: FloatArray, height_px: FloatArray
                 ) -> FloatArray:
    """The apparent size the detector sees of people at pos (M, 3) whose projected height is height_px
    (M,) (detection.apparent_size_px with the model's top_width_m)."""
    if model.top_width_m <= 0:
        return height_px
    ray = pos - cam.position_m
    return apparent_size_px(height_px, cam.focal_px(zoom), np.linalg.norm(ray, axis=-1), -ray[:, 2],
                            model.top_width_m)


def autofocus_from(cam: PtzCamera, pos: FloatArray, uv: FloatArray, visibility: FloatArray) -> float | None:
    """Focus distance of a contrast-autofocus camera, m: the distance to the visible person (positions
    pos (M, 3), projected centres uv (M, 2)) nearest the image centre; None when nobody is visible."""
    if len(pos) == 0 or not np.any(visibility > 0):
        return None
    off = np.linalg.norm(uv - np.array([cam.cx, cam.cy]), axis=-1)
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
    occluders: StaticOccluders | None,
    rng: np.random.Generator,
    focus_distance_m: float | None = None,
    autofocus: bool = True,
) -> FrameDetections:
    """Simulate one frame's detections (module doc, steps 1-5). positions_m (M, 3) are the people's
    centres at exposure, heights_m (M,); occluders: the site's static solids (None: none). With
    autofocus, focus_distance_m=None focuses on the visible person nearest the image centre (so only the
    others blur); without it, None means all in focus."""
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
        h_px = view_size_px(cam, model, zoom, pos, h_px)
        d = depth_all[:M]
        with np.errstate(divide="ignore", invalid="ignore"):
            w_px = np.nan_to_num(np.where(d > 0, cam.focal_px(zoom) * PERSON_WIDTH_M / d, 0.0), nan=0.0)
        vis = visibility_from_samples(
            cam,
            pos,
            pts,
            inside[3 * M :].reshape(M, 2, 7),
            occluders,
            model.dynamic_occlusion,
            model.occluder_width_m,
        )
        p = np.where(centre_in, model.detection_probability(h_px, vis), 0.0)
    else:
        uv_true, vis, p = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
        h_px = w_px = np.zeros(0)
    return draw_frame(cam, model, pan, tilt, zoom, target_ids, pos, uv_true, h_px, w_px, vis, p, rng,
                       focus_distance_m, autofocus)


def draw_frame(cam: PtzCamera, model: DetectionModel, pan: float, tilt: float, zoom: float,
               target_ids: list[str], pos: FloatArray, uv_true: FloatArray, h_px: FloatArray,
               w_px: FloatArray, vis: FloatArray, p: FloatArray, rng: np.random.Generator,
               focus_distance_m: float | None, autofocus: bool) -> FrameDetections:
    """The random half of simulate_frame (steps 3-5) from the frame's geometry (M targets): every draw
    of a frame, in one order, so that simulate_frame and simulate_frames give the same detections."""
    M = len(pos)
    if M:
        detected = rng.random(M) < p
        if focus_distance_m is None and autofocus:
            focus_distance_m = autofocus_from(cam, pos, uv_true, vis)
    else:
        detected = np.zeros(0, dtype=bool)
    idx = np.flatnonzero(detected)
    R = noise_covariance_px2(cam, model, pan, tilt, zoom, pos[idx], focus_distance_m)
    noise = np.sqrt(R[:, DIAG, DIAG]) * rng.standard_normal((len(idx), 2))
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
