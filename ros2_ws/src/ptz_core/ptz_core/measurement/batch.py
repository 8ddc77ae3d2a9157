"""Several cameras exposing at the same instant (the in-process runner's hot path): the geometry of all
cameras in one pass, each frame's draws as simulate_frame makes them, so the frames equal simulate_frame's
exactly."""

from __future__ import annotations

import numpy as np

from ptz_core import surrogate
from ptz_core.camera import FloatArray, PtzCamera, camera_origins, project_in_frustum_many
from ptz_core.measurement.detector import DetectionModel
from ptz_core.measurement.frames import (
    PERSON_WIDTH_M,
    FrameDetections,
    draw_frame,
    simulate_frame,
    view_size_px,
)
from ptz_core.measurement.visibility import visible_samples
from ptz_core.occlusion import StaticOccluders


def _geometry_many(
    cams: list[PtzCamera],
    settings: list[tuple[float, float, float]],
    pos: FloatArray,
    heights: FloatArray | None,
    occluders: StaticOccluders | None,
    dynamic: list[bool],
    centre_only: bool = False,
    models: list[DetectionModel] | None = None,
) -> dict[str, np.ndarray]:
    """Per-camera geometry of M >= 1 people from C cameras at one instant, each value bit-identical to
    the per-camera code (project_in_frustum's scalar path, visibility_from_samples): keys ``uv``
    (C, M, 2) centres, ``centre_in`` (C, M), ``vis`` (C, M) and, with heights (M,), ``h_px``,
    ``w_px`` (C, M) px.  centre_only: visibility only of the people whose centre is in the frustum (0
    for the others).

    Only elementwise operations run batched (their results do not depend on the batch); the matrix
    products of the camera points run per camera as in the single path.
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
        if models is not None:
            rows = zip(cams, models, settings, out["h_px"], strict=True)
            out["h_px"] = np.stack([view_size_px(cam, m, s[2], pos, h) for cam, m, s, h in rows])
        d = Z[:, :M]
        f_np = np.array([cam.focal_px(s[2]) for cam, s in zip(cams, settings, strict=True)])[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            out["w_px"] = np.nan_to_num(np.where(d > 0, f_np * PERSON_WIDTH_M / d, 0.0), nan=0.0)
    # visibility (visibility_from_samples) of every camera at once
    in_view = inside[:, s0:].reshape(C, M, 2, 7)
    if centre_only:
        in_view = in_view & inside[:, :M, None, None]
    widths = None if models is None else np.array([m.occluder_width_m for m in models])
    seen = visible_samples(origins, pos, pts, in_view, occluders, np.array(dynamic), widths)
    out["vis"] = surrogate.cube_visibility_from_samples(seen).mean(axis=-1)
    return out


def simulate_frames(
    cams: list[PtzCamera],
    models: list[DetectionModel],
    settings: list[tuple[float, float, float]],
    target_ids: list[str],
    positions_m: FloatArray,
    heights_m: FloatArray,
    occluders: StaticOccluders | None,
    rngs: list[np.random.Generator],
    autofocus: bool = True,
) -> list[FrameDetections]:
    """simulate_frame for C cameras exposing at the same instant (settings: C (pan, tilt, zoom)):
    exactly the frames of C simulate_frame calls (same values, same draws from each camera's rng),
    with the geometry of all cameras computed in one pass."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0 or not cams:
        return [simulate_frame(c, m, *s, target_ids, pos, heights_m, occluders, r, autofocus=autofocus)
                for c, m, s, r in zip(cams, models, settings, rngs, strict=True)]
    heights = np.broadcast_to(np.asarray(heights_m, dtype=float), (M,))
    g = _geometry_many(cams, settings, pos, heights, occluders, [m.dynamic_occlusion for m in models],
                       models=models)
    focus: list[float | None] = [None] * len(cams)
    if autofocus:  # autofocus_from for every camera at once (it draws nothing)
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
        p = np.where(g["centre_in"][k], model.detection_probability(g["h_px"][k], g["vis"][k]), 0.0)
        frames.append(draw_frame(cam, model, s[0], s[1], s[2], target_ids, pos, g["uv"][k], g["h_px"][k],
                                  g["w_px"][k], g["vis"][k], p, rng, focus[k], False))
    return frames


def centre_in_view_and_visibility_many(
    cams: list[PtzCamera],
    settings: list[tuple[float, float, float]],
    positions_m: FloatArray,
    occluders: StaticOccluders | None = None,
    dynamic: bool = True,
    centre_only: bool = False,
) -> tuple[np.ndarray, FloatArray]:
    """centre_in_view_and_visibility for C cameras at once: (centre in frustum (C, M) bool, visibility
    (C, M)), the same values as C calls; with centre_only the visibility only where the centre is in
    the frustum (0 elsewhere: World.visible_from needs no more)."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    C, M = len(cams), len(pos)
    if M == 0 or C == 0:
        return np.zeros((C, M), dtype=bool), np.zeros((C, M))
    g = _geometry_many(cams, settings, pos, None, occluders, [dynamic] * C, centre_only)
    return g["centre_in"], g["vis"]


def frame_geometry(cam: PtzCamera, model: DetectionModel, pan: float, tilt: float, zoom: float,
                   positions_m: FloatArray, heights_m: FloatArray, occluders: StaticOccluders | None
                   ) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """One frame's deterministic half (no draws): (centre in frustum (M,), visibility (M,), detection
    probability (M,)), the values simulate_frames draws its detections from (evaluation and
    diagnosis re-evaluate logged frames with it)."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0, dtype=bool), np.zeros(0), np.zeros(0)
    heights = np.broadcast_to(np.asarray(heights_m, dtype=float), (M,))
    g = _geometry_many([cam], [(pan, tilt, zoom)], pos, heights, occluders, [model.dynamic_occlusion],
                       models=[model])
    p = np.where(g["centre_in"][0], model.detection_probability(g["h_px"][0], g["vis"][0]), 0.0)
    return g["centre_in"][0], g["vis"][0], p
