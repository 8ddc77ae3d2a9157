"""Acceptance (issue 14, item 1): in a simulated graph TF gives each camera's optical frame, and a
ground-truth person projected through the received TF chain and the driver's camera_info lands within
1 px of where the camera model (ptz_core.camera.PtzCamera.project) puts it for the state's setting.

The graph: world and one driver per camera (in process, namespaced as the orchestrator runs them) and
camera_tf_node (its installed executable). The test keeps its own tiny TF buffer: /tf_static for
map -> <cam>_mount, /tf by (child frame, stamp); it composes map -> <cam>_optical at a state's stamp
with scipy's quaternions (not ptz_core.frames) and projects with cv2.projectPoints using that stamp's
camera_info K and plumb_bob D. The cameras have tilted, rolled mounts and lens distortion, and they
move and zoom during the test, so every part of the chain and of camera_info counts.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo
from tf2_msgs.msg import TFMessage

from ptz_common.conversions import stamp_to_ns
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import GroundTruthArray, PtzCommand, PtzState
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_sim.world_node import WorldNode
from ptz_testing import REPO_ROOT

pytestmark = pytest.mark.ros

HALLWAY = REPO_ROOT / "ros2_ws/src/ptz_core/ptz_core/scenarios/hallway.yaml"
# (roll, pitch, yaw) of each mount, deg, and each lens's plumb_bob k1 k2 p1 p2 k3
MOUNTS = {"cam1": [4.0, 12.0, 31.0], "cam2": [-6.0, 20.0, 149.0], "cam3": [3.0, 8.0, -150.0],
          "cam4": [-2.0, 15.0, -30.0]}
DISTORTION = [-0.21, 0.05, 0.0012, -0.0008, -0.004]
ZOOM = 2.5
MIN_PER_CAMERA = 15  # state stamps per camera with a person in view and the zoom away from 1


def scenario_file(tmp_path) -> str:
    doc = yaml.safe_load(HALLWAY.read_text())
    for cam in doc["cameras"]:
        del cam["mount_yaw_toward_m"]
        cam["mount_rpy_deg"] = MOUNTS[cam["id"]]
        cam["distortion"] = DISTORTION
    path = tmp_path / "hallway_tilted.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


class TinyTfBuffer:
    """Static transforms by child frame; dynamic ones by (child frame, stamp ns)."""

    def __init__(self, static_msgs: list[TFMessage], dynamic_msgs: list[TFMessage]) -> None:
        self.static = {t.child_frame_id: t for m in static_msgs for t in m.transforms}
        self.dynamic = {(t.child_frame_id, stamp_to_ns(t.header.stamp)): t for m in dynamic_msgs
                        for t in m.transforms}

    def _at(self, child: str, stamp_ns: int):
        return self.static.get(child) or self.dynamic.get((child, stamp_ns))

    def pose_in_map(self, frame: str, stamp_ns: int) -> tuple[np.ndarray, np.ndarray] | None:
        """(R, t): p_map = R @ p_frame + t, walking parents up to map; None if a link is missing."""
        R, t = np.eye(3), np.zeros(3)
        while frame != "map":
            tf = self._at(frame, stamp_ns)
            if tf is None:
                return None
            q, v = tf.transform.rotation, tf.transform.translation
            Ri = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
            R, t = Ri @ R, Ri @ t + np.array([v.x, v.y, v.z])
            frame = tf.header.frame_id
        return R, t


def test_tf_and_camera_info_project_ground_truth_where_the_camera_model_does(ros, tmp_path):
    path = scenario_file(tmp_path)
    sc = load_scenario(path)
    cams = {c.id: c.model for c in sc.cameras}
    ros.add_node(WorldNode(context=ros.context, parameter_overrides=[
        Parameter("scenario", value=path), Parameter("ground_truth_rate_hz", value=20.0),
        Parameter("loop", value=True)]))
    for cid in cams:  # frames (detections) are not needed here: few of them
        ros.add_node(CameraDriverNode(context=ros.context, namespace=f"/{cid}", parameter_overrides=[
            Parameter("scenario", value=path), Parameter("frame_rate_hz", value=1.0),
            Parameter("false_positives_per_frame", value=0.0)]))
    ros.launch("ptz_tf", "camera_tf_node", params={"scenario": path})
    probe = ros.make_node("probe")
    static = ros.collect(probe, TFMessage, "/tf_static",
                         qos=QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    tf = ros.collect(probe, TFMessage, "/tf", qos=1000)
    truth = ros.collect(probe, GroundTruthArray, "/ground_truth", qos=100)
    states = {cid: ros.collect(probe, PtzState, f"/{cid}/ptz/state", qos=100) for cid in cams}
    infos = {cid: ros.collect(probe, CameraInfo, f"/{cid}/camera_info", qos=100) for cid in cams}
    cmd_pubs = {cid: probe.create_publisher(PtzCommand, f"/{cid}/ptz/command", 10) for cid in cams}
    static.wait_for(1, timeout_s=30)
    for pub in cmd_pubs.values():
        ros.wait_for_subscribers(pub, timeout_s=30)
    gt = truth.wait_for(1, timeout_s=30, predicate=lambda m: len(m.targets) == 2)[0]
    people = np.array([[t.position.x, t.position.y, t.position.z] for t in gt.targets])
    for cid, cam in cams.items():  # each camera zooms onto the pair of people
        pan, tilt = cam.look_at(people.mean(axis=0))
        cmd = PtzCommand(camera_id=cid)
        cmd.goal.pan_rad, cmd.goal.tilt_rad, cmd.goal.zoom = float(pan), float(tilt), ZOOM
        cmd_pubs[cid].publish(cmd)

    checked: dict[str, int] = {}

    def enough() -> bool:
        checked.clear()
        checked.update(compare(cams, static.messages, list(tf.messages), truth.messages, states, infos))
        return all(checked.get(cid, 0) >= MIN_PER_CAMERA for cid in cams)

    ros.wait_until(enough, 60, f"{MIN_PER_CAMERA} compared stamps per camera (so far {checked})", poll_s=0.5)
    print(f"compared stamps per camera {checked}; largest miss {WORST_PX[0]:.2e} px")


def compare(cams, static_msgs, tf_msgs, truth_msgs, states, infos) -> dict[str, int]:
    """Per camera, the number of state stamps (zoom away from 1) at which every person in view
    projects through TF + camera_info within 1 px of PtzCamera.project; asserts on a larger miss."""
    buf = TinyTfBuffer(static_msgs, tf_msgs)
    gt = sorted(list(truth_msgs), key=lambda m: stamp_to_ns(m.header.stamp))
    gt_ns = np.array([stamp_to_ns(m.header.stamp) for m in gt])
    out: dict[str, int] = {}
    for cid, cam in cams.items():
        info_at = {stamp_to_ns(m.header.stamp): m for m in list(infos[cid].messages)}
        for st in list(states[cid].messages):
            s_ns = stamp_to_ns(st.header.stamp)
            info = info_at.get(s_ns)
            pose = buf.pose_in_map(cam.optical_frame, s_ns)
            if info is None or pose is None or not len(gt) or st.current.zoom < 1.2:
                continue
            assert info.header.frame_id == cam.optical_frame  # camera_info is in TF's optical frame
            R_map_opt, t_map_opt = pose
            k = int(np.argmin(np.abs(gt_ns - s_ns)))  # any person position will do: it is one 3D point
            pts = np.array([[t.position.x, t.position.y, t.position.z] for t in gt[k].targets]).reshape(-1, 3)
            pan, tilt, zoom = st.current.pan_rad, st.current.tilt_rad, st.current.zoom
            uv_model, _, inside = cam.project_in_frustum(pts, pan, tilt, zoom)
            if not inside.any():
                continue
            rvec, _ = cv2.Rodrigues(R_map_opt.T)
            tvec = -R_map_opt.T @ t_map_opt
            K = np.array(info.k).reshape(3, 3)
            uv_tf, _ = cv2.projectPoints(pts[inside], rvec, tvec, K, np.array(info.d))
            err = np.linalg.norm(uv_tf.reshape(-1, 2) - uv_model[inside], axis=1)
            assert np.all(err < 1.0), f"{cid} at {s_ns} ns (pan {pan}, tilt {tilt}, zoom {zoom}): {err} px"
            out[cid] = out.get(cid, 0) + 1
            WORST_PX[0] = max(WORST_PX[0], float(err.max()))
    return out


WORST_PX = [0.0]  # the largest TF-vs-model miss seen, printed by the test
