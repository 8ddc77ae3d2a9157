"""Mutual-information camera control of Sommerlade & Reid 2010, vectorised.

Two information gains per candidate setting a of a camera (section III, Eq. 1):

- Tracking (section V): every target's predicted covariance P- is updated by the expected-visibility
  mixture P+ = w (I - K H) P- + (1 - w) P- (Eq. 8, = ptz_core.kalman.update_covariance with
  success_prob = w), w the fraction of samples of the predicted position inside the view and not
  occluded (Eq. 7); cameras update sequentially (Eq. 6).  The gain is I_T = 1/2 log(|P-| / |P+|),
  summed over all targets (every camera considers every target, section V-A; Eq. 9 up to its
  constant factor, which the normalisation of Eq. 12 removes).
- Exploration (section IV): a grid of ground cells, each with a birth-death existence probability
  p(e(t)) = (alpha - 0.5) exp(-lambda t) + 0.5 since it was last observed (Eq. 2); a detector whose
  true/false positive rates depend on the person's image height (i.e. on zoom, Eq. 3, Fig. 1a); the
  gain of C conditionally independent detections of a cell is H({d}) - sum_c H^(d_c | e) (Eq. 4-5),
  computed exactly on the joint outcome table (up to ``max_joint_cameras`` per cell).

Combined utility (Eq. 12): U = zeta I_T / I_T,max + (1 - zeta) I_N / I_N,max.  The normalisers are the
largest single-camera gains available this cycle (the paper's a-priori bounds are scene constants; the
per-cycle maxima keep both terms in [0, 1] whatever the scene).  Search: each camera's discrete
candidate set (look-at points on a ground lattice, at the targets and their centroid, times N zoom levels,
plus a framing of each target); coordination is sequential greedy (camera k maximises its gain given the
choices of cameras 0..k-1); ``coordination="independent"`` lets every camera maximise alone (the paper's
"MI, ind." row of Fig. 5).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_control.settings_policy import SettingsPolicy
from ptz_control.views import ground_grid, zoom_onto_person
from ptz_core import kalman
from ptz_core.motion import MotionModel

GROUND_IDX = np.array([0, 1, 3, 4])
"""Indices of [x, y, vx, vy] in the tracker's [x, y, z, vx, vy, vz] state (ground-plane tracking)."""


