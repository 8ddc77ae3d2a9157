"""scenario_tool: list, validate, draw and dry-run scenarios (ROS-free CLI).

ros2 run ptz_sim scenario_tool list
ros2 run ptz_sim scenario_tool validate my_site.yaml
ros2 run ptz_sim scenario_tool plot exercise -o /tmp/exercise.png [--time 60]
ros2 run ptz_sim scenario_tool run exercise [--rate-hz 2]      # headless: static cameras, prints stats
ros2 run ptz_sim scenario_tool gps-csv gps_drift -o /tmp/tracks  # each unit's simulated fixes as a CSV track
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ptz_core.gps import write_track_csv
from ptz_core.measurement import simulate_frame
from ptz_core.scenario import Scenario, ScenarioError, ScenarioWarning, list_scenarios, load_scenario
from ptz_core.world import World, recorded_track

if TYPE_CHECKING:  # matplotlib is imported where a plot is drawn (import cost)
    from matplotlib.figure import Figure


LEGEND_MAX_TARGETS = 12  # above it a legend of people would run off the figure: the title counts them


def plot_scenario(
    sc: Scenario,
    out_path: str | Path,
    t_s: float | None = None,
    fov_range_m: float | None = None,
    settings: dict[str, tuple[float, float, float]] | None = None,
) -> Path:
    """Write a top-down PNG (scenario_figure)."""
    import matplotlib.pyplot as plt

    fig = scenario_figure(sc, t_s, fov_range_m, settings)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def scenario_figure(
    sc: Scenario,
    t_s: float | None = None,
    fov_range_m: float | None = None,
    settings: dict[str, tuple[float, float, float]] | None = None,
) -> Figure:
    """Top-down: occluders, camera positions with their fields of view (at the initial or given
    settings), target trajectories (with positions at t_s when given) and entry zones. Markers have a
    size in points, not metres, so a camera never covers a small room's people."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    xmin, xmax, ymin, ymax = sc.extent_m
    span = max(xmax - xmin, ymax - ymin)
    rng_m = fov_range_m or 0.35 * span
    fig, ax = plt.subplots(figsize=(10, 10 * (ymax - ymin) / (xmax - xmin) + 0.8), dpi=110)
    for o in sc.occluders:  # boxes and building footprints alike
        ax.add_patch(Polygon(o.footprint_m, closed=True, color="firebrick", alpha=0.55))
        cx, cy = o.footprint_m.mean(axis=0)
        ax.text(
            float(cx),
            float(cy),
            f"{o.id}\n{o.max_m[2] - o.min_m[2]:.1f} m",
            ha="center",
            va="center",
            fontsize=7,
            color="white",
        )
    for z in sc.entry_zones:
        zx, zy = float(z.center_m[0]), float(z.center_m[1])
        ax.add_patch(Circle((zx, zy), z.radius_m, fill=False, ls="--", color="gray"))
        ax.text(zx, zy, z.id, fontsize=7, color="gray", ha="center")
    colors = plt.cm.tab10(np.linspace(0, 1, max(len(sc.targets), 1)))
    for tg, col in zip(sc.targets, colors, strict=False):
        wp = tg.waypoints
        ax.plot(
            wp[:, 1], wp[:, 2], "-", color=col, lw=1.5, label=f"{tg.id} ({tg.role})" if tg.role else tg.id
        )
        ax.plot(wp[0, 1], wp[0, 2], "o", color=col, ms=4)
        ax.plot(wp[-1, 1], wp[-1, 2], "s", color=col, ms=4)
    if t_s is not None:
        ids, pos, _ = sc.target_states(t_s)
        ax.plot(pos[:, 0], pos[:, 1], "k*", ms=9)
        for i, p in zip(ids, pos, strict=False):
            ax.text(p[0], p[1] + 0.01 * span, i, fontsize=7)
    for c in sc.cameras:
        cam = c.model
        pan, tilt, zoom = (settings or {}).get(c.id, tuple(c.initial_ptz))
        axis = cam.optical_axis_map(pan, tilt)
        heading = np.arctan2(axis[1], axis[0])
        half = float(cam.hfov_rad(zoom)) / 2
        apex = cam.position_m[:2]
        rays = [
            apex + rng_m * np.array([np.cos(a), np.sin(a)])
            for a in np.linspace(heading - half, heading + half, 9)
        ]
        ax.add_patch(Polygon([apex, *rays], closed=True, color="royalblue", alpha=0.13))
        ax.plot(*apex, "b^", ms=8)
        ax.text(
            apex[0],
            apex[1] - 0.025 * span,
            f"{c.id} ({cam.position_m[2]:.0f} m)",
            fontsize=8,
            color="navy",
            ha="center",
            va="top",
        )
    ax.set_xlim(xmin - 0.05 * span, xmax + 0.05 * span)
    ax.set_ylim(ymin - 0.05 * span, ymax + 0.05 * span)
    ax.set_aspect("equal")
    ax.set_xlabel("x east, m")
    ax.set_ylabel("y north, m")
    title = f"{sc.name}: {sc.description}" if sc.description else sc.name
    ax.set_title(f"{title}\n{len(sc.targets)} people, {len(sc.cameras)} cameras", fontsize=9)
    ax.grid(alpha=0.3)
    if 0 < len(sc.targets) <= LEGEND_MAX_TARGETS:
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def dry_run(sc: Scenario, rate_hz: float = 2.0, seed: int = 0) -> dict[str, dict[str, int]]:
    """Step the world through the scenario with every camera at its initial setting and simulate one
    frame per camera per step. Returns target id -> {'frames_present', 'detections', 'gps_fixes'}."""
    world = World(sc, seed=seed)
    rng = np.random.default_rng(seed)
    stats = {t.id: {"frames_present": 0, "detections": 0, "gps_fixes": 0} for t in sc.targets}
    stats["<false positive>"] = {"frames_present": 0, "detections": 0, "gps_fixes": 0}
    for t in np.arange(0.0, sc.duration_s + 1e-9, 1.0 / rate_hz):
        truth = world.ground_truth(float(t))
        for f in world.gps.fixes_until(float(t)):
            if f.target_id:  # (a recorded unit standing alone has no target)
                stats[f.target_id]["gps_fixes"] += 1
        for c in sc.cameras:
            pan, tilt, zoom = (float(v) for v in c.initial_ptz)
            fr = simulate_frame(
                c.model,
                c.detection,
                pan,
                tilt,
                zoom,
                truth.ids,
                truth.positions_m,
                truth.heights_m,
                sc.static_occluders,
                rng,
            )
            for i in truth.ids:
                stats[i]["frames_present"] += 1
            for g in fr.ground_truth_ids:
                stats[g or "<false positive>"]["detections"] += 1
    return stats


