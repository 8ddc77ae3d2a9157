"""The simulated head of one camera and where its commands go (ROS-free). What a command means
(validation) is the generic driver core's, ptz_core.driver.commands, re-exported here."""

from __future__ import annotations

from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.driver.commands import (  # noqa: F401  (re-exported: the simulated driver's names)
    CommandBounds,
    CommandOutcome,
    CommandRequest,
    HeadCommand,
    Rejection,
    interpret_command,
)
from ptz_sim.driver.axes import PtzAxes, StampedCommands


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
