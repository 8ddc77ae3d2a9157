"""NodeHealth's heartbeat: /diagnostics on the node's period of steady time, also while its sim clock
has not started (an idle node, a world that is down), with an increasing `heartbeat` value (issue 15:
the orchestrator's watchdog restarts a node whose heartbeats stop)."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter

from ptz_common.diagnostics import NodeHealth


@pytest.mark.ros
def test_heartbeats_come_on_steady_time_without_a_sim_clock(ros):
    node = ros.make_node("beating", parameter_overrides=[Parameter("use_sim_time", value=True)])
    NodeHealth(node, period_s=0.2)  # no /clock in this domain: the node's clock stands at 0
    probe = ros.make_node("probe")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    msgs = diags.wait_for(4, timeout_s=30.0)
    values = [{kv.key: kv.value for kv in m.status[0].values} for m in msgs]
    beats = [int(v["heartbeat"]) for v in values]
    assert beats == sorted(beats) and len(set(beats)) == len(beats) and beats[0] >= 1
    assert all(float(v["stamp_s"]) == 0.0 for v in values)  # the node's own (sim) clock
    assert {m.status[0].name for m in msgs} == {"/beating"}
