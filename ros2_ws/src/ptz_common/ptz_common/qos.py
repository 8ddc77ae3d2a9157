"""QoS profiles the nodes share."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile

# the latest messages kept for subscribers that match late and ask for them (transient_local; volatile
# subscribers match too): in a lockstep run the t = 0 tracks, states, plan and ground truth come once,
# while the clock is held, and must still reach a node that matched their publisher after that
LATCHED_QOS = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
