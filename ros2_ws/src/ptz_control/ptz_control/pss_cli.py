"""pss_score: the PSS metric (Ilie, Welch & Macenko 2008) of a static camera configuration.

    pss_score --scenario hallway --time 7 --zoom 2
    pss_score --scenario my.yaml --setting cam1=10,-20,3 --setting cam2=aim:4 --focus 5
    pss_score --scenario hallway --sweep-zoom 1,2,3,4,6,8       # the Fig. 1 curve

Each camera's setting is ``pan_deg,tilt_deg,zoom`` or ``aim[:zoom]`` (look at the people's centroid);
cameras not given aim at the centroid with --zoom.  Prints the score (Eq. 10, higher is better),
observable points and sigma per configuration; --json for machine-readable output.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from ptz_control.other_papers.pss import PssConfig, PssMetric
from ptz_core.camera import PtzCamera
from ptz_core.scenario import load_scenario


def _parse_setting(text: str, cam: PtzCamera, centroid: np.ndarray, default_zoom: float) -> np.ndarray:
    if text.startswith("aim"):
        zoom = float(text.split(":", 1)[1]) if ":" in text else default_zoom
        p, t = cam.look_at(centroid)
        return np.array(cam.clip_setting(p, t, zoom), float)
    parts = [float(v) for v in text.split(",")]
    if len(parts) != 3:
        raise ValueError(f"setting '{text}': expected pan_deg,tilt_deg,zoom or aim[:zoom]")
    return np.array([np.radians(parts[0]), np.radians(parts[1]), parts[2]])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="pss_score", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="hallway", help="built-in name or YAML path (default hallway)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time", type=float, default=None, help="scenario time, s (default: mid-run)")
    ap.add_argument("--zoom", type=float, default=1.0, help="zoom of cameras aimed automatically")
    ap.add_argument(
        "--setting",
        action="append",
        default=[],
        metavar="CAM=SPEC",
        help="pan_deg,tilt_deg,zoom or aim[:zoom]; repeatable",
    )
    ap.add_argument("--focus", type=float, default=None, help="focus distance of every camera, m (Eq. 14)")
    ap.add_argument("--sweep-zoom", default=None, help="comma list: score every camera aimed at each zoom")
    ap.add_argument("--points", choices=("surface", "centres"), default="surface")
    ap.add_argument("--q", type=float, default=1.0, help="process noise spectral density, m^2/s^3")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        sc = load_scenario(args.scenario, seed=args.seed)
        t_s = sc.duration_s / 2 if args.time is None else args.time
        _, people, _ = sc.target_states(t_s)
        cams = [c.model for c in sc.cameras]
        if people.shape[0] == 0:
            raise ValueError(f"no people present at t = {t_s} s")
        centroid = people.mean(axis=0)
        given = {}
        for item in args.setting:
            cid, _, spec = item.partition("=")
            if cid not in sc.camera_ids:
                raise ValueError(f"unknown camera '{cid}' (scenario has {sc.camera_ids})")
            given[cid] = spec
        zooms = [args.zoom] if args.sweep_zoom is None else [float(z) for z in args.sweep_zoom.split(",")]
        configs = []
        for z in zooms:
            configs.append(
                np.array([_parse_setting(given.get(c.camera_id, "aim"), c, centroid, z) for c in cams])
            )
        metric = PssMetric(
            cams, PssConfig(points=args.points, q=args.q), sc.static_occluders
        )
        focus = None if args.focus is None else np.full((len(configs), len(cams)), args.focus)
        res = metric.evaluate(np.stack(configs), people, focus)
    except (ValueError, KeyError, OSError) as exc:
        print(f"pss_score: {exc}", file=sys.stderr)
        return 2
    rows: list[dict[str, Any]] = []
    for k, z in enumerate(zooms):
        sig = res.sigma_m[k][res.observable[k]]
        rows.append(
            {
                "zoom": z if args.sweep_zoom else None,
                "pss": float(res.score[k]),
                "observable_points": int(res.observable[k].sum()),
                "points": int(res.observable.shape[1]),
                "mean_sigma_m": float(sig.mean()) if sig.size else None,
                "settings": {
                    c.camera_id: [
                        float(np.degrees(configs[k][i, 0])),
                        float(np.degrees(configs[k][i, 1])),
                        float(configs[k][i, 2]),
                    ]
                    for i, c in enumerate(cams)
                },
            }
        )
    if args.json:
        print(
            json.dumps(
                {"scenario": sc.name, "t_s": t_s, "people": int(people.shape[0]), "results": rows}, indent=1
            )
        )
    else:
        print(f"scenario {sc.name}, t = {t_s:.2f} s, {people.shape[0]} people, {len(cams)} cameras")
        for r in rows:
            head = f"zoom {r['zoom']:>5.2f}  " if r["zoom"] is not None else ""
            ms = "-" if r["mean_sigma_m"] is None else f"{r['mean_sigma_m'] * 1000:.2f} mm"
            print(
                f"{head}PSS {r['pss']:9.3f}   observable {r['observable_points']}/{r['points']}"
                f"   mean sigma {ms}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
