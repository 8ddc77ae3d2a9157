"""The orchestrator's view hooks: --view adds the view node to sim, live, record and replay (not
critical, on the run's clock, --view-port as its port), and `ptz view --bag` forwards to the exporter."""

from __future__ import annotations

import pytest
from ptz_network import build_parser

from orchestrator.compose import compose
from orchestrator.params import RunParams
from orchestrator.view import export_args


def _view(argv: list[str], with_sim: bool) -> list:
    args = build_parser().parse_args(argv)
    specs = compose(args, with_sim=with_sim)
    RunParams(args).apply(specs)  # every value checked against the view's schema
    return [s for s in specs if s.name == "view"]


@pytest.mark.parametrize(("argv", "with_sim", "sim_time"), [
    (["sim", "--view", "--view-port", "0"], True, True),
    (["sim", "--view", "--rate", "0", "--view-port", "0"], True, False),
    (["live", "--view", "--view-port", "0"], False, False),
])
def test_view_adds_the_view_node(argv: list[str], with_sim: bool, sim_time: bool):
    (view,) = _view(argv, with_sim)
    assert (view.package, view.executable, view.critical) == ("ptz_view", "view_node", False)
    assert view.params["port"] == 0 and view.params["use_sim_time"] is sim_time
    assert view.params["scenario"] == "exercise"
    assert view.param_files and view.param_files[0].name == "view.yaml"  # the shipped values first


def test_no_view_without_the_flag():
    assert _view(["sim"], True) == [] and _view(["live"], False) == []


def test_a_view_parameter_is_checked_before_the_run():
    from orchestrator.params import ParamError

    args = build_parser().parse_args(["sim", "--view", "--set", "view.port=70000"])
    with pytest.raises(ParamError):
        RunParams(args).apply(compose(args, with_sim=True))


def test_view_bag_forwards_to_the_exporter():
    args = build_parser().parse_args(["view", "--bag", "b", "--export", "o.mcap", "--namespace", "a",
                                      "--export-rate", "2"])
    assert export_args(args) == ["--bag", "b", "--export", "o.mcap", "--seed", "0", "--rate", "2.0",
                                 "--namespace", "a"]
    with pytest.raises(SystemExit):
        export_args(build_parser().parse_args(["view", "--bag", "b"]))


def test_the_world_waits_for_the_view_as_well():
    """The view subscribes to the GPS fixes and /clock: counted, it never stands in for the tracker."""
    worlds = {}
    for argv in (["sim"], ["sim", "--view"]):
        args = build_parser().parse_args(argv)
        worlds[len(argv)] = next(s for s in compose(args, with_sim=True) if s.name == "world").params
    assert worlds[2]["start_subscribers"] == worlds[1]["start_subscribers"] + 1
    assert worlds[2]["start_clock_subscribers"] == worlds[1]["start_clock_subscribers"] + 1