def binary_entropy(p: np.ndarray) -> np.ndarray:
    """H(p) in nats, elementwise (0 log 0 = 0)."""
    p = np.clip(np.asarray(p, float), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(np.where(p > 0, p * np.log(p), 0.0) + np.where(p < 1, (1 - p) * np.log(1 - p), 0.0))
    return h


def existence_probability(alpha: np.ndarray, t_since_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Birth-death prior of Eq. 2: p(e(t)) = (alpha - 0.5) exp(-lambda t) + 0.5."""
    return (np.asarray(alpha, float) - 0.5) * np.exp(-rate_hz * np.asarray(t_since_s, float)) + 0.5


@dataclass
class DetectorModel:
    """Zoom-dependent detector (section IV-B, Fig. 1a): rates as functions of the person's image height.

    p(d=1 | e=1) peaks at ``favoured_height_px`` (a log-normal bump within ``true_positive`` (min, max));
    p(d=1 | e=0) rises at high resolution within ``false_positive`` (min, max) (false positives on
    large images, Fig. 1a's decline).
    """

    favoured_height_px: float = 120.0
    log_width: float = 0.8
    true_positive: tuple[float, float] = (0.05, 0.95)
    false_positive: tuple[float, float] = (0.02, 0.25)
    fp_height_px: float = 500.0

    def rates(self, height_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p(d|e=1), p(d|e=0)) of the image heights (...,) px."""
        h = np.maximum(np.asarray(height_px, float), 1e-3)
        bump = np.exp(-0.5 * (np.log(h / self.favoured_height_px) / self.log_width) ** 2)
        (tp_min, tp_max), (fp_min, fp_max) = self.true_positive, self.false_positive
        tp = tp_min + (tp_max - tp_min) * bump
        fp = fp_min + (fp_max - fp_min) / (
            1.0 + np.exp(-(h - self.fp_height_px) / (0.2 * self.fp_height_px))
        )
        return tp, fp

    def mutual_information(self, p_e: np.ndarray, height_px: np.ndarray) -> np.ndarray:
        """I_z(e; d) = H(d) - H(d | e) of one detection (Eq. 3), nats."""
        tp, fp = self.rates(height_px)
        pd = p_e * tp + (1 - p_e) * fp
        return binary_entropy(pd) - (p_e * binary_entropy(tp) + (1 - p_e) * binary_entropy(fp))


class ExplorationGrid:
    """Ground cells with the birth-death existence model (Eq. 2) and joint detection tables (Eq. 4-5)."""

    def __init__(
        self, extent_m: np.ndarray, cell_m: float, z_m: float, rate_hz: float, alpha0: float = 0.5
    ) -> None:
        ext = np.asarray(extent_m, float)
        self.cells_m = ground_grid(ext, cell_m, z_m)  # (G, 3), x-major
        self.nx = np.arange(ext[0] + cell_m / 2, ext[1], cell_m).size
        self.ny = np.arange(ext[2] + cell_m / 2, ext[3], cell_m).size
        self.origin_m = ext[[0, 2]]
        self.cell_m = float(cell_m)
        self.rate_hz = float(rate_hz)
        G = self.cells_m.shape[0]
        self.alpha = np.full(G, float(alpha0))
        self.t_obs_s = np.full(G, -np.inf)  # time of the last observation

    def prior(self, t_s: float) -> np.ndarray:
        """(G,) existence probability now (Eq. 2); never-observed cells are maximally uncertain."""
        dt = np.where(np.isfinite(self.t_obs_s), t_s - self.t_obs_s, np.inf)
        return existence_probability(self.alpha, np.maximum(dt, 0.0), self.rate_hz)

    def observe(
        self, t_s: float, idx: np.ndarray, tp: np.ndarray, fp: np.ndarray, detected: np.ndarray
    ) -> None:
        """Bayes update of observed cells idx (K,) with a detection outcome each; resets t (Eq. 2's alpha)."""
        p = self.prior(t_s)[idx]
        like1 = np.where(detected, tp, 1 - tp)
        like0 = np.where(detected, fp, 1 - fp)
        post = p * like1 / np.maximum(p * like1 + (1 - p) * like0, 1e-300)
        self.alpha[idx] = post
        self.t_obs_s[idx] = t_s


def joint_gain(p_e: np.ndarray, a1: np.ndarray, a0: np.ndarray, tp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Extra information of one more detection given the previous ones' joint outcome table (Eq. 4-5).

    p_e (...,) prior; a1, a0 (..., T) probabilities of the previous outcomes given e = 1 / 0 (zero-padded);
    tp, fp (...,) the new camera's rates.  Returns H(D, d) - H(D) - H^(d | e), nats.
    """

    def H(b1: np.ndarray, b0: np.ndarray) -> np.ndarray:
        q = p_e[..., None] * b1 + (1 - p_e[..., None]) * b0
        with np.errstate(divide="ignore", invalid="ignore"):
            return -np.where(q > 0, q * np.log(q), 0.0).sum(axis=-1)

    n1 = np.concatenate([a1 * tp[..., None], a1 * (1 - tp[..., None])], axis=-1)
    n0 = np.concatenate([a0 * fp[..., None], a0 * (1 - fp[..., None])], axis=-1)
    cond = p_e * binary_entropy(tp) + (1 - p_e) * binary_entropy(fp)
    return H(n1, n0) - H(a1, a0) - cond


@dataclass
class MiConfig:
    """Tunables of the MI policy (experiments of section VII where the paper gives them)."""

    zeta: float = 0.75  # Eq. 12 weight of tracking vs exploration (Fig. 5 uses 0.75)
    coordination: str = "sequential"  # or "independent"
    zoom_levels: tuple[float, ...] = (1.0, 2.0, 4.0, 8.0)  # N zoom steps (section IV-D)
    look_spacing_m: float = 8.0  # ground lattice of look-at points
    cell_m: float = 1.0  # exploration cells (section VII: 1 m x 1 m)
    birth_rate_hz: float = 0.02  # lambda of Eq. 2 per cell
    pixel_noise_px: float = 1.0  # "one pixel at smallest zoom" (section VII)
    person_height_m: float = 1.8  # image height of a person in a cell, for the detector model
    n_samples: int = 12  # samples of the predicted position for the expected visibility (Eq. 7)
    max_joint_cameras: int = 3  # exact joint tables up to this many cameras per cell
    max_range_m: float = 80.0
    q: float = 1.0  # PV process noise of the prediction to the next cycle (m^2/s^3)
    frame_targets: bool = True  # add a framing setting per target to the candidates
    max_cells: int = 600  # large sites get coarser cells (compute bound: candidates x cells per camera)
    max_look_points: int = 40  # and a coarser look-at lattice

    def __post_init__(self) -> None:
        if not 0.0 <= self.zeta <= 1.0:
            raise ValueError("zeta must be in [0, 1]")
        if self.coordination not in ("sequential", "independent"):
            raise ValueError("coordination must be 'sequential' or 'independent'")


class MiPolicy(SettingsPolicy):
    """Mutual-information control (see module docstring); ``mi`` holds its own tunables (MiConfig,
    or its fields as keyword arguments)."""

    name = "mi_2010"

    def setup(
        self, mi: MiConfig | None = None, detector: DetectorModel | None = None, **mi_fields: Any
    ) -> None:
        """Its tunables (a MiConfig, or MiConfig's fields) and the detector model."""
        self.mi = mi or MiConfig(**mi_fields)
        self.detector = detector or DetectorModel()
        self.motion = MotionModel("PV", q=self.mi.q)
        rng = np.random.default_rng(12345)
        self._z = rng.standard_normal((self.mi.n_samples, 3))  # fixed samples: V is deterministic per cycle
        self._z[:, 2] *= 0.2
        self.last_gains: dict[str, np.ndarray] = {}

    def reset(self) -> None:
        super().reset()
        cfg = self.mi
        ext = self.extent_m
        area = (ext[1] - ext[0]) * (ext[3] - ext[2])
        self.cell_m = max(cfg.cell_m, float(np.sqrt(area / max(cfg.max_cells, 1))))
        self.look_spacing_m = max(cfg.look_spacing_m, float(np.sqrt(area / max(cfg.max_look_points, 1))))
        self.grid = ExplorationGrid(self.extent_m, self.cell_m, self.ground_z_m, cfg.birth_rate_hz)
        G = self.grid.cells_m.shape[0]
        self._cell_hidden = np.zeros((len(self.cameras), G), bool)
        if not self.occluders.empty:
            for k, cam in enumerate(self.cameras):
                self._cell_hidden[k] = self.occluders.segments_blocked(
                    cam.position_m, self.grid.cells_m + np.array([0.0, 0.0, 0.9])
                )
        self._lattice = ground_grid(self.extent_m, self.look_spacing_m, self.ground_z_m + 0.9)

    # -- candidates -----------------------------------------------------------------------------
    def candidates(self, k: int, target_pos: np.ndarray) -> np.ndarray:
        """(A, 3) candidate settings of camera k: look-at points x zoom levels, plus target framings."""
        cam = self.cameras[k]
        parts = [self._lattice]
        if target_pos.shape[0]:
            parts += [target_pos, target_pos.mean(axis=0, keepdims=True)]
        pts = np.concatenate(parts)
        d = np.linalg.norm(pts - cam.position_m, axis=-1)
        pts = pts[(d <= self.mi.max_range_m) & (d > 0.5)]
        zooms = np.unique(np.clip(self.mi.zoom_levels, *cam.zoom_limits))
        pan, tilt = cam.look_at(pts)
        ok = cam.within_limits(pan, tilt, cam.zoom_limits[0])
        pan, tilt = pan[ok], tilt[ok]
        P = np.repeat(pan, zooms.size)
        T = np.repeat(tilt, zooms.size)
        Z = np.tile(zooms, pan.size)
        cands = [np.stack([P, T, Z], -1)]
        if self.mi.frame_targets:
            cands += [zoom_onto_person(cam, p)[None] for p in target_pos]
        out = np.concatenate(cands) if cands else np.zeros((0, 3))
        if out.shape[0] == 0:
            out = np.array([cam.clip_setting(0.0, 0.0, cam.zoom_limits[0])], float)
        return out

    # -- per-camera terms ------------------------------------------------------------------------
    def _visibility(self, k: int, cands: np.ndarray, samples: np.ndarray, hidden: np.ndarray) -> np.ndarray:
        """Expected visibility w (A, M) of Eq. 7: fraction of samples (M, K, 3) in view, unoccluded."""
        cam = self.cameras[k]
        M, K = samples.shape[:2]
        inf = cam.in_frustum(samples.reshape(-1, 3), cands[:, 0], cands[:, 1], cands[:, 2]).reshape(-1, M, K)
        return (inf & ~hidden[None]).mean(axis=-1)

    def _cell_terms(self, k: int, cands: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cells seen (A, G) and the detector rates (A, G) there for camera k's candidates."""
        cam = self.cameras[k]
        cells = self.grid.cells_m
        seen = cam.in_frustum(cells, cands[:, 0], cands[:, 1], cands[:, 2]) & ~self._cell_hidden[k][None]
        D = np.linalg.norm(cells - cam.position_m, axis=-1)
        h_px = cam.focal_px(cands[:, 2])[:, None] * self.mi.person_height_m / np.maximum(D, 0.1)[None]
        tp, fp = self.detector.rates(h_px)
        return seen, tp, fp

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        cfg = self.mi
        C = len(self.cameras)
        dt = self.dt_s
        M = len(rois)
        if M:
            x = np.array([r.x for r in rois], float)
            P = np.array([r.P for r in rois], float)
            x, P_pred = kalman.predict(x, P, self.motion.F(dt), self.motion.Q(dt))
            pos = x[:, :3]
            lam, V = np.linalg.eigh(P_pred[:, :3, :3])
            L = V * np.sqrt(np.maximum(lam, 0.0))[:, None, :]  # (M, 3, 3), L L^T = P_pos
            samples = pos[:, None, :] + np.einsum("mij,kj->mki", L, self._z)  # (M, K, 3)
            # ground-plane state [x, y, vx, vy] (section V: motion in ground-plane coordinates)
            P_pred = P_pred[:, GROUND_IDX[:, None], GROUND_IDX[None, :]]
        else:
            pos = np.zeros((0, 3))
            P_pred = np.zeros((0, 4, 4))
            samples = np.zeros((0, cfg.n_samples, 3))
        p_e = self.grid.prior(t_s)
        Rpix = np.eye(2) * cfg.pixel_noise_px**2
        per_cam = []
        for k, cam in enumerate(self.cameras):
            cands = self.candidates(k, pos)
            hidden = np.zeros(samples.shape[:2], bool)
            if M and not self.occluders.empty:
                hidden = self.occluders.segments_blocked(cam.position_m, samples)
            w = self._visibility(k, cands, samples, hidden) if M else np.zeros((cands.shape[0], 0))
            H = np.zeros((cands.shape[0], M, 2, 4))
            if M:
                J = cam.jacobian(pos, cands[:, 0], cands[:, 1], cands[:, 2])  # (A, M, 2, 3)
                bad = ~np.asarray(np.isfinite(J).all(axis=(-1, -2)))
                w = np.where(bad, 0.0, w)
                H[..., :2] = np.where(bad[..., None, None], 0.0, J[..., :2])
            seen, tp, fp = self._cell_terms(k, cands)
            per_cam.append((cands, w, H, seen, tp, fp))

        def tracking_gain(P_prev: np.ndarray, w: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """Gain (A,) and posterior covariances (A, M, 4, 4) given the prior covariances (M, 4, 4)."""
            if M == 0:
                return np.zeros(w.shape[0]), np.zeros((w.shape[0], 0, 4, 4))
            Pp = np.broadcast_to(P_prev, (w.shape[0], *P_prev.shape))
            Pn = kalman.update_covariance(Pp, H, Rpix, success_prob=w)
            ld0 = np.linalg.slogdet(Pp)[1]
            ld1 = np.linalg.slogdet(Pn)[1]
            return 0.5 * (ld0 - ld1).sum(axis=-1), Pn

        T = 2**cfg.max_joint_cameras
        G = p_e.size

        def explore_gain(
            a1: np.ndarray, a0: np.ndarray, seen: np.ndarray, tp: np.ndarray, fp: np.ndarray
        ) -> np.ndarray:
            """Gain (A,) of each candidate's seen cells given the joint tables a1, a0 (G, T)."""
            A = seen.shape[0]
            ai, gi = np.nonzero(seen)
            room = (
                a1[gi, T // 2 :].sum(axis=-1) + a0[gi, T // 2 :].sum(axis=-1) == 0
            )  # cell has < max cameras
            ai, gi = ai[room], gi[room]
            g = joint_gain(p_e[gi], a1[gi, : T // 2], a0[gi, : T // 2], tp[ai, gi], fp[ai, gi])
            return np.bincount(ai, weights=g, minlength=A)

        a1 = np.zeros((G, T))
        a0 = np.zeros((G, T))
        a1[:, 0] = a0[:, 0] = 1.0
        # pass 1: every camera alone (normalisers of Eq. 12, and the independent variant)
        alone = []
        for _cands, w, H, seen, tp, fp in per_cam:
            alone.append((tracking_gain(P_pred, w, H)[0], explore_gain(a1, a0, seen, tp, fp)))
        IT_max = max((float(g[0].max()) for g in alone), default=0.0)
        IN_max = max((float(g[1].max()) for g in alone), default=0.0)
        z = cfg.zeta

        def utility(gt: np.ndarray, gn: np.ndarray) -> np.ndarray:
            return z * gt / max(IT_max, 1e-12) + (1 - z) * gn / max(IN_max, 1e-12)

        out = np.empty((C, 3))
        P_cur = P_pred
        total_t = total_n = 0.0
        for k, (cands, w, H, seen, tp, fp) in enumerate(per_cam):
            if cfg.coordination == "independent" or k == 0:
                gt, gn = alone[k]
                Pn = tracking_gain(P_cur, w, H)[1] if cfg.coordination == "sequential" else None
            else:
                gt, Pn = tracking_gain(P_cur, w, H)
                gn = explore_gain(a1, a0, seen, tp, fp)
            u = utility(gt, gn)
            best = int(np.argmax(u))
            out[k] = cands[best]
            total_t += float(gt[best])
            total_n += float(gn[best])
            self.last_gains[self.camera_ids[k]] = u
            if cfg.coordination == "sequential":
                if M:
                    assert Pn is not None  # sequential: computed above
                    P_cur = Pn[best]
                cells = np.nonzero(seen[best])[0]
                free = a1[cells, T // 2 :].sum(axis=-1) + a0[cells, T // 2 :].sum(axis=-1) == 0
                cells = cells[free]
                h = T // 2
                t1, f1 = tp[best, cells][:, None], fp[best, cells][:, None]
                a1[cells] = np.concatenate([a1[cells, :h] * t1, a1[cells, :h] * (1 - t1)], axis=-1)
                a0[cells] = np.concatenate([a0[cells, :h] * f1, a0[cells, :h] * (1 - f1)], axis=-1)
        self._commit_observation(t_s, out, pos)
        return out, float(utility(np.array(total_t), np.array(total_n)))

    def _commit_observation(self, t_s: float, settings: np.ndarray, target_pos: np.ndarray) -> None:
        """The chosen views observe their cells: Bayes update with 'detected' = a known target in the cell."""
        cells = self.grid.cells_m
        occupied = np.zeros(cells.shape[0], bool)
        if target_pos.shape[0]:
            ij = np.floor((target_pos[:, :2] - self.grid.origin_m) / self.grid.cell_m).astype(int)
            nx, ny = self.grid.nx, self.grid.ny
            inside = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
            occupied[ij[inside, 0] * ny + ij[inside, 1]] = True
        for k in range(len(self.cameras)):
            seen, tp, fp = self._cell_terms(k, settings[k : k + 1])
            idx = np.nonzero(seen[0])[0]
            if idx.size:
                self.grid.observe(t_s, idx, tp[0, idx], fp[0, idx], occupied[idx])
