"""The Foxglove layout of the view (``layouts/ptz.json``, Foxglove's layout file format: panels by id
in ``configById``, their arrangement in ``layout``), made from the view's channel names so the two
cannot drift apart: ``python -m ptz_view.layout`` writes it, a test checks the shipped file is current.

Left: the 3D panel in ``map`` (site, view pyramids, tracks, agencies, GPS, ground truth, TF). Right,
top: one tab per camera with its Image panel (preview image, its calibration, the detections as
annotations). Right, below: plots (metric, cycle time and plans evaluated, tracker rejections, frame
rates) and the planner's per-camera steps over the horizon as a table.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ptz_view.network import network_view
from ptz_view.view import SCENE_TOPICS, STATS_TOPICS, TF_TOPIC, camera_topic

# rejection reasons of the tracker worth a line by default (docs/tracker.md; others: add a series)
TRACKER_REASONS = ("too_old", "future_stamp", "nan_pixel", "bad_covariance", "unknown_camera", "gps_no_fix")


def _series(path: str, label: str) -> dict[str, Any]:
    return {"value": path, "enabled": True, "timestampMethod": "receiveTime", "label": label}


def _plot(title: str, series: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "title": title,
        "paths": series,
        "showLegend": True,
        "legendDisplay": "floating",
        "xAxisVal": "timestamp",
        "isSynced": True,
    }


def _split(first: Any, second: Any, direction: str, percent: float) -> dict[str, Any]:
    return {"first": first, "second": second, "direction": direction, "splitPercentage": percent}


def _chain(ids: Sequence[str], direction: str) -> Any:
    """Panels side by side in equal shares (a right-leaning tree of splits)."""
    if len(ids) == 1:
        return ids[0]
    return _split(ids[0], _chain(ids[1:], direction), direction, 100.0 / len(ids))


def layout(camera_ids: Sequence[str]) -> dict[str, Any]:
    """The layout for a network with these cameras."""
    scene_topics = {t: {"visible": True} for t in SCENE_TOPICS.values()}
    config: dict[str, Any] = {
        "3D!ptz_scene": {
            "followTf": "map",
            "followMode": "follow-none",
            "scene": {"transforms": {"showLabel": False}},
            "layers": {
                "grid": {
                    "layerId": "foxglove.Grid",
                    "visible": True,
                    "frameId": "map",
                    "size": 200,
                    "divisions": 40,
                }
            },
            "topics": scene_topics,
            "transforms": {},
            "imageMode": {},
            "cameraState": {
                "distance": 120,
                "perspective": True,
                "phi": 50,
                "thetaOffset": 30,
                "target": [0, 0, 0],
                "targetOffset": [0, 0, 0],
                "targetOrientation": [0, 0, 0, 1],
                "fovy": 45,
                "near": 0.5,
                "far": 5000,
            },
        },
        "Plot!ptz_metric": _plot("metric (m)", [_series(f"{STATS_TOPICS['planner']}.metric_m", "metric")]),
        "Plot!ptz_cycle": _plot(
            "planning cycle",
            [
                _series(f"{STATS_TOPICS['planner']}.compute_time_s", "cycle time (s)"),
                _series(f"{STATS_TOPICS['planner']}.plans_evaluated", "plans evaluated"),
            ],
        ),
        "Plot!ptz_rejections": _plot(
            "tracker rejections",
            [_series(f"{STATS_TOPICS['tracker']}.rejected.{r}", r) for r in TRACKER_REASONS]
            + [_series(f"{STATS_TOPICS['tracker']}.rejected_total", "total")],
        ),
        "Plot!ptz_frame_rates": _plot(
            "frame rates (Hz)", [_series(f"{STATS_TOPICS['frame_rates']}.fps.{c}", c) for c in camera_ids]
        ),
        "Table!ptz_timeline": {"topicPath": f"{STATS_TOPICS['timeline']}.rows"},
    }
    tabs = []
    for c in camera_ids:
        pid = f"Image!ptz_{c}"
        config[pid] = {
            "imageMode": {
                "imageTopic": camera_topic(c, "image"),
                "calibrationTopic": camera_topic(c, "preview/calibration"),
                "annotations": {camera_topic(c, "annotations"): {"visible": True}},
            },
            "topics": {TF_TOPIC: {"visible": True}},
            "layers": {},
            "cameraState": {},
        }
        tabs.append({"title": c, "layout": pid})
    config["Tab!ptz_cameras"] = {"activeTabIdx": 0, "tabs": tabs}
    plots = _chain(
        ["Plot!ptz_metric", "Plot!ptz_cycle", "Plot!ptz_rejections", "Plot!ptz_frame_rates"], "row"
    )
    right = _split("Tab!ptz_cameras", _split(plots, "Table!ptz_timeline", "column", 60), "column", 45)
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": _split("3D!ptz_scene", right, "row", 55),
    }


def layout_text(camera_ids: Sequence[str]) -> str:
    return json.dumps(layout(camera_ids), indent=2, sort_keys=True) + "\n"


SHIPPED = Path(__file__).resolve().parents[1] / "layouts" / "ptz.json"  # in the source tree (symlink install)
DEFAULT_SCENARIO = "exercise"  # the shipped layout's cameras


def main(argv: list[str] | None = None) -> int:
    """Write the layout of a scenario's cameras (default: the shipped file, for `exercise`)."""
    ap = argparse.ArgumentParser(prog="python -m ptz_view.layout", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=DEFAULT_SCENARIO)
    ap.add_argument("-o", "--out", default=str(SHIPPED))
    args = ap.parse_args(argv)
    _, cameras, _ = network_view(args.scenario)
    Path(args.out).write_text(layout_text(cameras))
    print(f"wrote {args.out} ({len(cameras)} cameras)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
