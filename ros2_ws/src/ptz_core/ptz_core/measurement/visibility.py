"""Visibility of people from a camera (Ilie & Welch 2012 section 6.1.1): the weighted fraction of each
person's surrogate sample points (two stacked 1 m cubes, 7 points each) that lie in the frustum and are
hidden neither by static solids nor (optionally) by other people's cubes."""

from __future__ import annotations

import numpy as np

from ptz_core import occlusion, surrogate
from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.occlusion import StaticOccluders


def target_visibility(
    cam: PtzCamera, pan: float, tilt: float, zoom: float, positions_m: FloatArray,
    occluders: StaticOccluders | None = None, dynamic: bool = True,
) -> FloatArray:
    """Visible fraction in [0, 1] of each person's surrogate (M,) from one camera setting.

    Both cubes' 7 sample points count with the section 6.1.1 weights (each cube's weights sum to 1;
    the two cubes are averaged); a sample is visible when it is inside the frustum, not behind a
    static solid (occluders: boxes, buildings) and (dynamic=True) not behind another person's cubes.
    """
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0)
    pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
    seen = cam.in_frustum(pts.reshape(-1, 3), pan, tilt, zoom).reshape(M, 2, 7)
    return visibility_from_samples(cam, pos, pts, seen, occluders, dynamic)


