"""ROS-free command semantics of every PTZ driver (simulated or real): what a PtzCommand means.

A command arrives as plain values (``CommandRequest``, the fields of ptz_msgs/PtzCommand with its
stamps in seconds, None where unset).  ``interpret_command`` validates it against ``CommandBounds``:
a command for another camera, a non-finite goal, a non-finite or negative slew speed, a speed below
``min_speed_fraction`` of its axis's maximum (0 still means the maximum), or a plan step whose
transition_start or dwell_end lies more than ``max_step_lead_s`` ahead of now is refused (a 1e-6 rad/s
slew would leave the head "transitioning" for weeks, capturing nothing); the head keeps its last valid
command.  An empty goal means the plan step's setting; a goal given as a field of view (zoom 0,
hfov > 0) is converted to the zoom.
The simulated driver applies a valid command with ptz_sim.driver.commands.DriverHead, a real one with
ptz_drivers.core.device.DeviceHead; a goal beyond the limits is clipped and reported.  Every rejection
carries the diagnostics key and its text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera

# the defaults of the drivers' parameters min_speed_fraction and max_step_lead_s (ptz_sim camera_driver and
# ptz_drivers ptz_driver declare them; tests/sim and tests/drivers check that they agree with these)
DEFAULT_MIN_SPEED_FRACTION = 0.05
DEFAULT_MAX_STEP_LEAD_S = 60.0



@dataclass(frozen=True)
class CommandBounds:
    """What the driver accepts (its parameters min_speed_fraction and max_step_lead_s)."""

    min_speed_fraction: float = DEFAULT_MIN_SPEED_FRACTION  # a speed > 0 is at least this x the max
    max_step_lead_s: float = DEFAULT_MAX_STEP_LEAD_S  # step times at most this far ahead of now, s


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
