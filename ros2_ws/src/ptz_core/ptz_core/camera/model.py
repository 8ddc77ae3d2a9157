"""The one PTZ camera model of ptz-network (shared by simulator, tracker and planner).

Pinhole projection ``Proj = K [Rot | Tr]`` (Ilie & Welch 2012, Eq. 9-13) with the camera's mounting pose
and the pan/tilt rotation applied about the mount's axes, zoom as an x-factor
(``hfov = max_hfov / zoom`` by default; focal-linear or a per-zoom table with ``zoom_model``,
ptz_core.camera.zoom), plumb_bob lens distortion (k1 k2 p1 p2 k3, OpenCV's model, so that real
calibrations can be used; ptz_core.camera.distortion) and the analytic 2x3 measurement Jacobian
``H = d(u', v') / d(x, y, z)`` (Eq. 14) including the distortion.

Frames (docs/CONTRACTS.md):
- map: local ENU, metres.
- mount: the fixed base of the camera; x forward (pan = tilt = 0 looks along +x), y left, z up.
  ``R_map_mount`` maps mount-frame vectors into the map frame (``v_map = R_map_mount @ v_mount``).
- head: the mount rotated by pan about mount z (CCW seen from above), then by tilt about the panned y
  axis with positive tilt looking up (REP-103): ``R_mount_head = Rz(pan) @ Ry(-tilt)``; an
  ``endless_pan`` head has no pan limits, pan wraps to [-pi, pi) and moves the shorter way round.
- optical: z forward, x right, y down (OpenCV). The optical centre sits at ``position_m`` (pan and tilt
  rotate about it; the small offset of a real PTZ head's nodal point is ignored).

All methods broadcast over a leading "settings" shape S: pan, tilt and zoom may be scalars or arrays of
any mutually broadcastable shape S; points are (N, 3). Outputs are S + (N, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ptz_core.camera.distortion import distort, distortion_derivatives, on_monotonic_branch
from ptz_core.camera.rotation import FloatArray, rot_y, rot_z
from ptz_core.camera.zoom import focal_zoom

#: Points closer than this in front of the optical centre (optical z, m) are treated as not projectable.
MIN_DEPTH_M = 1e-6

_SCALAR_TYPES = (float, int, np.floating, np.integer)


def _scalar(a: Any) -> TypeGuard[float]:
    """True for a single PTZ value (the tracker's per-frame case): cheaper than np.ndim for Python floats."""
    return isinstance(a, _SCALAR_TYPES) or np.ndim(a) == 0


def _as_vec(value: ArrayLike, n: int, name: str) -> FloatArray:
    """``value`` as a finite float vector of n elements (ValueError naming the field otherwise)."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} elements, got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def wrap_pi(angle_rad: ArrayLike) -> FloatArray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle_rad, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def normalised_coordinates(Pc: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(1 / Z, X / Z, Y / Z) of optical-frame points (..., 3); NaN where Z <= MIN_DEPTH_M (behind)."""
    Z = Pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = np.where(Z > MIN_DEPTH_M, 1.0 / Z, np.nan)
    return iz, Pc[..., 0] * iz, Pc[..., 1] * iz


@dataclass(eq=False)  # identity equality: hashable, usable as a dict key (array fields have no ==)
class PtzCamera:
    """A pan-tilt-zoom camera: mounting pose, intrinsics as a function of zoom, limits and slew speeds.

    Intrinsics at zoom ``z`` (``zoom_model``, ptz_core.camera.zoom): ``hfov``: ``hfov = max_hfov / z``,
    ``fx = (width_px / 2) / tan(hfov / 2)``; ``focal``: ``fx = z * fx(1)``; ``table``: fx interpolated
    in ``zoom_table`` (rows [zoom, fx_px] from zoom 1; max_hfov_deg is then its zoom-1 view).
    ``fy = fx * pixel_aspect`` (fy / fx; 1 for square pixels), principal point (cx, cy) fixed
    (default the image centre). The distortion coefficients and principal point are those of every
    zoom (real zoom lenses change them a little, which this model ignores).
    """

    camera_id: str
    position_m: FloatArray
    R_map_mount: FloatArray = field(default_factory=lambda: np.eye(3))
    width_px: int = 1280
    height_px: int = 720
    max_hfov_deg: float = 90.0
    pan_limits_rad: FloatArray = field(default_factory=lambda: np.array([-np.pi, np.pi]))
    tilt_limits_rad: FloatArray = field(default_factory=lambda: np.radians([-90.0, 30.0]))
    zoom_limits: FloatArray = field(default_factory=lambda: np.array([1.0, 20.0]))
    max_pan_speed_rad_s: float = float(np.radians(90.0))
    max_tilt_speed_rad_s: float = float(np.radians(60.0))
    zoom_speed_per_s: float = 5.0
    distortion: FloatArray = field(default_factory=lambda: np.zeros(5))
    principal_point_px: FloatArray | None = None
    pixel_aspect: float = 1.0
    zoom_model: str = "hfov"  # ZOOM_MODELS
    zoom_table: FloatArray | None = None  # (n, 2) [zoom, fx_px] rows of zoom_model "table"
    endless_pan: bool = False  # 360 deg head: pan wraps, no pan limits

    def __post_init__(self) -> None:
        self.camera_id = str(self.camera_id)
        if not self.camera_id:
            raise ValueError("camera_id must be a non-empty string")
        self.position_m = _as_vec(self.position_m, 3, "position_m")
        R = np.asarray(self.R_map_mount, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ValueError("R_map_mount must be a proper 3x3 rotation matrix")
        self.R_map_mount = R
        self.width_px = int(self.width_px)
        self.height_px = int(self.height_px)
        if self.width_px <= 0 or self.height_px <= 0:
            raise ValueError(f"image size must be positive, got {self.width_px}x{self.height_px}")
        self.max_hfov_deg = float(self.max_hfov_deg)
        if not 0.0 < self.max_hfov_deg < 180.0:
            raise ValueError(f"max_hfov_deg must be in (0, 180), got {self.max_hfov_deg}")
        self.pan_limits_rad = _as_vec(self.pan_limits_rad, 2, "pan_limits_rad")
        self.tilt_limits_rad = _as_vec(self.tilt_limits_rad, 2, "tilt_limits_rad")
        self.zoom_limits = _as_vec(self.zoom_limits, 2, "zoom_limits")
        for name in ("pan_limits_rad", "tilt_limits_rad", "zoom_limits"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name} must be [min, max] with min <= max, got [{lo}, {hi}]")
        if self.zoom_limits[0] < 1.0:
            raise ValueError(f"zoom is an x-factor >= 1, got zoom_limits {self.zoom_limits.tolist()}")
        if not -np.pi / 2 - 1e-9 <= self.tilt_limits_rad[0] and self.tilt_limits_rad[1] <= np.pi / 2 + 1e-9:
            raise ValueError("tilt_limits_rad must lie within [-pi/2, pi/2]")
        for name in ("max_pan_speed_rad_s", "max_tilt_speed_rad_s", "zoom_speed_per_s", "pixel_aspect"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be positive, got {v}")
            setattr(self, name, v)
        d = np.asarray(self.distortion, dtype=float).reshape(-1)
        if d.size < 5:
            d = np.concatenate([d, np.zeros(5 - d.size)])
        if d.size != 5 or not np.all(np.isfinite(d)):
            raise ValueError(f"distortion must be plumb_bob [k1, k2, p1, p2, k3], got {d.tolist()}")
        self.distortion = d
        if self.principal_point_px is None:
            self.principal_point_px = np.array([self.width_px / 2.0, self.height_px / 2.0])
        self.principal_point_px = _as_vec(self.principal_point_px, 2, "principal_point_px")
        self._zoom, self.zoom_table, self.max_hfov_deg = focal_zoom(
            self.zoom_model, self.zoom_table, self.width_px, self.max_hfov_deg, self.zoom_limits
        )
        self.endless_pan = bool(self.endless_pan)
        if self.endless_pan and not np.allclose(self.pan_limits_rad, [-np.pi, np.pi]):
            raise ValueError("an endless_pan head has no pan limits (pan_limits_rad must stay [-pi, pi])")

    # ------------------------------------------------------------------ intrinsics
    @property
    def max_hfov_rad(self) -> float:
        """Horizontal field of view at zoom 1, rad."""
        return math.radians(self.max_hfov_deg)  # = float(np.radians(.)): both multiply by pi / 180

    @property
    def cx(self) -> float:
        """Principal point u, px."""
        assert self.principal_point_px is not None  # __post_init__ sets it
        return float(self.principal_point_px[0])

    @property
    def cy(self) -> float:
        """Principal point v, px."""
        assert self.principal_point_px is not None  # __post_init__ sets it
        return float(self.principal_point_px[1])

    @property
    def optical_frame(self) -> str:
        """TF frame id of the optical frame (docs/CONTRACTS.md)."""
        return f"{self.camera_id}_optical"

    @property
    def has_distortion(self) -> bool:
        """True when any plumb_bob coefficient is non-zero."""
        return bool(np.count_nonzero(self.distortion))  # = distortion.any(), cheaper on every projection

    def hfov_rad(self, zoom: ArrayLike) -> FloatArray:
        """Horizontal field of view, rad, shape S (``max_hfov / zoom`` in the ``hfov`` zoom model)."""
        if self._zoom is None:
            return self.max_hfov_rad / np.asarray(zoom, dtype=float)
        return 2.0 * np.arctan((self.width_px / 2.0) / self._zoom.focal_px(zoom))

    def focal_px(self, zoom: ArrayLike) -> FloatArray:
        """Horizontal focal length fx, px, shape S (``(width / 2) / tan(hfov / 2)`` in the ``hfov`` model)."""
        if self._zoom is None:
            return (self.width_px / 2.0) / np.tan(self.hfov_rad(zoom) / 2.0)
        return self._zoom.focal_px(zoom)

    def focal_px_scalar(self, zoom: float) -> float:
        """focal_px of one zoom with math.tan (the per-frame hot paths; the pixel values of every scalar
        projection and Jacobian are computed with it)."""
        if self._zoom is None:
            return (self.width_px / 2.0) / math.tan(self.max_hfov_rad / float(zoom) / 2.0)
        return self._zoom.focal_px_scalar(float(zoom))

    def vfov_rad(self, zoom: ArrayLike) -> FloatArray:
        """Vertical field of view, rad, shape S (pinhole, from fy and the image height)."""
        return 2.0 * np.arctan((self.height_px / 2.0) / (self.focal_px(zoom) * self.pixel_aspect))

    def K(self, zoom: ArrayLike) -> FloatArray:
        """Intrinsic matrix (Eq. 13, zero skew), shape S + (3, 3)."""
        fx = self.focal_px(zoom)
        K = np.zeros((*np.shape(fx), 3, 3))
        K[..., 0, 0] = fx
        K[..., 1, 1] = fx * self.pixel_aspect
        K[..., 0, 2] = self.cx
        K[..., 1, 2] = self.cy
        K[..., 2, 2] = 1.0
        return K

    def zoom_for_hfov(self, hfov_rad: ArrayLike, clip: bool = True) -> FloatArray:
        """Zoom x-factor giving horizontal FoV ``hfov_rad`` (shape S); clipped to zoom_limits by default."""
        if self._zoom is None:
            zoom = self.max_hfov_rad / np.asarray(hfov_rad, dtype=float)
        else:
            fx = (self.width_px / 2.0) / np.tan(np.asarray(hfov_rad, dtype=float) / 2.0)
            zoom = self._zoom.zoom_for_focal(fx)
        return np.clip(zoom, *self.zoom_limits) if clip else zoom

    # ------------------------------------------------------------------ extrinsics
    def R_mount_head(self, pan: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """Rotation head -> mount, ``Rz(pan) @ Ry(-tilt)``, shape S + (3, 3)."""
        pan, tilt = np.broadcast_arrays(np.asarray(pan, dtype=float), np.asarray(tilt, dtype=float))
        return rot_z(pan) @ rot_y(-tilt)

    def R_cam_map(self, pan: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """Rotation map -> optical (the paper's Rot, Eq. 12), shape S + (3, 3).

        Equals ``(R_map_mount @ R_mount_head(pan, tilt) @ R_HEAD_OPTICAL).T``, written out because it is
        on every hot path: the rows are the optical x (right), y (down) and z (forward) axes in the mount.
        """
        pan, tilt = np.broadcast_arrays(np.asarray(pan, dtype=float), np.asarray(tilt, dtype=float))
        cp, sp, ct, st = np.cos(pan), np.sin(pan), np.cos(tilt), np.sin(tilt)
        R = np.empty((*pan.shape, 3, 3))
        R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = sp, -cp, 0.0
        R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = cp * st, sp * st, -ct
        R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = cp * ct, sp * ct, st
        return R @ self.R_map_mount.T

    def t_cam_map(self, pan: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """Translation of map -> optical (the paper's Tr, Eq. 12), shape S + (3,)."""
        return -self.R_cam_map(pan, tilt) @ self.position_m

    def optical_axis_map(self, pan: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """Unit viewing direction in the map frame, shape S + (3,)."""
        return self.R_cam_map(pan, tilt)[..., 2, :]

    def frustum_corners_m(self, pan: float, tilt: float, zoom: float, depth_m: float) -> FloatArray:
        """The four corners (4, 3) of the image rectangle at optical depth ``depth_m``, in the map frame,
        in the order top-left, top-right, bottom-right, bottom-left (pinhole, no distortion)."""
        th = math.tan(float(self.hfov_rad(zoom)) / 2.0)
        tv = math.tan(float(self.vfov_rad(zoom)) / 2.0)
        rays = np.array([[-th, -tv, 1.0], [th, -tv, 1.0], [th, tv, 1.0], [-th, tv, 1.0]]) * depth_m
        return self.position_m + rays @ self.R_cam_map(pan, tilt)

    def to_camera(self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike) -> FloatArray:
        """Points (N, 3) map -> optical frame, shape S + (N, 3)."""
        P = np.asarray(points_m, dtype=float).reshape(-1, 3)
        R = self.R_cam_map(pan, tilt)
        return np.einsum("...ij,nj->...ni", R, P - self.position_m)

    # ------------------------------------------------------------------ projection
    def project(
        self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Project map points (N, 3) to pixels (Eq. 9-11 plus plumb_bob distortion).

        Returns ``uv_px`` S + (N, 2) and ``depth_m`` S + (N,) (optical z). Points at or behind the optical
        centre (depth <= MIN_DEPTH_M) get NaN uv: they never project.
        """
        uv, depth, _ = self._project(points_m, pan, tilt, zoom, need_r2=False)
        return uv, depth

    def project_in_frustum(
        self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike, margin_px: float = 0.0
    ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """``project`` and ``in_frustum`` in one pass (hot paths): (uv_px, depth_m, inside)."""
        uv, depth, r2 = self._project(points_m, pan, tilt, zoom, need_r2=True)
        return uv, depth, self._inside(uv, depth, r2, margin_px)

    def _project(
        self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike, need_r2: bool
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """(uv_px, depth_m, r2 of the undistorted points or None): r2 only with need_r2 and distortion."""
        if _scalar(pan) and _scalar(tilt) and _scalar(zoom):
            return self._project_scalar(points_m, pan, tilt, zoom, need_r2)
        pan, tilt, zoom = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (pan, tilt, zoom)))
        Pc = self.to_camera(points_m, pan, tilt)
        X, Y, Z = Pc[..., 0], Pc[..., 1], Pc[..., 2]
        front = Z > MIN_DEPTH_M
        with np.errstate(divide="ignore", invalid="ignore"):
            Zs = np.where(front, Z, np.nan)
            x, y = X / Zs, Y / Zs
        r2 = x * x + y * y if (need_r2 and self.has_distortion) else None
        if self.has_distortion:
            x, y = distort(self.distortion, x, y)
        fx = self.focal_px(zoom)[..., None]
        uv = np.stack([fx * x + self.cx, fx * self.pixel_aspect * y + self.cy], axis=-1)
        return uv, Z, r2

    def _camera_points_scalar(
        self, points_m: ArrayLike, pan: float, tilt: float
    ) -> tuple[FloatArray, FloatArray]:
        """(R_cam_map (3,3), optical-frame points (N,3)) for one setting: the tracker's per-frame hot path
        (no broadcasting machinery; same values as the general path up to round-off)."""
        R = self.R_cam_map(pan, tilt)
        P = np.asarray(points_m, dtype=float).reshape(-1, 3)
        return R, (P - self.position_m) @ R.T

    def _project_scalar(
        self, points_m: ArrayLike, pan: float, tilt: float, zoom: float, need_r2: bool
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """_project for one setting (the tracker's per-frame hot path)."""
        _, Pc = self._camera_points_scalar(points_m, pan, tilt)
        _, x, y = normalised_coordinates(Pc)
        distorted = self.has_distortion
        r2 = x * x + y * y if (need_r2 and distorted) else None
        if distorted:
            x, y = distort(self.distortion, x, y)
        fx = self.focal_px_scalar(zoom)
        uv = np.empty((Pc.shape[0], 2))
        uv[:, 0] = fx * x + self.cx
        uv[:, 1] = fx * self.pixel_aspect * y + self.cy
        return uv, Pc[:, 2], r2

    def project_with_jacobian(
        self, points_m: ArrayLike, pan: float, tilt: float, zoom: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``project`` and ``jacobian`` of one scalar setting in one pass (the tracker's per-frame hot path):
        (uv_px (N, 2), depth_m (N,), J (N, 2, 3)), the same values as the two calls."""
        R, Pc = self._camera_points_scalar(points_m, pan, tilt)
        iz, x, y = normalised_coordinates(Pc)
        xd, yd = distort(self.distortion, x, y) if self.has_distortion else (x, y)
        fx = self.focal_px_scalar(zoom)
        uv = np.empty((Pc.shape[0], 2))
        uv[:, 0] = fx * xd + self.cx
        uv[:, 1] = fx * self.pixel_aspect * yd + self.cy
        return uv, Pc[:, 2], self._jacobian_from(R, iz, x, y, zoom)

    def _jacobian_scalar(self, points_m: ArrayLike, pan: float, tilt: float, zoom: float) -> FloatArray:
        """jacobian for one setting, (N, 2, 3)."""
        R, Pc = self._camera_points_scalar(points_m, pan, tilt)
        iz, x, y = normalised_coordinates(Pc)
        return self._jacobian_from(R, iz, x, y, zoom)

    def _jacobian_from(
        self, R: FloatArray, iz: FloatArray, x: FloatArray, y: FloatArray, zoom: float
    ) -> FloatArray:
        """Rows fx * dd/dn @ (iz * (R_i - n_i R_z)) written out, (N, 2, 3); n = (x, y) undistorted."""
        # d(x, y)/d(map point) = [[1/Z, 0, -X/Z^2], [0, 1/Z, -Y/Z^2]] @ R
        dn0 = iz[:, None] * (R[0] - x[:, None] * R[2])  # (N,3)
        dn1 = iz[:, None] * (R[1] - y[:, None] * R[2])
        fx = self.focal_px_scalar(zoom)
        fy = fx * self.pixel_aspect
        J = np.empty((iz.shape[0], 2, 3))
        if self.has_distortion:
            dxd_dx, dxd_dy, dyd_dy = distortion_derivatives(self.distortion, x, y)
            J[:, 0] = fx * (dxd_dx[:, None] * dn0 + dxd_dy[:, None] * dn1)
            J[:, 1] = fy * (dxd_dy[:, None] * dn0 + dyd_dy[:, None] * dn1)  # dyd_dx == dxd_dy
        else:
            J[:, 0] = fx * dn0
            J[:, 1] = fy * dn1
        return J

    def _inside(self, uv: FloatArray, depth: FloatArray, r2: FloatArray | None, margin_px: float) -> NDArray:
        """In front, inside the image shrunk by margin_px and (with r2) on the monotonic distortion branch."""
        u, v = uv[..., 0], uv[..., 1]
        with np.errstate(invalid="ignore"):
            inside = (
                (depth > MIN_DEPTH_M)
                & (u >= margin_px)
                & (u <= self.width_px - margin_px)
                & (v >= margin_px)
                & (v <= self.height_px - margin_px)
            )
            if r2 is not None:
                inside &= on_monotonic_branch(self.distortion, r2)
        return inside

    def jacobian(self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike) -> FloatArray:
        """Analytic measurement Jacobian ``d(u, v) / d(x, y, z)`` (Eq. 14) incl. distortion, S + (N, 2, 3).

        Chain rule: pixel <- distorted normalised <- normalised <- optical point <- map point.
        Points that do not project get NaN.
        """
        if _scalar(pan) and _scalar(tilt) and _scalar(zoom):
            return self._jacobian_scalar(points_m, pan, tilt, zoom)
        pan, tilt, zoom = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (pan, tilt, zoom)))
        R = self.R_cam_map(pan, tilt)  # S+(3,3)
        P = np.asarray(points_m, dtype=float).reshape(-1, 3)
        Pc = np.einsum("...ij,nj->...ni", R, P - self.position_m)
        iz, x, y = normalised_coordinates(Pc)
        # d(x, y)/d(Pc): [[1/Z, 0, -X/Z^2], [0, 1/Z, -Y/Z^2]]
        zero = np.zeros_like(iz)
        dn_dPc = np.stack(
            [np.stack([iz, zero, -x * iz], -1), np.stack([zero, iz, -y * iz], -1)], -2
        )  # S+(N,2,3)
        if self.has_distortion:
            dxd_dx, dxd_dy, dyd_dy = distortion_derivatives(self.distortion, x, y)  # dyd_dx == dxd_dy
            dd_dn = np.stack([np.stack([dxd_dx, dxd_dy], -1), np.stack([dxd_dy, dyd_dy], -1)], -2)
            dn_dPc = dd_dn @ dn_dPc
        fx = self.focal_px(zoom)[..., None]
        scale = np.stack([fx, fx * self.pixel_aspect], -1)[..., None]  # S+(N or 1,2,1)
        return (scale * dn_dPc) @ R[..., None, :, :]

    def in_frustum(
        self, points_m: ArrayLike, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike, margin_px: float = 0.0
    ) -> NDArray[np.bool_]:
        """True where a point projects inside the image shrunk by ``margin_px``, shape S + (N,).

        With distortion, points whose normalised radius lies beyond the first turning point of the
        radial polynomial are rejected: far off-axis points can fold back into the image there.
        """
        return self.project_in_frustum(points_m, pan, tilt, zoom, margin_px)[2]

    # ------------------------------------------------------------------ settings
    def clip_setting(
        self, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Clip a setting (shape S each) to the camera's pan, tilt and zoom limits (an endless pan wraps)."""
        return (
            wrap_pi(pan) if self.endless_pan else np.clip(np.asarray(pan, dtype=float), *self.pan_limits_rad),
            np.clip(np.asarray(tilt, dtype=float), *self.tilt_limits_rad),
            np.clip(np.asarray(zoom, dtype=float), *self.zoom_limits),
        )

    def clip_goal(self, setting: ArrayLike) -> tuple[FloatArray, bool]:
        """A (3,) setting within the limits, and whether that clipped it (an endless pan's wrap is none)."""
        goal = np.asarray(setting, dtype=float).reshape(3)
        out = np.array([float(v) for v in self.clip_setting(*goal)])
        return out, bool(np.any(np.abs(out - goal)[int(self.endless_pan) :] > 1e-12))

    def within_limits(self, pan: ArrayLike, tilt: ArrayLike, zoom: ArrayLike, tol: float = 1e-9) -> NDArray:
        """True where the setting lies inside all limits (shape S)."""
        p, t, z = (np.asarray(a, dtype=float) for a in (pan, tilt, zoom))
        lo, hi = self.pan_limits_rad
        pan_ok = np.isfinite(p) if self.endless_pan else (p >= lo - tol) & (p <= hi + tol)
        return (
            pan_ok
            & (t >= self.tilt_limits_rad[0] - tol)
            & (t <= self.tilt_limits_rad[1] + tol)
            & (z >= self.zoom_limits[0] - tol)
            & (z <= self.zoom_limits[1] + tol)
        )

    def look_at(self, point_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Pan and tilt (rad, unclipped) that put a map point (..., 3) on the optical axis, shape (...)."""
        d = (np.asarray(point_m, dtype=float) - self.position_m) @ self.R_map_mount  # mount frame
        pan = np.arctan2(d[..., 1], d[..., 0])
        tilt = np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))
        return pan, tilt

    @property
    def axis_speeds(self) -> FloatArray:
        """Max slew speed per axis [pan rad/s, tilt rad/s, zoom x/s], shape (3,)."""
        return np.array([self.max_pan_speed_rad_s, self.max_tilt_speed_rad_s, self.zoom_speed_per_s])

    def transition_time_s(self, from_ptz: ArrayLike, to_ptz: ArrayLike) -> FloatArray:
        """Time of a move, s, shape S: max over axes of |distance| / max speed (axes move at once).

        ``from_ptz`` and ``to_ptz`` are S + (3,) [pan_rad, tilt_rad, zoom]. Pan wraps only on an
        ``endless_pan`` head (the shorter way round); others have end stops (the limits say where).
        """
        delta = np.abs(np.asarray(to_ptz, dtype=float) - np.asarray(from_ptz, dtype=float))
        if self.endless_pan:
            delta[..., 0] = np.abs(wrap_pi(delta[..., 0]))
        return np.max(delta / self.axis_speeds, axis=-1)

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, Any]:
        """Plain-data description (degrees for angles) for YAML files and logs."""
        return {
            "id": self.camera_id,
            "position_m": self.position_m.tolist(),
            "R_map_mount": self.R_map_mount.tolist(),
            "image_size_px": [self.width_px, self.height_px],
            "max_hfov_deg": self.max_hfov_deg,
            "pan_limits_deg": np.degrees(self.pan_limits_rad).tolist(),
            "tilt_limits_deg": np.degrees(self.tilt_limits_rad).tolist(),
            "zoom_limits": self.zoom_limits.tolist(),
            "max_pan_speed_deg_s": float(np.degrees(self.max_pan_speed_rad_s)),
            "max_tilt_speed_deg_s": float(np.degrees(self.max_tilt_speed_rad_s)),
            "zoom_speed_per_s": self.zoom_speed_per_s,
            "distortion": self.distortion.tolist(),
            "principal_point_px": [self.cx, self.cy],
            "pixel_aspect": self.pixel_aspect,
            "zoom_model": self.zoom_model,
            "zoom_table": None if self.zoom_table is None else self.zoom_table.tolist(),
            "endless_pan": self.endless_pan,
        }

    def opencv_extrinsics(self, pan: float, tilt: float) -> tuple[FloatArray, FloatArray]:
        """(rvec (3,), tvec (3,)) for cv2.projectPoints at one pan/tilt."""
        import cv2  # local: only tests, benchmarks and calibration import need OpenCV

        rvec, _ = cv2.Rodrigues(self.R_cam_map(pan, tilt))
        return np.asarray(rvec, dtype=float).reshape(3), self.t_cam_map(pan, tilt)
