"""ROS time as the node graph carries it, ROS-free: message stamps are whole nanoseconds
(builtin_interfaces/Time sec + nanosec), the nodes compute in float seconds.

The in-process runner (ptz_eval.runner) uses these same conversions when it reproduces a graph run on
a clock that reads ``clock_start_s`` at scenario time 0 (ptz_common.conversions builds the messages'
stamps from them), so both runs see the same times to the last bit.
"""

from __future__ import annotations

import math

NS_PER_S = 1_000_000_000


def s_to_ns(t_s: float) -> int:
    """Float seconds -> the nearest whole nanosecond (a stamp's value); ValueError when not finite."""
    if not math.isfinite(t_s):
        raise ValueError(f"time must be finite, got {t_s}")
    return round(t_s * NS_PER_S)


def ns_to_s(t_ns: int) -> float:
    """Whole nanoseconds -> float seconds as a node reads a stamp: sec + nanosec * 1e-9."""
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    return sec + nanosec * 1e-9


def stamped_s(t_s: float) -> float:
    """A time as it comes back from a message stamp (rounded to the nanosecond)."""
    return ns_to_s(s_to_ns(t_s))
