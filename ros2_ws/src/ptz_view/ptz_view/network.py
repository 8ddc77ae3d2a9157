"""The network a view shows, from its scenario or live network file (the file the tracker, planner and
camera_tf read): the scene builder, the cameras' and the GPS units' ids."""

from __future__ import annotations

from collections.abc import Sequence

from ptz_core.scenario import ScenarioError, load_scenario
from ptz_view.scene import SceneBuilder


def _chosen(wanted: Sequence[str], available: list[str], what: str) -> list[str]:
    """`wanted` (empty or [""]: all of `available`), refused when it names one the file lacks."""
    names = [w for w in wanted if w]
    if not names:
        return available
    missing = [w for w in names if w not in available]
    if missing:
        raise ScenarioError(f"no {what} {', '.join(missing)} in the network (it has {', '.join(available)})")
    return names


def network_view(
    scenario: str,
    seed: int = 0,
    camera_ids: Sequence[str] = (),
    gps_units: Sequence[str] = (),
    sigma: float = 2.0,
) -> tuple[SceneBuilder, list[str], list[str]]:
    """(scene builder, camera ids, GPS unit ids) of a network; ScenarioError naming the problem."""
    sc = load_scenario(scenario, seed=seed)
    cams = _chosen(camera_ids, [c.id for c in sc.cameras], "camera")
    units = _chosen(gps_units, [u.id for u in sc.gps_units], "GPS unit")
    models = [c.model for c in sc.cameras if c.id in cams]
    return SceneBuilder(sc, models, sigma=sigma), cams, units
