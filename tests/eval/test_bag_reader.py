"""The bag reader builds the same RunLog fields from a rosbag2 bag as the runner logs in-process."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_bag import ptz_typestore
from ptz_eval import metrics
from ptz_eval.bag import read_bag

rclpy_serialization = pytest.importorskip("rclpy.serialization")


def _stamp(msg, t_s: float) -> None:
    msg.header.stamp.sec = int(t_s)
    msg.header.stamp.nanosec = round((t_s - int(t_s)) * 1e9)


def _write_bag(path, storage: str) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from ptz_msgs.msg import (
        Agency,
        CameraPlan,
        Detection,
        DetectionArray,
        GroundTruthArray,
        NetworkPlan,
        PlanStep,
        PtzState,
        TargetState,
        Track,
        TrackArray,
    )

    store = ptz_typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {
            "gt": w.add_connection("/ground_truth", "ptz_msgs/msg/GroundTruthArray", typestore=store),
            "tr": w.add_connection("/tracks", "ptz_msgs/msg/TrackArray", typestore=store),
            "pl": w.add_connection("/plan", "ptz_msgs/msg/NetworkPlan", typestore=store),
            "st": w.add_connection("/cam2/ptz/state", "ptz_msgs/msg/PtzState", typestore=store),
            "de": w.add_connection("/cam2/detections", "ptz_msgs/msg/DetectionArray", typestore=store),
        }

        def put(key, msg, t_s):
            _stamp(msg, t_s)
            # recorded in reverse stamp order on purpose: the reader orders by stamp
            w.write(conns[key], int((10.0 - t_s) * 1e9), rclpy_serialization.serialize_message(msg))

        for k in range(3):
            t = 0.5 * k
            gt = GroundTruthArray()
            for tid, x in (("A", 1.0), ("B", 5.0)):
                vis = ["cam2"] if tid == "A" else ["cam1", "cam2"]
                ts = TargetState(id=tid, height_m=1.8, visible_from=vis)
                ts.position.x, ts.position.z = x + t, 0.9
                ts.velocity.x = 1.0
                gt.targets.append(ts)
            put("gt", gt, t)
            tr = TrackArray()
            trk = Track(id="uuid-1", status=Track.STATUS_CONFIRMED, existence_probability=0.9,
                        ground_truth_id="A", covariance=list(np.eye(6).ravel() * (k + 1)))
            trk.position.x, trk.position.z = 1.0 + t + 0.2, 0.9
            tr.tracks.append(trk)
            put("tr", tr, t)
            st = PtzState(camera_id="cam2", mode=PtzState.MODE_DWELLING)
            st.current.pan_rad, st.current.zoom, st.current.hfov_rad = 0.1 * k, 2.0, 0.8
            put("st", st, t)
            de = DetectionArray(camera_id="cam2", frame_index=k)
            de.ptz.zoom, de.ptz.hfov_rad = 2.0, 0.8
            de.detections = [
                Detection(u_px=100.0, v_px=50.0, height_px=80.0, width_px=20.0, ground_truth_id="A"),
                Detection(u_px=10.0, v_px=5.0, height_px=30.0, width_px=9.0, ground_truth_id=""),
            ]
            put("de", de, t)
        pl = NetworkPlan(policy="ilie_welch_selective", metric=3.5,
                         search_mode_used=NetworkPlan.SEARCH_SELECTIVE, compute_time_s=0.25)
        ag = Agency(id="a0", member_track_ids=["uuid-1"], camera_ids=["cam2"], diameter_m=2.0)
        ag.centroid.x = 1.5
        pl.agencies.append(ag)
        step = PlanStep(agency_id="a0", purpose=PlanStep.PURPOSE_CAPTURE)
        step.setting.pan_rad, step.setting.zoom = 0.3, 4.0
        step.transition_start.sec, step.dwell_start.sec, step.dwell_end.sec = 1, 3, 9
        pl.plans.append(CameraPlan(camera_id="cam2", agency_id="a0", steps=[step]))
        put("pl", pl, 1.0)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_read_bag_fills_every_field(tmp_path, storage):
    bag = tmp_path / f"bag_{storage}"
    _write_bag(bag, storage)
    log = read_bag(bag, ["cam1", "cam2"], meta={"max_hfov_rad": [1.57, 1.57]})
    assert log.meta["reported_policy"] == "ilie_welch_selective"
    np.testing.assert_allclose(log.gt_t_s, [0.0, 0.5, 1.0])
    assert log.target_ids == ["A", "B"]
    np.testing.assert_allclose(log.gt_pos_m[log.gt_row == 2][:, 0], [2.0, 6.0])
    assert log.gt_visible.tolist()[:2] == [[False, True], [True, True]]
    np.testing.assert_allclose(log.trk_t_s, [0.0, 0.5, 1.0])
    assert log.track_ids == ["uuid-1"]
    assert log.trk_gt.tolist() == [0, 0, 0]
    np.testing.assert_allclose(log.trk_cov[2], 3 * np.eye(6))
    np.testing.assert_allclose(log.plan_t_s, [1.0])
    assert log.plan_metric.tolist() == [3.5] and log.plan_mode_used.tolist() == [1]
    assert log.ag_cameras.tolist() == [[False, True]] and log.ag_n_members.tolist() == [1]
    assert log.st_row.tolist() == [0] and log.st_cam.tolist() == [1] and log.st_zoom.tolist() == [4.0]
    assert [log.st_transition_start_s[0], log.st_dwell_start_s[0], log.st_dwell_end_s[0]] == [1.0, 3.0, 9.0]
    assert log.cs_cam.tolist() == [1, 1, 1]
    np.testing.assert_allclose(log.cs_pan_rad, [0.0, 0.1, 0.2])
    assert log.fr_n.tolist() == [2, 2, 2]
    assert log.det_gt.tolist() == [0, -1] * 3
    np.testing.assert_allclose(log.det_height_px, [80.0, 30.0] * 3)
    # metrics run on it: track 0.2 m from A every time, B never tracked
    m = metrics.mot_metrics(log, metrics.EvalParams(eval_period_s=0.5))
    assert (m["num_matches"], m["fn"], m["fp"]) == (3, 3, 0)
    assert m["motp_m"] == pytest.approx(0.2)


def test_cli_scores_a_bag(tmp_path):
    import json

    from ptz_eval import cli

    bag = tmp_path / "bag"
    _write_bag(bag, "mcap")
    out = tmp_path / "out"
    assert cli.main(["--scenario", "exercise", "--bag", f"graph={bag}", "--time-offset", "0",
                     "--out", str(out), "--eval-period", "0.5", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    row = summary["policies"]["graph"]
    assert (row["num_matches"], row["fn"], row["fp"]) == (3, 3, 0)
    assert row["reported_metric_mean"] == pytest.approx(3.5)
    assert (out / "runs" / "graph.npz").exists() and (out / "report.md").exists()
    # only [0.4, 1.0] s: ground truth at 0.5 and 1.0
    assert cli.main(["--scenario", "exercise", "--bag", f"graph={bag}", "--time-offset", "0", "--window",
                     "0.4,1.0", "--out", str(out), "--eval-period", "0.5", "--quiet"]) == 0
    row = json.loads((out / "summary.json").read_text())["policies"]["graph"]
    assert (row["num_objects"], row["num_matches"], row["fn"]) == (4, 2, 2)
    assert cli.main(["--bag", str(bag), "--window", "bad", "--out", str(out), "--quiet"]) == 2


def test_read_bag_reads_one_networks_namespace(tmp_path):
    """A bag holding two namespaced networks: the recorded namespace's (custom_data) by default, another
    on request; diagnostics names relative to it, as for a network at the root."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from ptz_bag import SplitBagWriter, TypeCatalog
    from ptz_eval.bag import read_diagnostics
    from ptz_msgs.msg import Track, TrackArray

    w = SplitBagWriter(tmp_path / "two", custom_data={"namespace": "/a"})
    catalog = TypeCatalog()
    for ns in ("/a", "/b"):
        for topic, msgtype in (("tracks", "ptz_msgs/msg/TrackArray"),
                               ("diagnostics", "diagnostic_msgs/msg/DiagnosticArray")):
            w.add_topic(f"{ns}/{topic}", msgtype, *catalog.definition(msgtype), [])
        tr = TrackArray(tracks=[Track(id=f"track{ns[1:]}", covariance=list(np.eye(6).ravel()))])
        _stamp(tr, 1.0)
        w.write(f"{ns}/tracks", 1000, rclpy_serialization.serialize_message(tr))
        diag = DiagnosticArray(status=[DiagnosticStatus(name=f"{ns}/tracker", values=[
            KeyValue(key="count.frames", value=ns)])])
        w.write(f"{ns}/diagnostics", 1001, rclpy_serialization.serialize_message(diag))
    w.close()
    assert read_bag(tmp_path / "two").track_ids == ["tracka"]
    assert read_bag(tmp_path / "two", namespace="b").track_ids == ["trackb"]
    assert read_bag(tmp_path / "two", namespace="/").track_ids == ["tracka", "trackb"]  # every topic
    assert read_diagnostics(tmp_path / "two") == {"/tracker": {"count.frames": "/a"}}
    assert read_diagnostics(tmp_path / "two", namespace="/b") == {"/tracker": {"count.frames": "/b"}}
