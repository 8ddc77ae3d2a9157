"""Every selectable policy by name: an explicit mapping, no registration on import.

Each entry builds a ``Policy`` for a site from a planner configuration and a seed.  The Ilie-Welch
search modes are also selectable by their own names (``heuristic``, ``selective``, ``exhaustive``:
the planner with that ``search_mode``).  The order below is the comparison's order (``ptz eval``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ptz_control.baselines.fixed import HoldPolicy, InstalledViewPolicy, RandomPolicy, StaticPolicy
from ptz_control.baselines.rules import ScanPolicy, TargetSelectionPolicy
from ptz_control.ilie_welch.cycle import IlieWelchPolicy
from ptz_control.model import SEARCH_MODES, PlannerConfig
from ptz_control.other_papers.mi import MiPolicy
from ptz_control.other_papers.potential_game import PotentialGamePolicy
from ptz_control.other_papers.pss_policy import PssPolicy
from ptz_control.policy import Policy, Site

Factory = Callable[[PlannerConfig, Site, int], Policy]


@dataclass(frozen=True)
class PolicyEntry:
    """How to build one policy, what it is, and whether ``ptz eval`` compares it by default."""

    factory: Factory
    description: str
    compared: bool = True
    search_mode: str | None = None  # an Ilie-Welch search mode selected by name


def _search_mode(mode: str) -> PolicyEntry:
    def build(cfg: PlannerConfig, site: Site, seed: int) -> Policy:
        return IlieWelchPolicy(cfg.with_(search_mode=mode), site, seed)

    what = {
        "heuristic": "BuildPlan's plans only",
        "selective": "a few first steps per camera",
        "exhaustive": "every first step and combination",
    }[mode]
    return PolicyEntry(build, f"Ilie & Welch 2012 planner, {mode} local planning ({what})", search_mode=mode)


POLICIES: dict[str, PolicyEntry] = {
    "static": PolicyEntry(
        StaticPolicy, "fixed cameras, zoomed out at the scene centre (Ilie & Welch 2012 section 6.1.2)"
    ),
    "fixed": PolicyEntry(
        InstalledViewPolicy, "fixed cameras held at their installed views (the scenario's initial_ptz)"
    ),
    **{m: _search_mode(m) for m in SEARCH_MODES},
    "random": PolicyEntry(
        RandomPolicy, "each camera aims at a random person with a random zoom (sanity check)"
    ),
    "fcfs": PolicyEntry(
        lambda cfg, site, seed: TargetSelectionPolicy(cfg, site, seed, rule="fcfs"),
        "scan at zoom 2, zoom onto the longest-waiting person (Sommerlade & Reid 2010)",
    ),
    "mi_2010": PolicyEntry(MiPolicy, "mutual information, cameras in sequence (Sommerlade & Reid 2010)"),
    "mi_2010_independent": PolicyEntry(
        lambda cfg, site, seed: MiPolicy(cfg, site, seed, coordination="independent"),
        "mutual information, each camera alone (Sommerlade & Reid 2010, 'MI, ind.')",
    ),
    "potential_game": PolicyEntry(
        PotentialGamePolicy, "distributed potential game, best responses (Ding et al. 2012)"
    ),
    "pss_2008": PolicyEntry(PssPolicy, "coordinate ascent on the PSS metric (Ilie, Welch & Macenko 2008)"),
    "random_target": PolicyEntry(
        lambda cfg, site, seed: TargetSelectionPolicy(cfg, site, seed, rule="random"),
        "scan at zoom 2, zoom onto a random person (Sommerlade & Reid 2010)",
    ),
    "scan": PolicyEntry(ScanPolicy, "each camera scans the ground at zoom 2 (Sommerlade & Reid 2010)"),
    "ilie_welch": PolicyEntry(
        IlieWelchPolicy, "Ilie & Welch 2012 planner with the configured search mode", compared=False
    ),
    "hold": PolicyEntry(HoldPolicy, "no planner: the cameras keep their initial settings", compared=False),
}


def policy_names() -> list[str]:
    """Every selectable policy name, sorted."""
    return sorted(POLICIES)


def comparison_policies() -> list[str]:
    """The policies ``ptz eval`` compares by default, in the report's order."""
    return [n for n, e in POLICIES.items() if e.compared]


def make_policy(
    name: str, config: PlannerConfig | None = None, site: Site | None = None, seed: int = 0
) -> Policy:
    """The policy called ``name`` for a site (ValueError for an unknown name)."""
    entry = POLICIES.get(name)
    if entry is None:
        raise ValueError(f"unknown policy {name!r}; one of {policy_names()}")
    policy = entry.factory(config or PlannerConfig(), site or Site([]), int(seed))
    policy.name = name  # the registered name (variants share a class)
    return policy
