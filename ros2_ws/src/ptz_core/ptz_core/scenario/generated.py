"""Generated scale-test scenarios: cameras on a ring or a grid, people on random walks, random boxes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ptz_core.camera import PtzCamera, rotation_from_rpy
from ptz_core.scenario import model
from ptz_core.scenario.model import Scenario, ScenarioError

_ARG_NAMES = {"cameras": "n_cameras", "targets": "n_targets", "occluders": "n_occluders"}


def generated_from_spec(spec: str, seed: int = 0) -> Scenario:
    """generate_scenario from a ``generated[:k=v,...]`` name (keys cameras, targets, occluders, layout,
    duration_s), as load_scenario accepts it."""
    kwargs: dict[str, Any] = {}
    if ":" in spec:
        for part in spec.split(":", 1)[1].split(","):
            if not part.strip():
                continue
            k, _, v = part.partition("=")
            k = _ARG_NAMES.get(k.strip(), k.strip())
            if k not in ("n_cameras", "n_targets", "n_occluders", "layout", "duration_s"):
                raise ScenarioError(f"{spec}: unknown generator argument '{k}'")
            kwargs[k] = v.strip() if k == "layout" else float(v) if k == "duration_s" else int(v)
    return generate_scenario(seed=seed, **kwargs)


def generate_scenario(
    n_cameras: int = 8,
    n_targets: int = 30,
    n_occluders: int = 4,
    layout: str = "ring",
    seed: int = 0,
    duration_s: float = 120.0,
    size_m: float = 60.0,
) -> Scenario:
    """A scale-test world: N cameras on a ring (poles around the site) or a grid (ceiling-like), M
    targets doing bounded random walks (new heading every 2-6 s, 0.5-1.8 m/s), K random boxes."""
    if layout not in ("ring", "grid"):
        raise ScenarioError(f"generate_scenario: layout must be 'ring' or 'grid', got {layout!r}")
    if n_cameras < 1 or n_targets < 0 or n_occluders < 0:
        raise ScenarioError("generate_scenario: need n_cameras >= 1, n_targets >= 0, n_occluders >= 0")
    rng = np.random.default_rng(seed)
    half = size_m / 2.0
    centre = np.array([0.0, 0.0, 1.0])
    cams = []
    if layout == "ring":
        for i in range(n_cameras):
            a = 2 * np.pi * i / n_cameras
            p = np.array([1.1 * half * np.cos(a), 1.1 * half * np.sin(a), 8.0])
            cams.append(
                PtzCamera(
                    f"cam{i + 1}",
                    p,
                    rotation_from_rpy(0, 0, a + np.pi),
                    pan_limits_rad=np.radians([-170, 170]),
                )
            )
    else:
        g = int(np.ceil(np.sqrt(n_cameras)))
        xs = np.linspace(-half, half, g + 2)[1:-1]
        for i in range(n_cameras):
            p = np.array([xs[i % g], xs[i // g], 10.0])
            cams.append(PtzCamera(f"cam{i + 1}", p, tilt_limits_rad=np.radians([-90, 0])))
    cameras = []
    for c in cams:
        pan, tilt = c.look_at(centre)
        initial = np.array([*c.clip_setting(pan, tilt, 1.0)], dtype=float)
        cameras.append(model.CameraSpec(c, initial_ptz=initial))
    occ: list[model.BoxOccluder | model.PolygonOccluder] = []
    for k in range(n_occluders):
        mid = rng.uniform(-0.6 * half, 0.6 * half, 2)
        s = rng.uniform(2.0, 10.0, 2)
        h = rng.uniform(2.0, 6.0)
        lo, hi = np.array([*(mid - s / 2), 0.0]), np.array([*(mid + s / 2), h])
        occ.append(model.BoxOccluder(f"box{k + 1}", lo, hi))
    targets = []
    for m in range(n_targets):
        t = 0.0
        p = rng.uniform(-0.8 * half, 0.8 * half, 2)
        wp = [[t, *p]]
        while t < duration_s:
            dt = rng.uniform(2.0, 6.0)
            speed = rng.uniform(0.5, 1.8)
            a = rng.uniform(0, 2 * np.pi)
            q = p + speed * dt * np.array([np.cos(a), np.sin(a)])
            q = np.clip(q, -0.9 * half, 0.9 * half)
            t += dt
            wp.append([t, *q])
            p = q
        height = float(rng.uniform(1.5, 1.95))
        targets.append(model.TargetSpec(f"t{m + 1}", height, np.array(wp), "walker", False))
    gps = [model.GpsUnitSpec(f"gps_{t.id}", t.id) for t in targets]
    zones = [model.EntryZone("edge_w", np.array([-half, 0.0, 0.0]), 5.0)]
    return Scenario(
        name=f"generated_{layout}_{n_cameras}c_{n_targets}t_{n_occluders}o",
        duration_s=duration_s,
        extent_m=np.array([-half - 10, half + 10, -half - 10, half + 10]),
        datum=np.array([40.0, -75.0, 0.0]),
        cameras=cameras,
        occluders=occ,
        targets=targets,
        gps_units=gps,
        entry_zones=zones,
        description="generated scale test",
        seed=seed,
        source="generated",
    )
