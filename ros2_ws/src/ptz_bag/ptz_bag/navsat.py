"""A recorded GPS track from a bag: the sensor_msgs/NavSatFix messages of one topic, as the
ptz_core.gps.RecordedTrack a scenario's GPS unit replays (registered as the ``bag`` reader of entry point
group ptz_core.gps.READER_GROUP: ptz_core cannot import ptz_bag, which depends on it).

Times are the messages' header stamps (s).  Messages without a fix (status STATUS_NO_FIX, or NaN
latitude / longitude, as a receiver publishes while it has none) are left out: they are the track's gaps.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ptz_bag.errors import BagError
from ptz_bag.reader import open_bag
from ptz_bag.typestore import ptz_typestore
from ptz_core.gps import RecordedTrack, TrackFileError, track_from_navsatfix

NAVSATFIX = "sensor_msgs/msg/NavSatFix"
STATUS_NO_FIX = -1


def read_navsatfix_track(path: str | Path, topic: str | None = None) -> RecordedTrack:
    """The fixes of NavSatFix topic ``topic`` (None: the bag's only NavSatFix topic) of the bag at path.

    TrackFileError names what is wrong: no such bag, no or several NavSatFix topics, a topic of another
    type, a damaged bag (its problems), or no message with a fix.
    """
    try:
        bag = open_bag(path)
    except BagError as exc:
        raise TrackFileError(str(exc)) from None
    with bag:
        navs = [t for t in bag.topics if t.type == NAVSATFIX]
        if topic is None:
            if len(navs) != 1:
                raise TrackFileError(f"has {len(navs)} {NAVSATFIX} topics {[t.name for t in navs]}: "
                                     "name one with topic")
            info = navs[0]
        else:
            want = topic if topic.startswith("/") else "/" + topic
            match = [t for t in bag.topics if t.name == want]
            if not match:
                raise TrackFileError(f"has no topic {want} ({NAVSATFIX} topics: {[t.name for t in navs]})")
            info = match[0]
            if info.type != NAVSATFIX:
                raise TrackFileError(f"topic {want} holds {info.type}, not {NAVSATFIX}")
        store = ptz_typestore()
        t_s: list[float] = []
        lat: list[float] = []
        lon: list[float] = []
        alt: list[float] = []
        cov: list[list[float]] = []
        ctype: list[int] = []
        for _, _, raw in bag.messages(np.flatnonzero(bag.topic_index == info.index)):
            m: Any = store.deserialize_cdr(raw, NAVSATFIX)
            if int(m.status.status) <= STATUS_NO_FIX or not (math.isfinite(m.latitude)
                                                             and math.isfinite(m.longitude)):
                continue
            t_s.append(float(m.header.stamp.sec) + 1e-9 * float(m.header.stamp.nanosec))
            lat.append(float(m.latitude))
            lon.append(float(m.longitude))
            alt.append(float(m.altitude))
            cov.append([float(v) for v in m.position_covariance])
            ctype.append(int(m.position_covariance_type))
        if bag.problems:
            raise TrackFileError(f"is damaged: {'; '.join(bag.problems)}")
    if not t_s:
        raise TrackFileError(f"topic {info.name} holds no message with a fix")
    return track_from_navsatfix(f"{path}:{info.name}", t_s, lat, lon, alt, cov, ctype)