def write_gps_tracks(sc: Scenario, out_dir: str | Path, seed: int = 0) -> list[Path]:
    """Write each GPS unit's fixes over the scenario (the world's, seed) as <out_dir>/<unit>.csv in the
    recorded-track format a unit can replay (``recorded: {csv: ...}``)."""
    fixes = World(sc, seed=seed).gps.fixes_until(sc.duration_s)
    return [write_track_csv(Path(out_dir) / f"{u.id}.csv",
                            recorded_track([f for f in fixes if f.unit_id == u.id], f"{sc.name}:{u.id}"))
            for u in sc.gps_units]


def main(argv: list[str] | None = None) -> int:
    # ros2 run appends --ros-args when launched from a launch file; ignore it
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    ap = argparse.ArgumentParser(
        prog="scenario_tool", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="list the built-in scenarios")
    v = sub.add_parser("validate", help="validate scenario files (exit 1 on the first error)")
    v.add_argument("scenario", nargs="+")
    p = sub.add_parser("plot", help="write a top-down PNG")
    p.add_argument("scenario")
    p.add_argument("-o", "--output", default=None, help="PNG path (default: <name>.png)")
    p.add_argument("--time", type=float, default=None, help="mark the targets' positions at this time, s")
    p.add_argument("--fov-range", type=float, default=None, help="drawn length of the fields of view, m")
    r = sub.add_parser("run", help="headless dry run with static cameras; prints per-target statistics")
    r.add_argument("scenario")
    r.add_argument("--rate-hz", type=float, default=2.0)
    g = sub.add_parser("gps-csv", help="write each GPS unit's simulated fixes as a recorded-track CSV")
    g.add_argument("scenario")
    g.add_argument("-o", "--output", default=".", help="folder of the <unit>.csv files")
    for sp in (p, r, v, g):
        sp.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        if args.cmd == "list":
            for name in list_scenarios():
                sc = load_scenario(name)
                print(
                    f"{name:10s} {len(sc.cameras)} cameras, {len(sc.targets)} targets, "
                    f"{len(sc.occluders)} occluders,"
                    f" {sc.duration_s:.0f} s  {sc.description}"
                )
            print("generated:cameras=N,targets=M,occluders=K,layout=ring|grid  (scale tests)")
        elif args.cmd == "validate":
            for s in args.scenario:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", ScenarioWarning)
                    sc = load_scenario(s, seed=args.seed)
                for w in caught:
                    print(f"warning: {w.message}", file=sys.stderr)
                print(
                    f"{s}: ok ({len(sc.cameras)} cameras, {len(sc.targets)} targets, "
                    f"{len(sc.occluders)} occluders,"
                    f" {len(sc.gps_units)} GPS units, {sc.duration_s:.0f} s)"
                )
        elif args.cmd == "plot":
            sc = load_scenario(args.scenario, seed=args.seed)
            out = plot_scenario(sc, args.output or f"{sc.name}.png", args.time, args.fov_range)
            print(f"wrote {out}")
        elif args.cmd == "run":
            sc = load_scenario(args.scenario, seed=args.seed)
            stats = dry_run(sc, args.rate_hz, args.seed)
            print(
                f"{sc.name}: {sc.duration_s:.0f} s at {args.rate_hz:g} Hz, {len(sc.cameras)} static cameras"
            )
            print(f"{'target':18s} {'cam-frames':>10s} {'detections':>10s} {'gps fixes':>10s}")
            for tid, st in stats.items():
                print(f"{tid:18s} {st['frames_present']:10d} {st['detections']:10d} {st['gps_fixes']:10d}")
        elif args.cmd == "gps-csv":
            sc = load_scenario(args.scenario, seed=args.seed)
            for path in write_gps_tracks(sc, args.output, args.seed):
                print(f"wrote {path}")
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
