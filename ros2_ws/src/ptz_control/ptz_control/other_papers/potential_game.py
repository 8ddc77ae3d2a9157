"""Distributed PTZ control as a potential game (Ding, Morye, Farrell & Roy-Chowdhury), ROS-free.

Each camera C_i picks a setting a_i from its discrete candidate set.  The global potential is the
Bayesian value V(a) = E[Phi(a)] over the predicted target positions (Eq. 15-16), estimated with a
fixed set of K samples per target drawn from N(p^, P_pp^-) (the same samples for every setting within
a cycle, so V is a deterministic function of a), where

  Phi(a)  = U_T(a) + g(U_T) sum_j w_j U_I^j(a)                                   (Eq. 13)
  U_T(a)  = 1/N_T sum_j trace(J^{j+}),  J^{j+} = (P^{j-})^-1 + sum_i H_i^T Q_i^-1 H_i  (Eq. 7-8)
  U_I^j   = max_i m_theta m_r                                                   (Eq. 12)
  g(U_T)  = 1 / (1 + exp(kappa (P_bar - U_T)))                                  (Eq. 14)

the sum over i running over the cameras whose view holds target j's sample (and not occluded).
The view-angle coefficient m_theta (Eq. 9-10) is read as (|theta_bar - theta_p| - |theta_bar - theta_n|) /
|theta_bar - theta_p| when the new angle theta_n is closer to the desired theta_bar than the best previous
one theta_p (else 0), theta the angle between the target's heading (velocity above 0.1 m/s, else no
imaging value) and the target-to-camera vector; the resolution coefficient m_r (Eq. 11) rises linearly
from r_min to r_bar (face height in px, the top 0.4 m of the person) and falls linearly beyond r_bar
(the text: increasing up to the threshold, then decreasing).  The local utility is
U_i(a_i) = V(a) - V(a_-i) (Eq. 17), V(a_-i) the value without camera i: an exact potential game, so
every strict best response raises V.  ``best_response_rounds`` runs Algorithm 1 in rounds (each camera
in turn changes only for a gain above ``min_gain``) until a round without changes or the round bound.

Shapes: C cameras, A_i candidates of camera i, M targets, K samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_control.other_papers.game_protocol import play_in_process
from ptz_control.settings_policy import SettingsPolicy
from ptz_control.views import zoom_onto_person
from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_core.occlusion import StaticOccluders

GROUND_IDX = np.array([0, 1, 3, 4])  # [x, y, vx, vy] of the tracker state (the paper's 2D state)


@dataclass
class GameConfig:
    """Tunables (Ding et al. section III-B; paper values where given)."""

    zoom_levels: tuple[float, ...] = (1.0, 2.0, 4.0, 8.0)
    pixel_noise_px: float = 1.0  # Q_i of Eq. 5 = sigma^2 I2
    n_samples: int = 16  # K samples of the predicted position (Eq. 16)
    kappa: float = 0.05  # kappa_g of Eq. 14 (1 / U_T units)
    p_bar: float = 100.0  # tracking threshold P_bar on U_T (1/m^2: ~ sigma 0.1 m per axis)
    imaging_weight: float = 100.0  # w^j of Eq. 13, the same for all targets
    r_min_px: float = 20.0  # r_ of Eq. 11: face height in px
    r_bar_px: float = 80.0  # r_bar of Eq. 11
    face_m: float = 0.4  # the face is the top 0.4 m of the person (section IV)
    theta_bar_rad: float = 0.0  # desired view angle: frontal (section III-C)
    min_speed_m_s: float = 0.1  # heading known only above this speed (section IV)
    max_rounds: int = 10  # round bound per cycle
    min_gain: float = 1e-9  # a camera changes only for a larger gain (strict improvement)
    q: float = 1.0  # PV process noise for the prediction to the next imaging instant
    max_range_m: float = 80.0
    seed: int = 7


@dataclass
class CameraTerms:
    """Per-camera precomputation of one cycle: candidates (A, 3), and per candidate, target, sample:
    seen (A, M, K) bool, info_trace (A, M, K) trace(H^T Q^-1 H), imaging (A, M, K) m_theta m_r."""

    candidates: np.ndarray
    seen: np.ndarray
    info_trace: np.ndarray
    imaging: np.ndarray


@dataclass
class GameState:
    """One cycle's game: the terms of every camera and the prior information of every target."""

    terms: list[CameraTerms]
    prior_trace: np.ndarray  # (M,) trace of (P^-)^-1 on the ground state
    n_samples: int
    config: GameConfig = field(repr=False, default_factory=GameConfig)

    # -- the potential -----------------------------------------------------------------------------
    def _sums(self, choice: Sequence[int], skip: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Sum of info traces (M, K) and max imaging (M, K) of the chosen settings, without camera `skip`."""
        M = self.prior_trace.size
        info = np.zeros((M, self.n_samples))
        img = np.zeros((M, self.n_samples))
        for i, a in enumerate(choice):
            if i == skip or a < 0:
                continue
            t = self.terms[i]
            info += np.where(t.seen[a], t.info_trace[a], 0.0)
            img = np.maximum(img, np.where(t.seen[a], t.imaging[a], 0.0))
        return info, img

    def _phi(self, info: np.ndarray, img: np.ndarray) -> np.ndarray:
        """Phi per sample (..., M, K) -> (..., K) (Eq. 8, 12-14)."""
        cfg = self.config
        if info.shape[-2] == 0:
            return np.zeros((*info.shape[:-2], self.n_samples))
        UT = (self.prior_trace[:, None] + info).mean(axis=-2)  # (..., K)
        g = 1.0 / (1.0 + np.exp(np.clip(cfg.kappa * (cfg.p_bar - UT), -60, 60)))
        return UT + g * cfg.imaging_weight * img.sum(axis=-2)

    def value(self, choice: Sequence[int], skip: int | None = None) -> float:
        """V(a) (Eq. 15-16): mean of Phi over the K samples; skip a camera for V(a_-i)."""
        info, img = self._sums(choice, skip)
        return float(self._phi(info, img).mean())

    def local_utilities(self, i: int, choice: Sequence[int]) -> np.ndarray:
        """U_i(b_i) = V(b_i, a_-i) - V(a_-i) for every candidate b_i of camera i (Eq. 17), (A_i,)."""
        info, img = self._sums(choice, skip=i)
        t = self.terms[i]
        info_all = info[None] + np.where(t.seen, t.info_trace, 0.0)
        img_all = np.maximum(img[None], np.where(t.seen, t.imaging, 0.0))
        v_all = self._phi(info_all, img_all).mean(axis=-1)
        return v_all - float(self._phi(info, img).mean())

    def best_response(self, i: int, choice: Sequence[int]) -> int:
        """Algorithm 1 for camera i: its best candidate, keeping the current one unless strictly better."""
        u = self.local_utilities(i, choice)
        best = int(np.argmax(u))
        cur = choice[i]
        if cur >= 0 and u[best] <= u[cur] + self.config.min_gain:
            return cur
        return best

    def best_response_rounds(
        self, choice: Sequence[int], max_rounds: int | None = None
    ) -> tuple[list[int], list[float], bool]:
        """Rounds of sequential best responses.  -> (choice, V per round (first = start), converged)."""
        a = list(choice)
        rounds = self.config.max_rounds if max_rounds is None else max_rounds
        values = [self.value(a)]
        for _ in range(rounds):
            changed = False
            for i in range(len(self.terms)):
                b = self.best_response(i, a)
                if b != a[i]:
                    a[i] = b
                    changed = True
            values.append(self.value(a))
            if not changed:
                return a, values, True
        return a, values, False


# ----------------------------------------------------------------------------- building a cycle


def view_angle_coefficient(theta_new: np.ndarray, theta_prev: np.ndarray, theta_bar: float) -> np.ndarray:
    """m_theta (Eq. 10, read as the relative improvement towards theta_bar), elementwise."""
    prev = np.abs(theta_bar - theta_prev)
    new = np.abs(theta_bar - theta_new)
    return np.where(new < prev, (prev - new) / np.maximum(prev, 1e-9), 0.0)


def resolution_coefficient(r_px: np.ndarray, r_min: float, r_bar: float) -> np.ndarray:
    """m_r (Eq. 11): 0 below r_min, linear up to 1 at r_bar, then linear down to 0 at 2 r_bar - r_min."""
    r = np.asarray(r_px, float)
    span = max(r_bar - r_min, 1e-9)
    up = (r - r_min) / span
    down = 1.0 - (r - r_bar) / span
    return np.clip(np.where(r <= r_bar, up, down), 0.0, 1.0)


def camera_candidates(
    cam: PtzCamera,
    target_pos: np.ndarray,
    zoom_levels: Sequence[float],
    current: np.ndarray | None,
    max_range_m: float,
) -> np.ndarray:
    """(A, 3): look at each target and at their centroid at each zoom level, a framing of each target,
    the current setting.  Only reachable targets within range are considered."""
    out = []
    if current is not None:
        out.append(np.asarray(current, float)[None])
    pos = np.asarray(target_pos, float).reshape(-1, 3)
    if pos.shape[0]:
        d = np.linalg.norm(pos - cam.position_m, axis=-1)
        pos = pos[d <= max_range_m]
    if pos.shape[0]:
        pts = np.concatenate([pos, pos.mean(axis=0, keepdims=True)])
        pan, tilt = cam.look_at(pts)
        zooms = np.unique(np.clip(zoom_levels, *cam.zoom_limits))
        P, T, Z = np.repeat(pan, zooms.size), np.repeat(tilt, zooms.size), np.tile(zooms, pan.size)
        out.append(np.stack(cam.clip_setting(P, T, Z), -1))
        out += [zoom_onto_person(cam, p)[None] for p in pos]
    if not out:
        out.append(np.array([cam.clip_setting(0.0, 0.0, cam.zoom_limits[0])], float))
    return np.concatenate(out)


def build_game(
    cameras: Sequence[PtzCamera],
    rois: Sequence[ROIEstimate],
    config: GameConfig,
    dt_s: float,
    current: np.ndarray | None = None,
    best_angle_rad: dict[str, float] | None = None,
    occluders: StaticOccluders | None = None,
    heights_m: np.ndarray | None = None,
) -> GameState:
    """Precompute every camera's terms for one cycle (each node does this for all cameras: it needs the
    others' contributions for V(a) and V(a_-i))."""
    cfg = config
    motion = MotionModel("PV", q=cfg.q)
    M = len(rois)
    K = cfg.n_samples
    rng = np.random.default_rng(cfg.seed)
    z = rng.standard_normal((K, 2))
    if M:
        x = np.array([r.x for r in rois], float)
        P = np.array([r.P for r in rois], float)
        x, P = kalman.predict(x, P, motion.F(dt_s), motion.Q(dt_s))
        Pg = P[:, GROUND_IDX[:, None], GROUND_IDX[None, :]]
        prior_trace = np.trace(np.linalg.inv(Pg + 1e-12 * np.eye(4)), axis1=-2, axis2=-1)
        lam, V = np.linalg.eigh(Pg[:, :2, :2])
        L = V * np.sqrt(np.maximum(lam, 0.0))[:, None, :]
        samples = np.repeat(x[:, None, :3], K, axis=1)
        samples[..., :2] += np.einsum("mij,kj->mki", L, z)  # (M, K, 3) ground-plane samples (Eq. 16)
        vel = x[:, 3:5]
        means = x[:, :3]
    else:
        prior_trace = np.zeros(0)
        samples = np.zeros((0, K, 3))
        vel = np.zeros((0, 2))
        means = np.zeros((0, 3))
    heights = np.full(M, 1.8) if heights_m is None else np.asarray(heights_m, float)
    speed = np.linalg.norm(vel, axis=-1)
    heading_ok = speed > cfg.min_speed_m_s
    heading = np.where(heading_ok[:, None], vel / np.maximum(speed, 1e-9)[:, None], 0.0)
    prev = np.array([(best_angle_rad or {}).get(r.id, np.pi) for r in rois], float)
    terms = []
    for i, cam in enumerate(cameras):
        cur = None if current is None else current[i]
        cands = camera_candidates(cam, means, cfg.zoom_levels, cur, cfg.max_range_m)
        A = cands.shape[0]
        if M == 0:
            e = np.zeros((A, 0, K))
            terms.append(CameraTerms(cands, e.astype(bool), e, e))
            continue
        flat = samples.reshape(-1, 3)
        seen = cam.in_frustum(flat, cands[:, 0], cands[:, 1], cands[:, 2]).reshape(A, M, K)
        if occluders is not None and not occluders.empty:
            hidden = occluders.segments_blocked(cam.position_m, samples)
            seen &= ~hidden[None]
        J = cam.jacobian(flat, cands[:, 0], cands[:, 1], cands[:, 2]).reshape(A, M, K, 2, 3)[..., :2]
        J = np.where(np.isfinite(J), J, 0.0)
        info_trace = (J**2).sum(axis=(-1, -2)) / cfg.pixel_noise_px**2  # trace(H^T Q^-1 H) (Eq. 7)
        # imaging utility (Eq. 9-12): face at the top face_m of the person
        face = samples.copy()
        face[..., 2] += heights[:, None] / 2.0 - cfg.face_m / 2.0
        to_cam = cam.position_m - face  # target -> camera (theta = 0: walking towards the camera)
        dist = np.linalg.norm(to_cam, axis=-1)
        cos_t = np.einsum("mki,mi->mk", to_cam[..., :2], heading) / np.maximum(
            np.linalg.norm(to_cam[..., :2], axis=-1), 1e-9
        )
        theta = np.arccos(np.clip(cos_t, -1.0, 1.0))  # (M, K)
        m_theta = np.where(
            heading_ok[:, None], view_angle_coefficient(theta, prev[:, None], cfg.theta_bar_rad), 0.0
        )
        r_px = cam.focal_px(cands[:, 2])[:, None, None] * cfg.face_m / np.maximum(dist, 0.1)[None]
        face_in = cam.in_frustum(face.reshape(-1, 3), cands[:, 0], cands[:, 1], cands[:, 2]).reshape(A, M, K)
        imaging = np.where(
            face_in, m_theta[None] * resolution_coefficient(r_px, cfg.r_min_px, cfg.r_bar_px), 0.0
        )
        terms.append(CameraTerms(cands, seen, info_trace, imaging))
    return GameState(terms=terms, prior_trace=prior_trace, n_samples=K, config=cfg)


class ViewAngleMemory:
    """theta^{j_p} of Eq. 10 per target: the best view angle captured so far at a useful resolution,
    the ``best_angle_rad`` a cycle's game is built with (the policy's and every game node's)."""

    def __init__(self, cameras: Sequence[PtzCamera], config: GameConfig) -> None:
        self.cameras = list(cameras)
        self.config = config
        self.best_angle_rad: dict[str, float] = {}

    def record(self, game: GameState, choice: Sequence[int], rois: Sequence[ROIEstimate]) -> None:
        """Remember the view angles of the targets the chosen settings image (``game`` built from rois)."""
        cfg = self.config
        for j, r in enumerate(rois):
            v = r.x[3:5]
            sp = float(np.linalg.norm(v))
            if sp <= cfg.min_speed_m_s:
                continue
            for i, a in enumerate(choice):
                t = game.terms[i]
                if t.imaging[a, j, 0] > 0:
                    cam = self.cameras[i]
                    d = cam.position_m[:2] - r.x[:2]
                    th = float(np.arccos(np.clip(d @ v / max(np.linalg.norm(d) * sp, 1e-9), -1, 1)))
                    if abs(th - cfg.theta_bar_rad) < abs(
                        self.best_angle_rad.get(r.id, np.pi) - cfg.theta_bar_rad
                    ):
                        self.best_angle_rad[r.id] = th


class PotentialGamePolicy(SettingsPolicy):
    """Centralised simulation of the game (the same computation every game node runs), for evaluation.

    Per cycle: build the game, start from the current settings, best-response rounds to convergence.
    ``last_values`` holds V after each round; ``last_converged`` whether a round ended without change.
    """

    name = "potential_game"

    def setup(self, game: GameConfig | None = None, **game_fields: Any) -> None:
        """Its tunables (a GameConfig, or GameConfig's fields); the samples of the predicted positions
        (Eq. 16) are drawn from the run's seed unless a seed is given."""
        self.game = game or GameConfig(**{"seed": self.seed, **game_fields})

    def reset(self) -> None:
        super().reset()
        self.view_angles = ViewAngleMemory(self.cameras, self.game)
        self.last_values: list[float] = []
        self.last_converged = True
        self.last_rounds = 0

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """One cycle of the game nodes' protocol (ptz_control.other_papers.game_protocol), players in
        process."""
        games: list[GameState] = []

        def build(settings: np.ndarray) -> GameState:
            if not games:  # every player builds the same game: build it once
                games.append(build_game(self.cameras, rois, self.game, self.dt_s, settings,
                                        self.view_angles.best_angle_rad, self.occluders))
            return games[0]

        outcomes = play_in_process(self.camera_ids, current, build, self.game.max_rounds)
        game, choices = games[0], outcomes[0].choices
        values = [game.value(c) for c in choices]
        self.last_values, self.last_converged = values, outcomes[0].converged
        self.last_rounds = outcomes[0].rounds
        out = np.array([o.setting for o in outcomes])
        self.view_angles.record(game, choices[-1], rois)
        return out, values[-1]
