"""QoS profiles the nodes share."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

# the latest messages kept for subscribers that match late and ask for them (transient_local; volatile
# subscribers match too): in a lockstep run the t = 0 tracks, states, plan and ground truth come once,
# while the clock is held, and must still reach a node that matched their publisher after that
LATCHED_QOS = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Values of the nodes' sensor_qos_reliability parameter (params/*.yaml)
SENSOR_RELIABILITIES = ("best_effort", "reliable")


def sensor_qos(reliability: str, depth: int = 10) -> QoSProfile:
    """The subscription QoS of a sensor input (detections, camera_info, ptz/state, GPS fixes).

    best_effort matches both best-effort publishers (the sensor-data profile camera drivers usually
    offer) and reliable ones, but may drop a message under load; reliable matches only reliable
    publishers and loses nothing they send (the orchestrator's choice for the graphs it runs itself,
    whose drivers and replay offer reliable: a lockstep run must see every input).
    """
    if reliability not in SENSOR_RELIABILITIES:
        raise ValueError(f"sensor_qos_reliability {reliability!r}: one of {', '.join(SENSOR_RELIABILITIES)}")
    rel = ReliabilityPolicy.BEST_EFFORT if reliability == "best_effort" else ReliabilityPolicy.RELIABLE
    return QoSProfile(depth=depth, reliability=rel, durability=DurabilityPolicy.VOLATILE)
