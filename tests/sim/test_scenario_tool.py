"""The built-in scenarios load and run; the tool writes a top-down PNG of each."""

import matplotlib.image as mpimg
import pytest

from ptz_core.scenario import BUILTIN_SCENARIOS, load_scenario
from ptz_sim import scenario_tool


@pytest.mark.parametrize(("name", "rate_hz"), [("exercise", 0.25), ("lab", 0.5), ("hallway", 4.0)])
def test_builtin_scenarios_run_and_every_target_is_detected_and_tracked_by_gps(name, rate_hz):
    sc = load_scenario(name)
    stats = scenario_tool.dry_run(sc, rate_hz=rate_hz)
    for t in sc.targets:
        assert stats[t.id]["frames_present"] > 0, t.id
        assert stats[t.id]["detections"] > 0, f"{name}: {t.id} never detected by the static cameras"
    for g in sc.gps_units:
        assert stats[g.target_id]["gps_fixes"] > 0


@pytest.mark.parametrize("name", BUILTIN_SCENARIOS)
def test_plot_writes_a_top_down_png(tmp_path, name, capsys):
    out = tmp_path / f"{name}.png"
    assert scenario_tool.main(["plot", name, "-o", str(out), "--time", "5"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    img = mpimg.imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_cli_list_and_validate(tmp_path, capsys):
    assert scenario_tool.main(["list"]) == 0
    out = capsys.readouterr().out
    assert all(n in out for n in BUILTIN_SCENARIOS)
    assert scenario_tool.main(["validate", "hallway", "lab", "--ros-args", "-r", "x:=y"]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration_s: 10\nextent_m: [0, 1, 0, 1]\ndatum: [0, 0, 0]\ncameras: []\n")
    assert scenario_tool.main(["validate", str(bad)]) == 1
    assert "bad.yaml: cameras: needs at least one camera" in capsys.readouterr().err
    (tmp_path / "c1.yaml").write_text(
        "image_width: 640\nimage_height: 480\n"
        "camera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\n"
    )
    warn = tmp_path / "warn.yaml"
    warn.write_text(
        "name: w\nduration_s: 10\nextent_m: [0, 9, 0, 9]\n"
        "cameras: [{id: c1, position_m: [0, 0, 5], calibration: c1.yaml, image_size_px: [320, 240]}]\n"
    )
    assert scenario_tool.main(["validate", str(warn)]) == 0  # a warning, not an error
    out = capsys.readouterr()
    assert "warn.yaml: ok" in out.out and "warning:" in out.err and "cameras[0].image_size_px" in out.err


@pytest.mark.parametrize("name", ["hallway", "campus"])
def test_the_plot_legend_lists_people_only_while_it_fits(name):
    """Issue 22 item 7: one legend entry per person ran off the figure on a large site (318 entries);
    above LEGEND_MAX_TARGETS the title counts the people instead."""
    import matplotlib.pyplot as plt

    from ptz_core.scenario import load_scenario

    sc = load_scenario(name)
    fig = scenario_tool.scenario_figure(sc, t_s=5.0)
    try:
        ax = fig.axes[0]
        legend = ax.get_legend()
        if len(sc.targets) <= scenario_tool.LEGEND_MAX_TARGETS:
            assert legend is not None and len(legend.get_texts()) == len(sc.targets)
        else:
            assert legend is None
        assert f"{len(sc.targets)} people, {len(sc.cameras)} cameras" in ax.get_title()
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("x east, m", "y north, m")
    finally:
        plt.close(fig)
