"""Scenario worlds: cameras, occluders, targets with trajectories, GPS units, entry zones.

``load_scenario(name_or_path, seed)`` loads a built-in scenario, a YAML file or a generated one and
raises ScenarioError naming the file, the key and the problem (a ScenarioWarning, in the same form, for
what loads but is probably not what was meant).

- ``model``: the Scenario and its parts; ground truth at any time (``Scenario.target_states``).
- ``parsing``: scenario files (validation, trajectory forms, loading by name); ``cameras`` and
  ``reader`` hold the camera entries and the typed YAML access.
- ``generated``: scale-test worlds (``generate_scenario``).

Built-ins (ptz_core/scenarios/*.yaml): ``exercise`` (Ilie & Welch 2012 section 6.1.1, the project
default), ``lab`` (section 6.2), ``hallway`` (Ilie, Welch & Macenko 2008 section 4.2).
"""

from ptz_core.scenario.generated import generate_scenario
from ptz_core.scenario.model import (
    BoxOccluder,
    CameraSpec,
    EntryZone,
    GpsUnitSpec,
    PolygonOccluder,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    TargetSpec,
)
from ptz_core.scenario.parsing import (
    BUILTIN_SCENARIOS,
    DEFAULT_SCENARIO,
    SCENARIO_DIR,
    builtin_scenario_path,
    list_scenarios,
    load_scenario,
    scenario_from_dict,
)

__all__ = [
    "BUILTIN_SCENARIOS",
    "DEFAULT_SCENARIO",
    "SCENARIO_DIR",
    "BoxOccluder",
    "CameraSpec",
    "EntryZone",
    "GpsUnitSpec",
    "PolygonOccluder",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "TargetSpec",
    "builtin_scenario_path",
    "generate_scenario",
    "list_scenarios",
    "load_scenario",
    "scenario_from_dict",
]
