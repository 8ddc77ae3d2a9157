"""Topic-level tests of the world node and the camera driver node (acceptance 2 and 5, bad input)."""

from __future__ import annotations

import contextlib
import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, NavSatFix

from ptz_common.conversions import s_to_stamp, stamp_to_s
from ptz_core import geodesy
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import DetectionArray, GroundTruthArray, PtzCommand, PtzState
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_sim.world_node import WorldNode

pytestmark = pytest.mark.ros


@contextlib.contextmanager
def launched(ros, *args, **kwargs):
    """ros.launch, stopped by the test itself (the harness's teardown trips over a closed log file)."""
    proc = ros.launch(*args, **kwargs)
    try:
        yield proc
    except BaseException:
        print(f"----- {proc.name} output -----\n{proc.output()}")
        raise
    finally:
        proc.stop()
        ros.processes.remove(proc)


def overrides(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def command(pan, tilt, zoom, camera_id="cam1", start_s=None, dwell_end_s=None):
    msg = PtzCommand(camera_id=camera_id)
    msg.goal.pan_rad, msg.goal.tilt_rad, msg.goal.zoom = float(pan), float(tilt), float(zoom)
    if start_s is not None:
        msg.step.transition_start = s_to_stamp(start_s)
    if dwell_end_s is not None:
        msg.step.dwell_end = s_to_stamp(dwell_end_s)
    return msg


def test_transition_time_and_no_detections_while_transitioning(ros):
    """The move lasts the slowest axis's distance / speed (within one state period)."""
    drv = ros.add_node(
        CameraDriverNode(
            context=ros.context,
            parameter_overrides=overrides(
                scenario="hallway", camera_id="cam1", state_rate_hz=20.0, false_positives_per_frame=0.0
            ),
        )
    )
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/cam1/ptz/state")
    frames = ros.collect(probe, DetectionArray, "/cam1/detections")
    pub = probe.create_publisher(PtzCommand, "/cam1/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    frames.wait_for(3, timeout_s=10)
    start_pan, start_tilt, start_zoom = drv.axes.goal_ptz
    goal = (start_pan + 1.2, start_tilt - 0.3, 2.0)
    cam = drv.cam
    expected = cam.transition_time_s([start_pan, start_tilt, start_zoom], goal)
    assert expected == pytest.approx(1.2 / cam.max_pan_speed_rad_s)  # pan is the slowest axis here
    t_start = time.time() + 0.4
    pub.publish(command(*goal, start_s=t_start, dwell_end_s=t_start + expected + 1.0))
    t_end = t_start + expected
    ros.wait_until(
        lambda: any(stamp_to_s(m.header.stamp) > t_end + 0.5 for m in states.messages),
        10,
        "states after the move",
    )
    period = 1.0 / 20.0
    recent = [m for m in states.messages if stamp_to_s(m.header.stamp) > t_start - 1]
    st = [(stamp_to_s(m.header.stamp), m.mode) for m in recent]
    moving = [t for t, mode in st if mode == PtzState.MODE_TRANSITIONING]
    assert moving, "no state reported the transition"
    # every state between start and end says transitioning, none outside (exact, whatever the load)
    assert all((mode == PtzState.MODE_TRANSITIONING) == (t_start <= t < t_end) for t, mode in st)
    # the states' time_to_goal_s predicts the end of the move: slowest axis's distance / speed
    for m in recent:
        if m.mode == PtzState.MODE_TRANSITIONING:
            assert stamp_to_s(m.header.stamp) + m.time_to_goal_s == pytest.approx(t_end, abs=1e-3)
    # and the reported transition ends within one state period (plus scheduling slack) of that
    first_after = min(t for t, mode in st if t > moving[-1])
    assert abs(moving[0] - t_start) <= period + 0.02
    assert abs(first_after - t_end) <= period + 0.02, first_after - t_end
    # dwelling after the move, at the goal
    final = [m for m in states.messages if stamp_to_s(m.header.stamp) > t_end + 0.2][-1]
    assert final.mode == PtzState.MODE_DWELLING
    np.testing.assert_allclose(
        [final.current.pan_rad, final.current.tilt_rad, final.current.zoom], goal, atol=1e-9
    )
    # frames before and after, none during the transition
    stamps = np.array([stamp_to_s(m.header.stamp) for m in frames.messages])
    assert np.any(stamps < t_start) and np.any(stamps > t_end)
    assert not np.any((stamps >= t_start) & (stamps < t_end))


def test_detections_at_predicted_pixel_with_world_running(ros):
    """World + one driver (a separate process, namespaced); a PTZ command aims at a target;
    its detections appear at the pixel predicted from ground truth within 3 sigma."""
    ros.add_node(
        WorldNode(
            context=ros.context,
            parameter_overrides=overrides(scenario="hallway", ground_truth_rate_hz=30.0, loop=True),
        )
    )
    with launched(
        ros,
        "ptz_sim",
        "camera_driver_node",
        params={"scenario": "hallway", "false_positives_per_frame": 0.0},
        ros_args=["-r", "__ns:=/cam1"],
    ):
        sc = load_scenario("hallway")
        cam = sc.camera("cam1").model
        probe = ros.make_node("probe")
        truth = ros.collect(probe, GroundTruthArray, "/ground_truth", qos=100)
        frames = ros.collect(probe, DetectionArray, "/cam1/detections", qos=100)
        pub = probe.create_publisher(PtzCommand, "/cam1/ptz/command", 10)
        ros.wait_for_subscribers(pub, timeout_s=20)
        # wait until H1 is a few metres from the camera (near it, its bearing changes fast)
        msgs = truth.wait_for(
            1,
            timeout_s=30,
            predicate=lambda m: any(t.id == "H1" and 3.0 < t.position.x < 6.0 for t in m.targets),
        )
        h1 = next(t for t in msgs[0].targets if t.id == "H1")
        # aim 1 s ahead at zoom 1.5 (the 90 deg camera sees 60 deg)
        p = np.array([h1.position.x, h1.position.y, h1.position.z]) + 1.0 * np.array(
            [h1.velocity.x, h1.velocity.y, 0]
        )
        pan, tilt = cam.look_at(p)
        states = ros.collect(probe, PtzState, "/cam1/ptz/state")

        def commanded():  # (re)send until the driver reports the new goal
            pub.publish(command(pan, tilt, 1.5))
            return any(m.goal.zoom == 1.5 for m in states.messages)

        ros.wait_until(commanded, 10, "the driver to take the command", poll_s=0.2)
        got = frames.wait_for(
            40,
            timeout_s=20,
            predicate=lambda m: m.ptz.zoom == 1.5 and any(d.ground_truth_id == "H1" for d in m.detections),
        )
        # the world fills visible_from from the driver's ptz/state
        truth.wait_for(
            1,
            timeout_s=5,
            predicate=lambda m: any(t.id == "H1" and "cam1" in t.visible_from for t in m.targets),
        )
        gt = sorted(truth.messages, key=lambda m: stamp_to_s(m.header.stamp))
        gt_t = np.array([stamp_to_s(m.header.stamp) for m in gt])
        z_scores = []
        for fr in got:
            t = stamp_to_s(fr.header.stamp)
            assert fr.ptz.zoom == pytest.approx(1.5) and fr.ptz.pan_rad == pytest.approx(pan)
            k = int(np.searchsorted(gt_t, t)) - 1
            if k < 0 or k + 1 >= len(gt):
                continue
            tg = next((x for x in gt[k].targets if x.id == "H1"), None)
            if tg is None:
                continue
            pos = np.array([tg.position.x, tg.position.y, tg.position.z])
            pos = pos + (t - gt_t[k]) * np.array([tg.velocity.x, tg.velocity.y, tg.velocity.z])
            uv_pred, _ = cam.project(pos[None], fr.ptz.pan_rad, fr.ptz.tilt_rad, fr.ptz.zoom)
            d = next(d for d in fr.detections if d.ground_truth_id == "H1")
            sigma = np.sqrt([d.covariance_px2[0], d.covariance_px2[3]])
            z_scores.append((np.array([d.u_px, d.v_px]) - uv_pred[0]) / sigma)
        zs = np.array(z_scores)
        z = np.abs(zs)
        assert len(z) >= 30
        # Gaussian errors: ~0.5 % of detections beyond 3 sigma on an axis; allow 5 %, and no bias
        assert np.mean(np.all(z <= 3.0, axis=1)) >= 0.95, z.max(axis=0)
        assert np.all(np.abs(zs.mean(axis=0)) < 0.6), zs.mean(axis=0)
        assert np.median(z) < 1.5  # really centred on the prediction, not merely somewhere in the image


def test_bad_commands_are_rejected_or_clipped_and_counted(ros):
    drv = ros.add_node(
        CameraDriverNode(
            context=ros.context, parameter_overrides=overrides(scenario="hallway", camera_id="cam2")
        )
    )
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/cam2/ptz/state")
    pub = probe.create_publisher(PtzCommand, "/cam2/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    pub.publish(command(np.nan, 0.0, 1.0, camera_id="cam2"))
    pub.publish(command(0.1, 0.0, 1.0, camera_id="cam9"))
    pub.publish(command(0.2, -3.0, 99.0, camera_id="cam2"))  # tilt and zoom beyond the limits
    ros.wait_until(
        lambda: {"non_finite_goal", "camera_id_mismatch", "out_of_limit"} <= set(drv.health.rejections),
        5,
        "the three rejections",
    )
    lim_t, lim_z = drv.cam.tilt_limits_rad[0], drv.cam.zoom_limits[1]
    ros.wait_until(
        lambda: (
            states.messages
            and states.messages[-1].goal.tilt_rad == pytest.approx(lim_t)
            and states.messages[-1].goal.zoom == pytest.approx(lim_z)
        ),
        5,
        "clipped goal in the state",
    )
    n = len(states.messages)
    ros.wait_until(lambda: len(states.messages) > n + 3, 5, "the driver keeps publishing")


def test_state_joint_states_and_camera_info_follow_zoom(ros):
    drv = ros.add_node(
        CameraDriverNode(
            context=ros.context,
            parameter_overrides=overrides(scenario="lab", camera_id="cam3", state_rate_hz=20.0),
        )
    )
    probe = ros.make_node("probe")
    info = ros.collect(probe, CameraInfo, "/cam3/camera_info")
    joints = ros.collect(probe, JointState, "/cam3/joint_states")
    states = ros.collect(probe, PtzState, "/cam3/ptz/state")
    pub = probe.create_publisher(PtzCommand, "/cam3/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    pub.publish(command(0.3, -1.0, 5.0, camera_id="cam3"))
    ros.wait_until(
        lambda: info.messages and info.messages[-1].k[0] == pytest.approx(drv.cam.focal_px(5.0)),
        5,
        "camera_info at zoom 5",
    )
    m = info.messages[-1]
    assert m.header.frame_id == "cam3_optical" and (m.width, m.height) == (704, 480)
    assert joints.wait_for(1)[-1].name == ["cam3_pan", "cam3_tilt", "cam3_zoom"]
    t0 = stamp_to_s(states.messages[0].header.stamp)
    states.wait_for(21)
    rate = 20 / (stamp_to_s(states.messages[20].header.stamp) - t0)
    assert rate >= 10.0


def test_unknown_camera_parameter_gives_fault_state_not_a_crash(ros):
    drv = ros.add_node(
        CameraDriverNode(
            context=ros.context, parameter_overrides=overrides(scenario="hallway", camera_id="nope")
        )
    )
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/nope/ptz/state")
    m = states.wait_for(2, timeout_s=10)[-1]
    assert m.mode == PtzState.MODE_FAULT and "nope" in m.fault_reason
    assert drv.health.rejections.get("bad_configuration") == 1


def test_world_gps_and_sim_clock(ros):
    ros.add_node(
        WorldNode(
            context=ros.context,
            parameter_overrides=overrides(scenario="lab", publish_clock=True, rate=5.0, clock_start_s=1000.0),
        )
    )
    probe = ros.make_node("probe")
    clock = ros.collect(probe, Clock, "/clock", qos=100)
    fixes = ros.collect(probe, NavSatFix, "/gps/gps_marine1/fix", qos=100)
    truth = ros.collect(probe, GroundTruthArray, "/ground_truth", qos=100)
    t_wall = time.monotonic()
    fixes.wait_for(4, timeout_s=10)  # 2 Hz sim = 10 Hz wall at rate 5
    c = clock.messages
    sim_span = stamp_to_s(c[-1].clock) - stamp_to_s(c[0].clock)
    assert 3.5 < sim_span / (time.monotonic() - t_wall) < 5.5
    assert stamp_to_s(c[0].clock) >= 1000.0
    sc = load_scenario("lab")
    for f in fixes.messages:
        assert f.header.frame_id == "gps_marine1"
        assert f.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        assert f.position_covariance[0] == pytest.approx(0.05**2)
        enu = geodesy.wgs84_to_enu(f.latitude, f.longitude, f.altitude, sc.datum)
        ids, pos, _ = sc.target_states(stamp_to_s(f.header.stamp) - 1000.0)
        assert np.linalg.norm(enu - pos[ids.index("marine1")]) < 0.5
    m = truth.wait_for(1)[-1]
    assert m.header.frame_id == "map" and len(m.targets) >= 4


def test_optional_rendered_view(ros):
    ros.add_node(
        CameraDriverNode(
            context=ros.context,
            parameter_overrides=overrides(
                scenario="exercise",
                camera_id="cam5",
                publish_image=True,
                image_rate_hz=10.0,
                image_scale=0.25,
            ),
        )
    )
    probe = ros.make_node("probe")
    images = ros.collect(probe, Image, "/cam5/preview/image")
    infos = ros.collect(probe, CameraInfo, "/cam5/preview/camera_info")
    full = ros.collect(probe, CameraInfo, "/cam5/camera_info")
    m = images.wait_for(1, timeout_s=10)[0]
    assert (m.width, m.height, m.encoding) == (320, 180, "bgr8") and len(m.data) == 320 * 180 * 3
    assert np.frombuffer(bytes(m.data), np.uint8).std() > 5  # something is drawn
    # the preview's camera_info describes the preview: its size, the intrinsics scaled, the same stamp
    ros.wait_until(lambda: any(i.header.stamp == m.header.stamp for i in infos.messages), 10, "preview info")
    info = next(i for i in infos.messages if i.header.stamp == m.header.stamp)
    ref = full.wait_for(1, timeout_s=10)[0]
    assert (info.width, info.height) == (m.width, m.height) and info.header.frame_id == m.header.frame_id
    k, k_full = np.reshape(info.k, (3, 3)), np.reshape(ref.k, (3, 3))
    assert np.allclose(k[:2], 0.25 * k_full[:2]) and list(info.d) == list(ref.d)


def test_graph_runs_faster_than_real_time_on_the_sim_clock(ros):
    ros.add_node(
        WorldNode(
            context=ros.context,
            parameter_overrides=overrides(scenario="hallway", publish_clock=True, rate=4.0, loop=True),
        )
    )
    ros.add_node(
        CameraDriverNode(
            context=ros.context,
            parameter_overrides=overrides(
                scenario="hallway", camera_id="cam1", frame_rate_hz=10.0, use_sim_time=True
            ),
        )
    )
    probe = ros.make_node("probe")
    frames = ros.collect(probe, DetectionArray, "/cam1/detections", qos=100)
    frames.wait_for(2, timeout_s=15)
    w0, n0 = time.monotonic(), len(frames.messages)
    s0 = stamp_to_s(frames.messages[-1].header.stamp)
    frames.wait_for(n0 + 30, timeout_s=15)
    sim_span = stamp_to_s(frames.messages[-1].header.stamp) - s0
    wall = time.monotonic() - w0
    assert sim_span / wall > 2.5  # ~4x real time (timers on the sim clock)
    stamps = np.array([stamp_to_s(m.header.stamp) for m in frames.messages[n0:]])
    # stamped on the sim clock, in order; the 10 Hz frame timer runs in sim time (a loaded machine may skip
    # frames, so their spacing is not asserted: it is the speed-up above that matters)
    assert np.all(np.diff(stamps) > 0) and np.min(np.diff(stamps)) > 0.02


def test_goal_as_field_of_view_or_plan_step_setting(ros):
    drv = ros.add_node(
        CameraDriverNode(
            context=ros.context, parameter_overrides=overrides(scenario="hallway", camera_id="cam3")
        )
    )
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/cam3/ptz/state")
    pub = probe.create_publisher(PtzCommand, "/cam3/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    msg = command(0.1, -0.2, 0.0, camera_id="cam3")
    msg.goal.hfov_rad = np.radians(30.0)  # 90 / 30 -> zoom 3
    pub.publish(msg)
    ros.wait_until(
        lambda: states.messages and states.messages[-1].goal.zoom == pytest.approx(3.0), 5, "zoom 3"
    )
    msg = PtzCommand(camera_id="cam3")
    msg.step.setting.pan_rad, msg.step.setting.tilt_rad, msg.step.setting.zoom = 0.4, -0.5, 2.0
    pub.publish(msg)
    ros.wait_until(lambda: states.messages[-1].goal.pan_rad == pytest.approx(0.4), 5, "the step's setting")
    assert states.messages[-1].goal.hfov_rad == pytest.approx(np.radians(45.0))
    assert not drv.health.rejections


OCCLUSION_SCENARIO = """
name: occlusion_walk
duration_s: 8.0
extent_m: [-2, 25, -12, 12]
datum: [40.0, -75.0, 0.0]
cameras:
  - id: c1
    position_m: [0.0, 0.0, 3.0]
    frame_rate_hz: 30.0
    initial_ptz: {pan_deg: 0, tilt_deg: -5, zoom: 1.5}
    detection: {p_detect_max: 1.0, false_positives_per_frame: 0.0}
occluders:
  - {id: box, min_m: [9.0, -2.0, 0.0], max_m: [11.0, 2.0, 3.5]}
targets:
  - {id: p, height_m: 1.8, waypoints: [[0.5, 20.0, -10.0], [5.5, 20.0, 10.0]]}
"""


def test_target_behind_box_disappears_and_reappears_on_the_topics(ros, tmp_path):
    """Occlusion end to end: world + driver; the walker is hidden behind the box (|y| < ~4 m)."""
    path = tmp_path / "occ.yaml"
    path.write_text(OCCLUSION_SCENARIO)
    ros.add_node(WorldNode(context=ros.context, parameter_overrides=overrides(scenario=str(path))))
    ros.add_node(
        CameraDriverNode(
            context=ros.context, parameter_overrides=overrides(scenario=str(path), camera_id="c1")
        )
    )
    probe = ros.make_node("probe")
    truth = ros.collect(probe, GroundTruthArray, "/ground_truth", qos=200)
    frames = ros.collect(probe, DetectionArray, "/c1/detections", qos=300)
    truth.wait_for(1, timeout_s=10, predicate=lambda m: any(t.position.y > 7.0 for t in m.targets))
    gt = [(stamp_to_s(m.header.stamp), m.targets[0].position.y) for m in truth.messages if m.targets]
    gt_t, gt_y = np.array(gt).T
    seen = []
    for fr in frames.messages:
        t = stamp_to_s(fr.header.stamp)
        if gt_t[0] <= t <= gt_t[-1]:
            seen.append(
                (float(np.interp(t, gt_t, gt_y)), any(d.ground_truth_id == "p" for d in fr.detections))
            )
    ys = np.array([y for y, _ in seen])
    det = np.array([d for _, d in seen])
    assert len(seen) > 60
    assert not det[np.abs(ys) < 3.0].any()  # behind the box: never detected
    assert det[ys < -6.0].mean() > 0.9 and det[ys > 6.0].mean() > 0.9  # before and after: detected
