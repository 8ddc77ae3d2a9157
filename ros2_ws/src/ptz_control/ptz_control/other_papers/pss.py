"""The PSS quality metric of Ilie, Welch & Macenko 2008 (sections 3-4), vectorised.

For every surrogate point the steady-state covariance P_inf of a Kalman filter that fuses the
cameras seeing the point is the solution of the filter DARE (Eq. 4).  It is computed by the
MacFarlane-Potter-Fath eigenstructure method (Eq. 5-8): the batch measurement information
H^T R^-1 H of the c >= 2 cameras that see the point enters the 2n x 2n discrete Hamiltonian Psi
(Eq. 6); the n eigenvectors of its eigenvalues outside the unit circle give [B; C] (Eq. 7) and
P_inf = B C^-1 (Eq. 8).  sigma_i = sqrt(max eigenvalue) (Eq. 9, of the position block by default:
with a PV state the full matrix mixes m^2 and m^2/s^2); the aggregate is Eq. 10,
PSS = sum over observable points of 1/sigma_i divided by the number of points p (higher is better).

The measurement noise R_k of camera k at a point is the sum of the quality factors of section 4:
  R_k1 = k_D D^2 cos(alpha) I2             distance D and incidence angle alpha (Eq. 11)
  R_k2 = diag((n w cos th)^2, (n h cos th)^2)   sensor size w x h px, off-axis angle th (Eq. 12-13)
  R_k3 = cc^2 I2, cc = a/ps f/(d - f) |D - d|/D  circle of confusion, focus distance d (Eq. 14-15)
plus a small floor so R stays positive definite.  Eq. 11 and 12-13 are used as printed (cos in the
numerator).  Field of view comes from the zoom (hfov = 90 deg / zoom) through the shared camera
model's Jacobian, and points projecting outside the image are clipped (not seen); occlusion is the
shared slab test against static boxes and other people's surrogate cubes, and self-occlusion is a
surface point whose outward normal faces away from the camera.

Shapes: S configurations (settings (S, C, 3) [pan_rad, tilt_rad, zoom]), C cameras, N points.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ptz_core import occlusion, surrogate
from ptz_core.camera import PtzCamera
from ptz_core.measurement import NoiseConstants, NoiseFactors, circle_of_confusion_px, noise_variance_px2
from ptz_core.motion import MotionModel
from ptz_core.occlusion import StaticOccluders

# ----------------------------------------------------------------------------- DARE (Eq. 4-8)


def hamiltonian(A: ArrayLike, Q: ArrayLike, M: ArrayLike) -> np.ndarray:
    """Discrete-time Hamiltonian Psi of Eq. 6 with M = H^T R^-1 H.

    A (..., n, n) invertible, Q (..., n, n), M (..., n, n) -> (..., 2n, 2n).  Iterating
    [B; C] <- Psi [B; C] with P = B C^-1 is exactly the a-priori Riccati recursion of Eq. 4.
    """
    A = np.asarray(A, float)
    Q = np.asarray(Q, float)
    M = np.asarray(M, float)
    shape = np.broadcast_shapes(A.shape, Q.shape, M.shape)
    A, Q, M = (np.broadcast_to(x, shape) for x in (A, Q, M))
    n = shape[-1]
    AiT = np.swapaxes(np.linalg.inv(A), -1, -2)
    QAiT = Q @ AiT
    Psi = np.empty((*shape[:-2], 2 * n, 2 * n))
    Psi[..., :n, :n] = A + QAiT @ M
    Psi[..., :n, n:] = QAiT
    Psi[..., n:, :n] = AiT @ M
    Psi[..., n:, n:] = AiT
    return Psi


def dare_eigenstructure(
    A: ArrayLike,
    Q: ArrayLike,
    H: ArrayLike | None = None,
    R: ArrayLike | None = None,
    M: ArrayLike | None = None,
) -> np.ndarray:
    """Steady-state a-priori covariance P_inf of Eq. 4 by the eigenstructure method (Eq. 6-8).

    Give either H (..., m, n) and R (..., m, m), or the information M = H^T R^-1 H (..., n, n)
    (the batch H^, R^ of Eq. 5 enter only through it).  Batched over leading dims; returns
    (..., n, n).  Needs A invertible and the system detectable / stabilisable (unit-circle
    eigenvalues of Psi make the split of Eq. 7 undefined).
    """
    if M is None:
        if H is None or R is None:
            raise ValueError("give H and R, or M")
        H = np.asarray(H, float)
        RiH = np.linalg.solve(np.asarray(R, float), H)
        M = np.swapaxes(H, -1, -2) @ RiH
    Psi = hamiltonian(A, Q, M)
    n = Psi.shape[-1] // 2
    lam, vec = np.linalg.eig(Psi)
    # characteristic eigenvectors: the n eigenvalues outside the unit circle (the unstable half of
    # the reciprocal pairs lambda, 1/lambda); the recursion converges onto their span.
    order = np.argsort(-np.abs(lam), axis=-1)[..., :n]
    E = np.take_along_axis(vec, order[..., None, :], axis=-1)  # (..., 2n, n)
    B, C = E[..., :n, :], E[..., n:, :]
    # P = B C^-1  <=>  P^T = C^-T B^T
    P = np.swapaxes(np.linalg.solve(np.swapaxes(C, -1, -2), np.swapaxes(B, -1, -2)), -1, -2).real
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def dare_reference(A: ArrayLike, Q: ArrayLike, H: ArrayLike, R: ArrayLike) -> np.ndarray:
    """Test oracle: the same P_inf from scipy.linalg.solve_discrete_are (dual form a=A^T, b=H^T)."""
    from scipy.linalg import solve_discrete_are

    return solve_discrete_are(
        np.asarray(A, float).T, np.asarray(H, float).T, np.asarray(Q, float), np.asarray(R, float)
    )


# ----------------------------------------------------------------------------- configuration


@dataclass
class PssConfig:
    """Tunables of the PSS metric (defaults: 1280 x 720 cameras, people as two 1 m cubes)."""

    order: str = "PV"  # process model of a point (Eq. 2)
    q: float = 1.0  # spectral density of the model's highest derivative (m^2/s^3 for PV)
    dt_s: float = 1.0 / 15.0  # filter step: one camera frame
    distance_coef_px2_per_m2: float = 0.02  # k_D of Eq. 11: 1 px^2 at ~7 m, head-on
    ccd_noise: float = 1.0e-3  # CCDnoise of Eq. 12-13 (fraction of the sensor size)
    pixel_size_m: float = 5.0e-6  # ps of Eq. 14
    f_number: float = 2.8  # aperture a = f / f_number (Eq. 14)
    noise_floor_px2: float = 1.0e-4  # keeps R positive definite when the factors vanish
    occlusion: bool = True  # static boxes + other people's cubes (section 4.1)
    self_occlusion: bool = True  # a surface point facing away from the camera is hidden
    sigma_of: str = "position"  # "position": Eq. 9 on the position block; "full": on all of P
    min_cameras: int = 2  # observability (section 3.2)
    points: str = "surface"  # "surface": exterior face centres + cube centres; "centres": 2 per person
    motion: MotionModel | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.sigma_of not in ("position", "full"):
            raise ValueError("sigma_of must be 'position' or 'full'")
        if self.points not in ("surface", "centres"):
            raise ValueError("points must be 'surface' or 'centres'")
        if self.dt_s <= 0 or self.q <= 0:
            raise ValueError("dt_s and q must be > 0 (Q must be positive definite)")
        if self.min_cameras < 1:
            raise ValueError("min_cameras >= 1")
        if self.motion is None:
            self.motion = MotionModel(self.order, q=self.q)


# exterior face centres of the two stacked cubes: offsets from the person's centre and normals
_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)


def person_points(positions_m: ArrayLike, kind: str = "surface") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surrogate points (section 3.4): positions (M, 3) -> (points (N, 3), normals (N, 3), owner (N,)).

    "surface": per person 10 exterior face centres of the two 1 m cubes (4 sides each, top of the
    upper, bottom of the lower) with outward normals, plus the 2 cube centres (normal 0: never
    self-occluded, incidence factor 1).  "centres": just the 2 cube centres (the 2012 model points).
    """
    pos = np.asarray(positions_m, float).reshape(-1, 3)
    centres = surrogate.cube_centers_m(pos)  # (M, 2, 3)
    offs: list[np.ndarray] = []
    nrms: list[np.ndarray] = []
    if kind == "surface":
        for k in range(2):
            base = surrogate.CUBE_CENTER_OFFSETS_M[k]
            for f in _FACES:
                offs.append(base + 0.5 * f)
                nrms.append(f)
            vz = np.array([0.0, 0.0, -1.0 if k == 0 else 1.0])
            offs.append(base + 0.5 * vz)
            nrms.append(vz)
    off_m = np.array(offs).reshape(-1, 3)
    normals = np.array(nrms).reshape(-1, 3)
    surf = pos[:, None, :] + off_m[None]  # (M, F, 3)
    pts = np.concatenate([surf, centres], axis=1)  # (M, F+2, 3)
    nrm = np.concatenate([np.broadcast_to(normals, surf.shape), np.zeros_like(centres)], axis=1)
    owner = np.repeat(np.arange(pos.shape[0]), pts.shape[1])
    return pts.reshape(-1, 3), nrm.reshape(-1, 3), owner


