"""pss_score CLI: scores a static configuration of a scenario."""

from __future__ import annotations

import json

from ptz_control.pss_cli import main


def test_cli_sweep_json(capsys):
    assert main(["--scenario", "hallway", "--sweep-zoom", "1,3,8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    scores = [r["pss"] for r in out["results"]]
    assert len(scores) == 3 and scores[1] > scores[0] and scores[1] > scores[2]
    assert set(out["results"][0]["settings"]) == {"cam1", "cam2", "cam3", "cam4"}


def test_cli_explicit_setting_and_bad_input(capsys):
    assert main(["--scenario", "hallway", "--setting", "cam1=aim:2", "--focus", "5"]) == 0
    assert "PSS" in capsys.readouterr().out
    assert main(["--scenario", "hallway", "--setting", "nope=1,2,3"]) == 2
    assert main(["--scenario", "hallway", "--setting", "cam1=1,2"]) == 2
    assert "pss_score:" in capsys.readouterr().err
