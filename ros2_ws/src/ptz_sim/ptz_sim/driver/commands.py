"""ROS-free command semantics of the simulated PTZ driver: what a PtzCommand means for the head.

A command arrives as plain values (``CommandRequest``, the fields of ptz_msgs/PtzCommand with its
stamps in seconds, None where unset).  ``interpret_command`` validates it against ``CommandBounds``:
a command for another camera, a non-finite goal, a non-finite or negative slew speed, a speed below
``min_speed_fraction`` of its axis's maximum (0 still means the maximum), or a plan step whose
transition_start or dwell_end lies more than ``max_step_lead_s`` ahead of now is refused (a 1e-6 rad/s
slew would leave the head "transitioning" for weeks, capturing nothing); the head keeps its last valid
command.  An empty goal means the plan step's setting; a goal given as a field of view (zoom 0,
hfov > 0) is converted to the zoom.
``DriverHead.command`` applies a valid command to the head: at once (timer-driven driver) or, in
lockstep, at its header stamp on every timeline (ptz_sim.driver.axes.StampedCommands); a goal beyond
the limits is clipped and reported.  Every rejection carries the diagnostics key and its text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.parameters import load_schema
from ptz_sim.driver.axes import PtzAxes, StampedCommands

_DRIVER = load_schema("ptz_sim", "camera_driver").default  # the bounds' defaults are the parameters'



@dataclass(frozen=True)
class CommandBounds:
    """What the driver accepts (its parameters min_speed_fraction and max_step_lead_s)."""

    min_speed_fraction: float = _DRIVER("min_speed_fraction")  # a speed > 0 is at least this x the max
    max_step_lead_s: float = _DRIVER("max_step_lead_s")  # step times at most this far ahead of now, s


@dataclass(frozen=True)
class Rejection:
    """A rejected (or corrected) part of an input: diagnostics key and a line saying what was wrong."""

    reason: str
    text: str


@dataclass(frozen=True)
class CommandRequest:
    """The values of one PtzCommand; settings are (pan_rad, tilt_rad, zoom, hfov_rad), times ROS s."""

    camera_id: str
    goal: tuple[float, float, float, float]
    step_setting: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    speeds: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rad/s, rad/s, zoom/s; 0 = the axis's max
    transition_start_s: float | None = None  # the plan step's transition start (None: now)
    dwell_end_s: float | None = None  # the plan step's dwell end (None: no dwell)
    stamp_s: float | None = None  # header stamp: when the command takes effect in lockstep (None: now)


@dataclass(frozen=True)
class HeadCommand:
    """A validated command: the goal as sent (before clipping to the limits) and the step's times."""

    goal_ptz: tuple[float, float, float]  # pan_rad, tilt_rad, zoom
    speeds: FloatArray  # (3,) as sent, each 0 (the axis's max) or within the bounds
    transition_start_s: float | None
    dwell_end_s: float | None
    effective_s: float  # lockstep: the command acts on the head from this time (its stamp)


@dataclass
class CommandOutcome:
    """What became of a command: the head's goal (clipped) when it was applied, and the rejections."""

    goal_ptz: FloatArray | None = None  # None: rejected, the head was not commanded
    rejections: list[Rejection] = field(default_factory=list)
    late: bool = False  # lockstep: stamped before a time a timeline had already computed