@dataclass
class PssResult:
    """PSS of S configurations: score (S,) (Eq. 10), sigma_m (S, N) (inf where unobservable),
    n_cameras (S, N) cameras seeing each point, observable (S, N)."""

    score: np.ndarray
    sigma_m: np.ndarray
    n_cameras: np.ndarray
    observable: np.ndarray


# ----------------------------------------------------------------------------- the metric


class PssMetric:
    """PSS of camera configurations for a fixed set of people (positions) and occluders.

    cameras: list of PtzCamera (C); occluders: the site's static solids (boxes, building prisms).
    """

    def __init__(
        self,
        cameras: list[PtzCamera],
        config: PssConfig | None = None,
        occluders: StaticOccluders | None = None,
    ) -> None:
        self.cameras = list(cameras)
        self.config = config or PssConfig()
        self.occluders = occluders if occluders is not None else StaticOccluders()
        model = self.config.motion
        assert model is not None  # PssConfig.__post_init__ sets it
        self.A = model.F(self.config.dt_s)
        self.Q = model.Q(self.config.dt_s)
        self.n = model.state_dim

    # -- geometry that does not depend on the settings --------------------------------------
    def _hidden(
        self, cam: PtzCamera, pts: np.ndarray, normals: np.ndarray, owner: np.ndarray, people_m: np.ndarray
    ) -> np.ndarray:
        """(N,) bool: occluded or self-occluded from the camera's optical centre."""
        cfg = self.config
        hidden = np.zeros(pts.shape[0], bool)
        if cfg.self_occlusion:
            hidden |= np.einsum("ni,ni->n", normals, cam.position_m - pts) < 0.0
        if cfg.occlusion:
            if not self.occluders.empty:
                hidden |= self.occluders.segments_blocked(cam.position_m, pts)
            M = people_m.shape[0]
            if M > 1:
                dmin, dmax = surrogate.cube_boxes_m(people_m)  # (M, 2, 3)
                hits = occlusion.segment_box_hits(
                    cam.position_m, pts, dmin.reshape(-1, 3), dmax.reshape(-1, 3)
                )
                hits = np.asarray(hits.reshape(-1, M, 2).any(axis=-1))  # (N, M)
                hits[np.arange(pts.shape[0]), owner] = False  # own cubes never hide own points
                hidden |= hits.any(axis=-1)
        return hidden

    def measurement_noise(
        self,
        cam: PtzCamera,
        pts: np.ndarray,
        normals: np.ndarray,
        settings: np.ndarray,
        focus_m: np.ndarray | None,
    ) -> np.ndarray:
        """Diagonal of R_k = R_k1 + R_k2 + R_k3 (Eq. 11-15) of the shared noise model (no detector factor),
        incidence from the surface normals: settings (S, 3), focus (S,) -> (S, N, 2) px^2."""
        cfg = self.config
        ray = pts - cam.position_m  # (N, 3)
        D = np.linalg.norm(ray, axis=-1)
        u = ray / np.maximum(D, 1e-9)[:, None]
        nn = np.linalg.norm(normals, axis=-1)
        cos_a = np.where(nn > 0, np.abs(np.einsum("ni,ni->n", normals, -u)) / np.maximum(nn, 1e-12), 1.0)
        axis = cam.optical_axis_map(settings[:, 0], settings[:, 1])  # (S, 3)
        cos_t = np.clip(axis @ u.T, 0.0, 1.0)  # (S, N) off-axis angle
        cc_px = None
        if focus_m is not None:
            f_m = cam.focal_px(settings[:, 2])[:, None] * cfg.pixel_size_m  # (S, 1)
            cc_px = circle_of_confusion_px(D[None], np.asarray(focus_m, float)[:, None], f_m, cfg.f_number,
                                           1.0001, pixel_size_m=cfg.pixel_size_m)  # (S, N)
        constants = NoiseConstants(distance_coef_px2_per_m2=cfg.distance_coef_px2_per_m2,
                                   ccd_noise=cfg.ccd_noise, floor_px2=cfg.noise_floor_px2)
        return noise_variance_px2(D, cos_a, constants, NoiseFactors(detector=False), cos_theta=cos_t,
                                  image_size_px=(cam.width_px, cam.height_px), blur_px=cc_px)

    # -- the metric ----------------------------------------------------------------------------
    def information(
        self, settings: ArrayLike, people_m: ArrayLike, focus_m: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Batch information H^T R^-1 H of the position (Eq. 5), summed over the cameras seeing each point.

        settings (S, C, 3); people_m (M, 3) centres; focus_m None or (S, C) / (C,) m.
        Returns (M_pos (S, N, 3, 3), n_cameras (S, N), points (N, 3)).
        """
        st = np.asarray(settings, float)
        if st.ndim == 2:
            st = st[None]
        S, C = st.shape[:2]
        if len(self.cameras) != C:
            raise ValueError(f"settings have {C} cameras, metric has {len(self.cameras)}")
        people = np.asarray(people_m, float).reshape(-1, 3)
        pts, _nrm, _owner = person_points(people, self.config.points)
        N = pts.shape[0]
        focus = None if focus_m is None else np.broadcast_to(np.asarray(focus_m, float), (S, C))
        info = np.zeros((S, N, 3, 3))
        count = np.zeros((S, N), int)
        for k in range(C):
            ik, sk = self.camera_information(k, st[:, k], people, None if focus is None else focus[:, k])
            info += ik
            count += sk
        return info, count, pts

    def camera_information(
        self, k: int, settings: ArrayLike, people_m: ArrayLike, focus_m: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One camera's share of Eq. 5: settings (S, 3), focus (S,) -> (info (S, N, 3, 3), seen (S, N) bool).

        The batch information is additive over cameras, so a search can cache each camera's share.
        """
        cam = self.cameras[k]
        s = np.asarray(settings, float).reshape(-1, 3)
        people = np.asarray(people_m, float).reshape(-1, 3)
        pts, nrm, owner = person_points(people, self.config.points)
        seen = cam.in_frustum(pts, s[:, 0], s[:, 1], s[:, 2]) & ~self._hidden(cam, pts, nrm, owner, people)
        info = np.zeros((s.shape[0], pts.shape[0], 3, 3))
        if seen.any():
            J = cam.jacobian(pts, s[:, 0], s[:, 1], s[:, 2])  # (S, N, 2, 3)
            focus = None if focus_m is None else np.asarray(focus_m, float)
            r = self.measurement_noise(cam, pts, nrm, s, focus)
            Jw = np.where(seen[..., None, None], J / np.sqrt(r)[..., None], 0.0)
            info = np.swapaxes(Jw, -1, -2) @ Jw
        return info, seen

    def evaluate(
        self, settings: ArrayLike, people_m: ArrayLike, focus_m: ArrayLike | None = None
    ) -> PssResult:
        """PSS (Eq. 10) of configurations settings (S, C, 3) (or (C, 3)) for people at people_m (M, 3)."""
        info, count, _pts = self.information(settings, people_m, focus_m)
        return self.from_information(info, count)

    def from_information(self, info: np.ndarray, count: np.ndarray) -> PssResult:
        """Eq. 6-10 from the summed information (S, N, 3, 3) and camera counts (S, N)."""
        cfg = self.config
        S, N = count.shape
        sigma = np.full((S, N), np.inf)
        obs = count >= cfg.min_cameras
        if obs.any():
            # identical information gives identical P_inf: solve each distinct one once (a search
            # changing one camera leaves most points' information unchanged)
            uniq, inverse = np.unique(info[obs].reshape(-1, 9), axis=0, return_inverse=True)
            Mfull = np.zeros((uniq.shape[0], self.n, self.n))
            assert cfg.motion is not None  # PssConfig.__post_init__ sets it
            pi = cfg.motion.position_index
            Mfull[:, pi[:, None], pi[None, :]] = uniq.reshape(-1, 3, 3)
            P = dare_eigenstructure(self.A, self.Q, M=Mfull)  # (U, n, n)
            if cfg.sigma_of == "position":
                P = P[:, pi[:, None], pi[None, :]]
            lam_max = np.linalg.eigvalsh(P)[:, -1]
            sigma[obs] = np.sqrt(np.maximum(lam_max, 0.0))[inverse.ravel()]  # Eq. 9
        inv = np.where(obs, 1.0 / np.where(obs, sigma, 1.0), 0.0)
        score = inv.sum(axis=1) / max(N, 1)  # Eq. 10
        return PssResult(score=score, sigma_m=sigma, n_cameras=count, observable=obs)

    def __call__(
        self, settings: ArrayLike, people_m: ArrayLike, focus_m: ArrayLike | None = None
    ) -> np.ndarray:
        """Score only: (S,), higher is better."""
        return self.evaluate(settings, people_m, focus_m).score
