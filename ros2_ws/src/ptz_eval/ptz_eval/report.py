"""Plots (matplotlib, Agg) and the Markdown report of a policy comparison.

- metric_over_time.png: the realised Ilie-Welch metric per policy over time (2012 paper, Fig. 9);
- metric_differences.png: each policy's metric minus the reference policy's (Fig. 10; reference:
  exhaustive when it ran, else the first policy);
- snapshots_<policy>.png: top-down views at a few instants with occluders, cameras (triangle green
  while capturing, blue while transitioning), fields of view, agencies and tracks (Figs. 6-8);
- report.md: the table, the plots, what each number means; summary.json: every number in the table.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ptz_core.scenario import Scenario, load_scenario
from ptz_eval.compare import TABLE_COLUMNS, Comparison, markdown_table
from ptz_eval.runlog import MODE_TRANSITIONING, STATUS_TENTATIVE, RunLog

if TYPE_CHECKING:  # matplotlib is imported where a plot is drawn (import cost)
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def reference_policy(comp: Comparison) -> str:
    """The policy differences are taken against (exhaustive search, as in the paper's Fig. 10)."""
    for cand in ("exhaustive", "selective"):
        if cand in comp.runs:
            return cand
    return comp.policies[0]


def _line_style(k: int) -> dict[str, object]:
    """A distinct colour and dash per curve: tab10 alone repeats after ten policies."""
    return {"color": f"C{k % 10}", "linestyle": ("-", "--", ":", "-.")[(k // 10) % 4]}


def plot_metric_over_time(comp: Comparison, path: Path) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, (name, run) in enumerate(comp.runs.items()):
        s = run.series
        if "metric" in s:
            ok = s["metric_n_rois"] > 0
            ax.plot(s["metric_t_s"][ok], s["metric"][ok], label=name, lw=1.2, **_line_style(k))
    title = f"Metric over time, {comp.scenario} seed {comp.seed} (cf. Ilie & Welch 2012 Fig. 9)"
    return _save_time_plot(plt, fig, ax, path, "Ilie-Welch metric (m), smaller is better", title)


def _save_time_plot(plt: ModuleType, fig: Figure, ax: Axes, path: Path, ylabel: str, title: str) -> Path:
    """Label a plot over time, save it (PNG) and close it."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def metric_differences(comp: Comparison) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per policy: (t_s, metric - reference metric) at the reference's cycle times (NaN where absent)."""
    if not comp.runs:
        return {}
    ref = comp.runs[reference_policy(comp)].series
    if "metric" not in ref:
        return {}
    t_ref = ref["metric_t_s"]
    m_ref = np.where(ref["metric_n_rois"] > 0, ref["metric"], np.nan)
    out = {}
    for name, run in comp.runs.items():
        s = run.series
        if "metric" not in s:
            continue
        m = np.where(s["metric_n_rois"] > 0, s["metric"], np.nan)
        vals = np.full(t_ref.shape, np.nan)
        for i, t in enumerate(t_ref):
            j = np.flatnonzero(np.abs(s["metric_t_s"] - t) < 1e-6)
            if j.size:
                vals[i] = m[j[0]] - m_ref[i]
        out[name] = (t_ref, vals)
    return out


def plot_metric_differences(comp: Comparison, path: Path) -> Path:
    plt = _plt()
    ref = reference_policy(comp) if comp.runs else ""
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, (name, (t, d)) in enumerate(metric_differences(comp).items()):
        if name == ref:
            continue
        ax.plot(t, d, label=f"{name} - {ref}", lw=1.2, **_line_style(k))
    ax.axhline(0.0, color="k", lw=0.8)
    title = f"Differences in metric values over time (cf. Fig. 10), reference: {ref}"
    return _save_time_plot(plt, fig, ax, path, "metric difference (m)", title)


def snapshot_times(log: RunLog, n: int = 3) -> list[float]:
    """n planning-cycle times spread over the run (the middle of n equal parts)."""
    t = log.plan_t_s if log.plan_t_s.size else log.gt_t_s
    if t.size == 0:
        return []
    lo, hi = float(t.min()), float(t.max())
    want = [lo + (hi - lo) * (k + 0.5) / n for k in range(n)]
    return [float(t[np.argmin(np.abs(t - w))]) for w in want]


def plot_snapshots(log: RunLog, scenario: Scenario, path: Path, times: list[float] | None = None) -> Path:
    """Top-down views (Figs. 6-8) as a PNG: see snapshot_figure."""
    plt = _plt()
    fig = snapshot_figure(log, scenario, times)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def snapshot_figure(log: RunLog, scenario: Scenario, times: list[float] | None = None) -> Figure:
    """Top-down views (Figs. 6-8): occluders, cameras and their fields of view, agencies, targets, tracks.
    Cameras are drawn as markers of a fixed size in points, so they never cover a small room's people."""
    plt = _plt()
    from matplotlib.patches import Circle, Polygon

    times = times or snapshot_times(log)
    fig, axs = plt.subplots(1, max(len(times), 1), figsize=(5.2 * max(len(times), 1), 4.6), squeeze=False)
    ext = np.asarray(scenario.extent_m, float)
    span = max(ext[1] - ext[0], ext[3] - ext[2])
    cams = [c.model for c in scenario.cameras]
    cmap = plt.get_cmap("tab10")
    for ax, t in zip(axs[0], times, strict=False):
        for o in scenario.occluders:
            ax.add_patch(Polygon(o.footprint_m, closed=True, color="0.6", alpha=0.7))
        # agencies of the latest plan at or before t
        k = int(np.searchsorted(log.plan_t_s, t + 1e-9, side="right")) - 1
        cam_color = {}
        if k >= 0:
            for j, a in enumerate(np.flatnonzero(log.ag_row == k)):
                col = cmap(j % 10)
                r = max(0.5 * float(log.ag_diameter_m[a]), 1.0) + 1.0
                c = log.ag_centroid_m[a]
                ax.add_patch(Circle((c[0], c[1]), r, fill=False, ec=col, lw=1.5))
                for ci in np.flatnonzero(log.ag_cameras[a]):
                    cam_color[int(ci)] = col
        settings, mode = log.camera_setting_at(t)
        for cam in cams:
            li = log.camera_ids.index(cam.camera_id) if cam.camera_id in log.camera_ids else None
            if li is None or not np.all(np.isfinite(settings[0, li])):
                continue
            p, ti, z = settings[0, li]
            pos = cam.position_m
            moving = mode[0, li] == MODE_TRANSITIONING
            ax.plot(pos[0], pos[1], "s", ms=5, color=cam_color.get(li, "0.2"))
            Rcm = cam.R_cam_map(p, ti)
            half = math.tan(0.5 * float(cam.hfov_rad(z)))
            L = 0.35 * span
            pts = [pos[:2]]
            for sx in (-half, half):
                d = Rcm.T @ np.array([sx, 0.0, 1.0])
                d2 = d[:2] / max(np.linalg.norm(d[:2]), 1e-9)
                pts.append(pos[:2] + L * d2)
            tri_col = "tab:blue" if moving else "tab:green"
            ax.add_patch(Polygon(np.array(pts), closed=True, fill=False, ec=tri_col, lw=1.0))
            ax.annotate(cam.camera_id, (pos[0], pos[1]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
        # ground truth (interpolated) and tracks (latest output)
        kk = int(np.argmin(np.abs(log.gt_t_s - t))) if log.gt_t_s.size else -1
        if kk >= 0:
            _, gp, _ = log.gt_at(kk)
            ax.plot(gp[:, 0], gp[:, 1], "o", ms=5, mfc="none", mec="k", label="ground truth")
        kt = int(np.searchsorted(log.trk_t_s, t + 1e-9, side="right")) - 1
        if kt >= 0:
            rows = log.tracks_at(kt)
            rows = rows[log.trk_status[rows] != STATUS_TENTATIVE]
            tp = log.trk_pos_m[rows]
            ax.plot(tp[:, 0], tp[:, 1], "x", color="tab:red", ms=5, label="tracks")
            for r in rows:  # 2-sigma horizontal extent
                s = 2.0 * math.sqrt(max(float(np.max(np.diag(log.trk_cov[r])[:2])), 0.0))
                ax.add_patch(Circle((log.trk_pos_m[r, 0], log.trk_pos_m[r, 1]), s, fill=False, ec="tab:red",
                                    lw=0.5, alpha=0.6))
        margin = 0.05 * span
        ax.set_xlim(ext[0] - margin, ext[1] + margin)
        ax.set_ylim(ext[2] - margin, ext[3] + margin)
        ax.set_aspect("equal")
        ax.set_xlabel("x east, m", fontsize=8)
        ax.set_ylabel("y north, m", fontsize=8)
        ax.set_title(f"{log.meta.get('policy', '')}  t = {t:.0f} s", fontsize=9)
        ax.legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    return fig


def summary_dict(comp: Comparison) -> dict:
    """Every number of the table (and the other scalars) per policy, JSON-able."""

    def clean(v):
        if isinstance(v, (float, np.floating)):
            return float(v) if np.isfinite(v) else None
        if isinstance(v, (int, np.integer)):
            return int(v)
        return v

    return {
        "scenario": comp.scenario,
        "seed": comp.seed,
        "duration_s": comp.duration_s,
        "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(comp.params).items()},
        "reference_policy": reference_policy(comp) if comp.runs else None,
        "columns": [k for k, _, _ in TABLE_COLUMNS],
        "policies": {name: {k: clean(v) for k, v in run.row.items()} for name, run in comp.runs.items()},
        "settings": dict(comp.settings),  # overrides of the runs' defaults ({}: none)
        "failures": dict(comp.failures),
        "run_logs": {name: (str(run.log_path) if run.log_path else None) for name, run in comp.runs.items()},
    }


_DEFINITIONS = """\
## What the numbers are

- **metric (m)**: the Ilie & Welch 2012 metric (Eq. 32, smaller is better) *realised* by the run: at every
  planning cycle, the tracker's current estimates (confirmed and coasting tracks) are scored by the
  planner's own metric code (`ptz_control.ilie_welch.metric.evaluate`) under the camera settings the cameras
  actually executed in the following {H} cycle(s) (from the PtzState log, no capture while transitioning),
  with the scenario's occluders and GPS rates; summed over tracks, averaged over time steps and the two
  surrogate cubes. Mean over cycles with at least one track. **metric / target**: the same divided by the
  number of tracks.
- **reported objective**: mean of what the policy itself reported per cycle (`NetworkPlan.metric`): for the
  Ilie-Welch policies, static and fixed, the predicted Eq. 32 value of its chosen plans over the planning
  horizon (incl. entry-zone ROIs); for the other papers' policies, their own objective (not comparable
  across policies).
- **MOTA / MOTP / IDSW / FP / FN**: CLEAR-MOT with py-motmetrics on a {P} s grid over the whole run (start-up
  included), 3D Euclidean distance threshold {D} m between a target's centre at half height and a track's
  position (the tracker's own evaluation, `ptz_eval.tracker_eval`, uses 2 m too; GPS-only tracks carry
  1.5 m horizontal noise, so 1 m would count many of them as misses plus false positives). Hypotheses are
  the tracks the tracker reports (`/tracks`: confirmed and coasting; tentative tracks are never reported),
  extrapolated at constant velocity from the latest tracker output; ground truth interpolated. MOTA depends
  strongly on where the cameras look: `static` is the paper's baseline (zoom 1, aimed at the scene centre),
  `fixed` a real fixed network's (each camera held at its installed view, the scenario's `initial_ptz`),
  neither the activity-aimed "wide static" cameras of the tracker's evaluation. **RMSE**: root mean square 3D
  position error of the matched pairs.
- **coverage >=2**: share of target-seconds seen by at least two cameras, from ground truth `visible_from`
  (gt) or from the detection log (det: a camera detected the target within the last {S} s).
- **resolution, latency, fragmentation** (Sommerlade et al. 2010, section VII): resolution = mean over every
  (camera frame, present target) pair of the observed area relative to the unzoomed camera
  ((f(zoom)/f(1))^2 when detected, 0 when not); latency = mean time from a target's appearance to its first
  detection (targets never detected are listed as `never_detected` in summary.json); fragmentation = mean
  number of observed segments per target (a target counts as observed while detected within the last {S} s;
  1 = never lost once found).
- **cycle time median / p90 (ms)**: the policy's decision time per planning cycle, median and 90th
  percentile over the run's cycles, from the logged plan compute times (`plan_compute_s` in the run log:
  the policy's own `compute_time_s`, or the wall time around the policy call when it reports none);
  machine- and load-dependent, unlike every other column.
- **sim s / wall s**: speed of the in-process run.
"""


def settings_text(settings: dict) -> str:
    """Comparison.settings as report text: `planner.horizon_steps=10`, `clock_start_s=1000.0`."""
    items = []
    for key, value in settings.items():
        if isinstance(value, dict):
            items += [f"`{key}.{k}={v!r}`" for k, v in value.items()]
        else:
            items.append(f"`{key}={value!r}`")
    return ", ".join(items)


def write_report(comp: Comparison, out_dir: str | Path, scenario: Scenario | None = None) -> Path:
    """Write plots, report.md and summary.json into out_dir; returns the report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc = scenario or load_scenario(comp.scenario, seed=comp.seed)
    plots = {"metric": plot_metric_over_time(comp, out / "metric_over_time.png")}
    stale = out / "metric_differences.png"
    if len(comp.runs) > 1:  # one policy has nothing to differ from
        plots["diff"] = plot_metric_differences(comp, stale)
    else:
        stale.unlink(missing_ok=True)  # an earlier report's in the same folder would mislead
    snaps = {name: plot_snapshots(run.log, sc, out / f"snapshots_{name}.png")
             for name, run in comp.runs.items()}
    summary = summary_dict(comp)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False))
    p = comp.params
    lines = [
        f"# Policy comparison: {comp.scenario}, seed {comp.seed}",
        "",
        f"{len(comp.runs)} policies on the same scenario and seed, {comp.duration_s:.0f} s of simulated time "
        "each. Every number below is in [summary.json](summary.json) and is recomputed by `ptz_eval.metrics` "
        "from the run logs in [runs/](runs/).",
        "",
        *([f"Settings other than the defaults: {settings_text(comp.settings)}.", ""]
          if comp.settings else []),
        markdown_table(comp),
        "",
        *(["**Failed runs** (not in the table): "
           + "; ".join(f"`{k}`: {v}" for k, v in comp.failures.items()), ""] if comp.failures else []),
        "## Plots",
        "",
        "- Metric over time per policy (cf. Ilie & Welch 2012 Fig. 9): "
        f"![metric over time]({plots['metric'].name})",
        *([f"- Differences to `{reference_policy(comp)}` (cf. Fig. 10): "
           f"![metric differences]({plots['diff'].name})"] if "diff" in plots else []),
        "- Top-down snapshots (cf. Figs. 6-8: occluders grey, cameras as squares in their agency's colour, "
        "field of view green while capturing and blue while transitioning, agencies as circles, ground "
        "truth as black rings, tracks as red crosses with 2-sigma circles):",
    ]
    for name, path in snaps.items():
        lines.append(f"  - {name}: [{path.name}]({path.name})")
    lines += ["", _DEFINITIONS.format(H=p.metric_horizon_steps, P=p.eval_period_s, D=p.max_distance_m,
                                      S=p.seen_hold_s)]
    lines += ["## Run logs", ""]
    for name, run in comp.runs.items():
        if run.log_path:
            lp = Path(run.log_path)
            shown = lp.relative_to(out) if lp.is_relative_to(out) else lp
            lines.append(f"- {name}: `{shown}` ({run.log.meta.get('source', '')})")
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