def interpret_command(req: CommandRequest, camera_id: str, cam: PtzCamera, now_s: float,
                      bounds: CommandBounds | None = None) -> tuple[HeadCommand | None, list[Rejection]]:
    """Validate a command for camera ``camera_id`` at clock time ``now_s`` (module doc).

    Returns the command (None when refused) and the rejections to count.  The lead of the plan step's
    times is not checked while the clock has not started (``now_s`` <= 0).
    """
    b = bounds or CommandBounds()
    if req.camera_id and req.camera_id != camera_id:
        return None, [Rejection("camera_id_mismatch", f"command for '{req.camera_id}' sent to '{camera_id}'")]
    g = req.goal
    s = req.step_setting
    if g[2] == 0.0 and g[3] == 0.0 and (s[2] != 0.0 or s[3] != 0.0):
        g = s  # an empty goal: the plan step's setting is the goal
    pan, tilt, zoom, hfov = g
    if zoom == 0.0 and np.isfinite(hfov) and hfov > 0.0:
        zoom = float(cam.zoom_for_hfov(hfov, clip=False))  # goal given as a field of view
    if not all(np.isfinite([pan, tilt, zoom])):
        return None, [Rejection("non_finite_goal", f"pan={pan} tilt={tilt} zoom={zoom}")]
    speeds = np.array(req.speeds, dtype=float)
    if np.any(~np.isfinite(speeds) | (speeds < 0)):
        return None, [Rejection("bad_speed", f"speeds {speeds.tolist()}: not finite or negative")]
    floor = b.min_speed_fraction * cam.axis_speeds
    if np.any((speeds > 0) & (speeds < floor)):
        return None, [Rejection("slow_speed", f"speeds {speeds.tolist()} below {b.min_speed_fraction:g} x "
                                              f"the axes' max {cam.axis_speeds.tolist()}")]
    start, dwell_end = req.transition_start_s, req.dwell_end_s
    if now_s > 0:
        for kind, t in (("far_transition_start", start), ("far_dwell_end", dwell_end)):
            if t is not None and t > now_s + b.max_step_lead_s:
                return None, [Rejection(kind, f"{kind[4:]} {t - now_s:.0f} s ahead (max_step_lead_s "
                                              f"{b.max_step_lead_s:g})")]
    eff = req.stamp_s if req.stamp_s is not None else now_s
    return HeadCommand((pan, tilt, zoom), speeds, start, dwell_end, eff), []


class DriverHead:
    """The simulated head of one camera and where its commands go.

    Timer-driven: one PtzAxes, commanded on arrival.  Lockstep: two copies of the head, since the
    state timeline runs ahead of the (delayed) exposures; each applies the commands stamped before the
    time it computes (StampedCommands), so a command's effect does not depend on when it arrives.
    ``axes`` is the head whose state is published.
    """

    def __init__(self, cam: PtzCamera, initial_ptz: FloatArray, t_s: float, lockstep: bool,
                 bounds: CommandBounds | None = None) -> None:
        self.cam = cam
        self.bounds = bounds or CommandBounds()
        self.axes = PtzAxes(cam, initial_ptz, t_s=t_s)
        self._stamped: StampedCommands | None = None
        if lockstep:
            frame_axes = PtzAxes(cam, initial_ptz, t_s=t_s)
            self._stamped = StampedCommands({"state": self.axes, "frame": frame_axes})

    def command(self, req: CommandRequest, camera_id: str, now_s: float) -> CommandOutcome:
        """Validate ``req`` (interpret_command) and apply it to the head (class doc)."""
        cmd, rejections = interpret_command(req, camera_id, self.cam, now_s, self.bounds)
        out = CommandOutcome(rejections=rejections)
        if cmd is None:
            return out
        pan, tilt, zoom = cmd.goal_ptz
        if self._stamped is not None:
            out.late = self._stamped.push(cmd.effective_s, [pan, tilt, zoom], cmd.speeds,
                                          cmd.transition_start_s, cmd.dwell_end_s)
            clipped_goal, clipped = self.cam.clip_goal([pan, tilt, zoom])
        else:
            res = self.axes.command([pan, tilt, zoom], now_s, cmd.speeds, cmd.transition_start_s,
                                    cmd.dwell_end_s)
            clipped_goal, clipped = res.goal_ptz, res.clipped
        if clipped:
            text = f"goal ({pan:.3f}, {tilt:.3f}, {zoom:.3f}) clipped to {clipped_goal.round(3)}"
            out.rejections.append(Rejection("out_of_limit", text))
        out.goal_ptz = clipped_goal
        return out

    def frame_axes(self, t_s: float) -> PtzAxes:
        """The head as it exposes at ``t_s`` (lockstep: the frame timeline advanced to t_s)."""
        return self.axes if self._stamped is None else self._stamped.advance("frame", t_s)

    def state_axes(self, t_s: float) -> PtzAxes:
        """The head as its state is published at ``t_s`` (lockstep: the state timeline advanced)."""
        return self.axes if self._stamped is None else self._stamped.advance("state", t_s)
