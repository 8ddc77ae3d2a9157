"""ROS-free boxes a detector would report for simulated people seen by a camera at a PTZ setting: the
one measurement model (ptz_core.measurement.simulate_frame: visibility, detection probability, pixel
noise, false positives) turned into detector boxes (ptz_drivers.detection_adapter.Box: centre, the
person's apparent height and width, score, class "person").  For the tests and for trying `ptz live`
with fake ONVIF cameras."""

from __future__ import annotations

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.measurement import DetectionModel, simulate_frame
from ptz_core.occlusion import StaticOccluders
from ptz_drivers.detection_adapter import Box


def boxes_seen(cam: PtzCamera, model: DetectionModel, ptz: FloatArray, ids: list[str],
               positions_m: FloatArray, heights_m: FloatArray, occluders: StaticOccluders | None,
               rng: np.random.Generator) -> list[Box]:
    """The boxes of one frame (module doc); ``positions_m`` (M, 3) are the people's centres."""
    pan, tilt, zoom = (float(v) for v in ptz)
    fr = simulate_frame(cam, model, pan, tilt, zoom, ids, positions_m, heights_m, occluders, rng)
    out = []
    for k in range(len(fr)):
        u, v = (float(x) for x in fr.uv_px[k])
        h = float(fr.height_px[k])
        w = float(fr.width_px[k]) if fr.width_px[k] > 0 else 0.3 * h
        out.append(Box(u, v, max(w, 1.0), max(h, 1.0), float(fr.confidence[k]), "person"))
    return out