def centre_in_view_and_visibility(cam: PtzCamera, pan: float, tilt: float, zoom: float,
                                  positions_m: FloatArray, occluders: StaticOccluders | None = None,
                                  dynamic: bool = True) -> tuple[np.ndarray, FloatArray]:
    """(centre in frustum (M,) bool, target_visibility (M,)) with one projection (world's visible_from)."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    pts = surrogate.sample_points_m(pos)
    _, _, inside = cam.project_in_frustum(np.concatenate([pos, pts.reshape(-1, 3)]), pan, tilt, zoom)
    seen = inside[M:].reshape(M, 2, 7)
    vis = visibility_from_samples(cam, pos, pts, seen, occluders, dynamic)
    return inside[:M], vis


def visibility_from_samples(
    cam: PtzCamera,
    pos: FloatArray,
    pts: FloatArray,
    seen: np.ndarray,
    occluders: StaticOccluders | None,
    dynamic: bool,
    occluder_width_m: float = surrogate.CUBE_SIZE_M,
) -> FloatArray:
    """Visibility (M,) from the sample points pts (M, 2, 7, 3) and their in-frustum flags seen (M, 2, 7);
    other people occlude as boxes occluder_width_m across (surrogate.body_boxes_m)."""
    free = visible_samples(cam.position_m[None], pos, pts, seen[None], occluders, np.array([dynamic]),
                           np.array([occluder_width_m]))[0]
    return surrogate.cube_visibility_from_samples(free).mean(axis=-1)


def visible_samples(
    origins_m: FloatArray,
    pos: FloatArray,
    pts: FloatArray,
    seen: np.ndarray,
    occluders: StaticOccluders | None,
    dynamic: np.ndarray,
    occluder_width_m: np.ndarray | None = None,
) -> np.ndarray:
    """Which in-frustum samples ``seen`` (C, M, 2, 7) of M people (centres pos (M, 3), sample points pts
    (M, 2, 7, 3)) have a free line of sight from the C optical centres origins_m (C, 3): hidden neither
    by a static solid nor (cameras with dynamic (C,) True) by another person's body: its cubes narrowed
    to the camera's occluder_width_m (C,) across (None: the 1 m cubes; surrogate.body_boxes_m).

    Only samples in the frustum are tested; person pairs come from occlusion_pairs (linear in people),
    each then gets the exact slab test (occlusion.segment_box_hits' semantics). A camera's answer does
    not depend on the other cameras passed with it.
    """
    C, M = seen.shape[:2]
    out = seen.copy()
    flat = out.reshape(-1)
    sel = np.flatnonzero(flat)
    if len(sel) == 0:
        return out
    if occluders is not None and not occluders.empty:
        cam_of, sample_of = np.divmod(sel, 14 * M)
        flat[sel] = ~occluders.segments_blocked(origins_m[cam_of], pts.reshape(-1, 3)[sample_of])
    if M > 1 and np.any(dynamic):
        active = seen.any(axis=(2, 3)) & np.asarray(dynamic, dtype=bool)[:, None]
        k, i, j = occlusion_pairs(origins_m, pos, active)
        if len(k):
            if occluder_width_m is None:
                dmin, dmax = surrogate.cube_boxes_m(pos[j])  # (P, 2, 3)
            else:
                dmin, dmax = surrogate.body_boxes_m(pos[j], np.asarray(occluder_width_m, dtype=float)[k])
            hits = occlusion.paired_box_hits(origins_m[k], pts[i].reshape(-1, 14, 3), dmin, dmax)
            blocked = np.zeros((C, M, 14), dtype=bool)
            np.logical_or.at(blocked, (k, i), hits)
            out &= ~blocked.reshape(C, M, 2, 7)
    return out


# Bounds used to cull person pairs before the exact slab test: sample points lie within this distance
# of a person's reference point, and a person's cubes within _BOX_REACH_M of it. A pair (hidden i,
# occluder j) can only hit when j's centre lies within _PAIR_REACH_M of the line of sight to i's
# centre, in front of the camera and not beyond i.
_SAMPLE_REACH_M = float(np.sqrt(0.5**2 + 1.0**2))
_BOX_REACH_M = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))
_PAIR_REACH_M = (_SAMPLE_REACH_M + _BOX_REACH_M) * (1.0 + 1e-9)  # a hair wide of round-off
_AZIMUTH_BINS_MIN = 32


def occlusion_pairs(origins_m: FloatArray, pos: FloatArray, active: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate (camera k, hidden person i, occluder j) triples, each (P,): i active for k (active
    (C, M)), j != i in front of k with its centre within _PAIR_REACH_M of the line of sight k -> i and
    not beyond i (a superset of the pairs whose exact test can hit).

    Linear in people: per camera the people are binned by azimuth, each occluder j entered in the bins
    its reach can cover (half-width asin(reach / horizontal distance): the ground-plane distance of j
    to the line of sight is at most its 3-D distance; and the opposite bins when j, beside a high
    camera, can still lie in front), and each hidden person i meets only the occluders of its own bin;
    the exact distance test then runs on those.
    """
    C, M = active.shape
    empty = np.zeros(0, dtype=np.intp)
    kc, ki = np.nonzero(active)
    if len(kc) == 0 or M < 2:
        return empty, empty, empty
    R = _PAIR_REACH_M
    rel = pos[None, :, :] - origins_m[:, None, :]  # (C, M, 3)
    rel2 = np.add.reduce(rel * rel, axis=-1)
    dist = np.maximum(np.sqrt(rel2), 1e-9)
    reach = np.full(C, -np.inf)
    np.maximum.at(reach, kc, dist[kc, ki] + R)
    oc, oj = np.nonzero(dist - R < reach[:, None])  # occluders that can lie in front of an active person
    nb = max(_AZIMUTH_BINS_MIN, 1 << int(np.ceil(np.log2(max(M, 1)))))
    scale = nb / (2.0 * np.pi)
    phi = np.arctan2(rel[..., 1], rel[..., 0]) + np.pi  # (C, M) in [0, 2 pi)
    phi = np.where(phi >= 2.0 * np.pi, 0.0, phi)
    h = np.hypot(rel[..., 0], rel[..., 1])
    hj = h[oc, oj]
    w = np.arcsin(np.minimum(R / np.maximum(hj, 1e-12), 1.0)) * (1.0 + 1e-9) + 1e-12
    centre = phi[oc, oj]
    lo = np.floor((centre - w) * scale).astype(np.intp)
    n = np.floor((centre + w) * scale).astype(np.intp) - lo + 1
    full = 2 * n >= nb
    # the opposite wedge (j on the far side of the camera, seen from above) only when j can still be in
    # front of some active i: along > 0 there needs |z_i z_j| > h_i h_j cos(w)
    z = np.abs(rel[..., 2])
    z_max, h_min = np.zeros(C), np.full(C, np.inf)
    np.maximum.at(z_max, kc, z[kc, ki])
    np.minimum.at(h_min, kc, h[kc, ki])
    back = ~full & (hj * h_min[oc] * np.cos(w) <= z_max[oc] * z[oc, oj] * (1.0 + 1e-9) + 1e-6)
    # each occluder's bin ranges: the wedge round its azimuth (and the opposite one), or every bin
    start = np.concatenate([np.where(full, 0, lo), (lo + nb // 2)[back]])
    count = np.concatenate([np.where(full, nb, n), n[back]])
    owner = np.concatenate([np.arange(len(oc)), np.flatnonzero(back)])
    e_own, e_off = _expand(count)
    e_key = oc[owner[e_own]] * nb + (start[e_own] + e_off) % nb  # (camera, bin) of every entry
    # the hidden people by (camera, bin); each entry meets the hidden people of its bin
    q_key = kc * nb + np.minimum(np.floor(phi[kc, ki] * scale).astype(np.intp), nb - 1)
    order = np.argsort(q_key, kind="stable")
    q_key = q_key[order]
    first = np.searchsorted(q_key, e_key, side="left")
    p_own, p_off = _expand(np.searchsorted(q_key, e_key, side="right") - first)
    q = order[first[p_own] + p_off]
    k, i, j = kc[q], ki[q], oj[owner[e_own[p_own]]]
    u = rel[k, i] / dist[k, i][:, None]
    along = np.add.reduce(u * rel[k, j], axis=-1)
    perp2 = np.maximum(rel2[k, j] - along * along, 0.0)
    keep = (j != i) & (along > -1e-9) & (along < dist[k, i] + R) & (perp2 < R * R)
    return k[keep], i[keep], j[keep]


def _expand(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For counts (N,): (owner (sum,), offset (sum,)): row r repeated counts[r] times with 0, 1, ..."""
    owner = np.repeat(np.arange(len(counts)), counts)
    offset = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, offset
