"""Build a PTZ calibration file (ptz_drivers.calibration) from a few measured settings.

Measurements (YAML): for pan and tilt, rows [native, measured angle deg] (e.g. the bearing / elevation of
a landmark centred in the view at that native setting, by compass or from the site plan); for zoom, rows
[native, measured horizontal field of view deg] (e.g. from two marks of known angular separation), the
widest at the lowest native zoom; ``max_speed_deg_s`` [pan, tilt] and ``max_zoom_per_s`` at native
speed 1 (time a full sweep).  The zoom factor of a row is the focal-length ratio to the widest view,
tan(hfov_1 / 2) / tan(hfov / 2).  With ``width_px`` the tool also prints the scenario camera's
``zoom_table`` rows [zoom, fx_px] (per-zoom intrinsics, ptz_core.camera.zoom ``table`` model), so
camera_info and the tracker's model follow the real lens.

    ptz_calibrate measured.yaml -o cam1_calibration.yaml
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_drivers.calibration import AxisTable, CalibrationError, PtzCalibration, dump


def build(meas: dict[str, Any]) -> tuple[PtzCalibration, list[list[float]] | None]:
    """(the calibration, zoom_table rows or None) of measurements (module doc); CalibrationError."""
    for key in ("pan", "tilt", "zoom", "max_speed_deg_s", "max_zoom_per_s"):
        if key not in meas:
            raise CalibrationError(f"measurements: missing {key}")
    axes = {}
    for name in ("pan", "tilt"):
        rows = np.asarray(meas[name], dtype=float)
        if rows.ndim != 2 or rows.shape[1] != 2:
            raise CalibrationError(f"{name}: rows [native, angle_deg]")
        rows = rows[np.argsort(rows[:, 0])]
        rad = np.unwrap(np.radians(rows[:, 1]))  # a sweep through +-180 deg stays monotonic
        axes[name] = AxisTable.from_rows(name, np.column_stack([rows[:, 0], rad]))
    z = np.asarray(meas["zoom"], dtype=float)
    if z.ndim != 2 or z.shape[1] != 2 or np.any(z[:, 1] <= 0) or np.any(z[:, 1] >= 180):
        raise CalibrationError("zoom: rows [native, hfov_deg] with 0 < hfov < 180")
    z = z[np.argsort(z[:, 0])]
    tan_half = np.tan(np.radians(z[:, 1]) / 2.0)
    factor = tan_half[0] / tan_half
    axes["zoom"] = AxisTable.from_rows("zoom", np.column_stack([z[:, 0], factor]))
    pan_v, tilt_v = (math.radians(float(v)) for v in meas["max_speed_deg_s"])
    cal = PtzCalibration(axes["pan"], axes["tilt"], axes["zoom"],
                         np.array([pan_v, tilt_v, float(meas["max_zoom_per_s"])]))
    table = None
    if "width_px" in meas:
        fx = float(meas["width_px"]) / 2.0 / tan_half
        table = [[round(float(f), 6), round(float(x), 3)] for f, x in zip(factor, fx, strict=True)]
    return cal, table


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("measurements", type=Path)
    ap.add_argument("-o", "--output", type=Path, help="calibration file to write (default: stdout)")
    args = ap.parse_args(argv)
    try:
        meas = yaml.safe_load(args.measurements.read_text(encoding="utf-8"))
        cal, table = build(meas if isinstance(meas, dict) else {})
    except (OSError, yaml.YAMLError, CalibrationError, ValueError, TypeError) as exc:
        print(f"ptz_calibrate: {exc}", file=sys.stderr)
        return 2
    text = dump(cal, f"PTZ calibration built by ptz_calibrate from {args.measurements.name}")
    if args.output:
        args.output.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    if table is not None:
        print("# scenario camera: zoom_model: table, zoom_table (rows [zoom, fx_px]):", file=sys.stderr)
        print(f"zoom_table: {table}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
