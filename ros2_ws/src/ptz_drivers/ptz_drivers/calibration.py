"""ROS-free PTZ calibration of a real camera: its native units (ONVIF: pan/tilt in a normalised [-1, 1]
space, zoom in [0, 1], camera-specific) -> pan/tilt radians and zoom x-factor, and back.

Each axis is a table of measured rows [native, value], interpolated piecewise linearly
(ptz_core.camera.zoom.interp_linear, the one interpolation of the camera model) and clipped to the
table's ends (a head cannot go beyond its range).  Values must be strictly monotonic in native units so
the inverse exists.  ``max_speed`` is each axis's speed at native speed 1 (rad/s, rad/s, zoom x/s): a
commanded speed maps to the fraction of it.  Files are YAML (``load_calibration`` / ``dump``);
ptz_drivers.calibration_tool builds one from a few measured settings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray, PtzCamera, wrap_pi
from ptz_core.camera.zoom import interp_linear

AXES = ("pan", "tilt", "zoom")


class CalibrationError(ValueError):
    """A calibration file or table that cannot be used (says which axis and why)."""


@dataclass(frozen=True)
class AxisTable:
    """Rows [native, value] of one axis, native strictly increasing, value strictly monotonic."""

    native: FloatArray
    value: FloatArray

    @classmethod
    def from_rows(cls, name: str, rows: ArrayLike) -> AxisTable:
        t = np.asarray(rows, dtype=float)
        if t.ndim != 2 or t.shape[1] != 2 or t.shape[0] < 2 or not np.all(np.isfinite(t)):
            raise CalibrationError(f"{name}: expected at least two finite rows [native, value], got {rows!r}")
        t = t[np.argsort(t[:, 0])]
        d_native, d_value = np.diff(t[:, 0]), np.diff(t[:, 1])
        if np.any(d_native <= 0):
            raise CalibrationError(f"{name}: native settings repeat: {t[:, 0].tolist()}")
        if not (np.all(d_value > 0) or np.all(d_value < 0)):
            raise CalibrationError(f"{name}: values must be strictly monotonic in native units: {t.tolist()}")
        return cls(t[:, 0].copy(), t[:, 1].copy())

    def to_value(self, native: ArrayLike) -> FloatArray:
        x = np.clip(np.asarray(native, dtype=float), self.native[0], self.native[-1])
        return interp_linear(x, self.native, self.value)

    def to_native(self, value: ArrayLike) -> FloatArray:
        order = np.argsort(self.value)
        v, n = self.value[order], self.native[order]
        x = np.clip(np.asarray(value, dtype=float), v[0], v[-1])
        return interp_linear(x, v, n)

    def rows(self) -> list[list[float]]:
        return [[float(a), float(b)] for a, b in zip(self.native, self.value, strict=True)]


@dataclass(frozen=True)
class PtzCalibration:
    """Native <-> (pan_rad, tilt_rad, zoom) of one camera, and its speeds at native speed 1."""

    pan: AxisTable
    tilt: AxisTable
    zoom: AxisTable
    max_speed: FloatArray  # (3,) rad/s, rad/s, zoom x/s at native speed 1

    @classmethod
    def linear(cls, cam: PtzCamera, pan_native: tuple[float, float] = (-1.0, 1.0),
               tilt_native: tuple[float, float] = (-1.0, 1.0),
               zoom_native: tuple[float, float] = (0.0, 1.0)) -> PtzCalibration:
        """The device's native ranges mapped linearly onto the camera model's limits (no file)."""
        return cls(AxisTable.from_rows("pan", [[pan_native[0], cam.pan_limits_rad[0]],
                                               [pan_native[1], cam.pan_limits_rad[1]]]),
                   AxisTable.from_rows("tilt", [[tilt_native[0], cam.tilt_limits_rad[0]],
                                                [tilt_native[1], cam.tilt_limits_rad[1]]]),
                   AxisTable.from_rows("zoom", [[zoom_native[0], cam.zoom_limits[0]],
                                                [zoom_native[1], cam.zoom_limits[1]]]),
                   cam.axis_speeds.astype(float).copy())

    @classmethod
    def from_dict(cls, raw: object, where: str = "calibration") -> PtzCalibration:
        if not isinstance(raw, dict):
            raise CalibrationError(f"{where}: expected a mapping with {', '.join(AXES)} and max_speed")
        missing = [k for k in (*AXES, "max_speed") if k not in raw]
        if missing:
            raise CalibrationError(f"{where}: missing {', '.join(missing)}")
        speed = np.asarray(raw["max_speed"], dtype=float).reshape(-1)
        if speed.shape != (3,) or not np.all(np.isfinite(speed) & (speed > 0)):
            raise CalibrationError(f"{where}: max_speed must be three speeds > 0, got {raw['max_speed']!r}")
        pan, tilt, zoom = (AxisTable.from_rows(f"{where}: {a}", raw[a]) for a in AXES)
        return cls(pan, tilt, zoom, speed)

    def to_dict(self) -> dict[str, object]:
        return {"pan": self.pan.rows(), "tilt": self.tilt.rows(), "zoom": self.zoom.rows(),
                "max_speed": [float(v) for v in self.max_speed]}

    def to_ptz(self, native: ArrayLike) -> FloatArray:
        """(3,) native pan, tilt, zoom -> (3,) pan_rad (wrapped to [-pi, pi]), tilt_rad, zoom."""
        n = np.asarray(native, dtype=float).reshape(3)
        pan = float(self.pan.to_value(n[0]))
        if not -math.pi <= pan <= math.pi:
            pan = float(wrap_pi(pan))
        return np.array([pan, float(self.tilt.to_value(n[1])), float(self.zoom.to_value(n[2]))])

    def to_native(self, ptz: ArrayLike) -> FloatArray:
        """(3,) pan_rad, tilt_rad, zoom -> (3,) native (clipped to the tables); a pan table that passes
        +-pi (an unwrapped sweep) takes the turn of the pan that lies in it."""
        p = np.asarray(ptz, dtype=float).reshape(3)
        lo, hi = float(self.pan.value.min()), float(self.pan.value.max())
        pan = float(p[0])
        for turn in (0.0, 2 * math.pi, -2 * math.pi):
            if lo <= pan + turn <= hi:
                pan += turn
                break
        return np.array([float(self.pan.to_native(pan)), float(self.tilt.to_native(p[1])),
                         float(self.zoom.to_native(p[2]))])

    def native_speed_per_s(self) -> FloatArray:
        """(3,) each axis's max speed in native units / s (over the table's whole range): what a device
        following this calibration slews at native speed 1 (the fake ONVIF camera's speeds)."""
        rows = (self.pan, self.tilt, self.zoom)
        slope = np.array([abs((r.native[-1] - r.native[0]) / (r.value[-1] - r.value[0])) for r in rows])
        return slope * self.max_speed

    def native_speeds(self, speeds: ArrayLike) -> FloatArray:
        """(3,) speeds (rad/s, rad/s, x/s; 0 = the max) -> native fractions in (0, 1]."""
        v = np.asarray(speeds, dtype=float).reshape(3)
        frac = np.where(v > 0, v / self.max_speed, 1.0)
        return np.clip(frac, 1e-3, 1.0)


def load_calibration(path: str | Path) -> PtzCalibration:
    """A calibration YAML file (module doc); CalibrationError says what is wrong."""
    p = Path(path)
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise CalibrationError(f"{p}: {exc}") from exc
    return PtzCalibration.from_dict(raw, str(p))


def dump(cal: PtzCalibration, comment: str = "") -> str:
    head = "".join(f"# {line}\n" for line in comment.splitlines())
    return head + yaml.safe_dump(cal.to_dict(), sort_keys=False, default_flow_style=None)
