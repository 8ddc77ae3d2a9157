"""ptz_core.frames: a camera's TF chain map -> mount -> head -> optical is the camera model's extrinsics."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_core import frames
from ptz_core.camera import PtzCamera, rot_x, rot_y, rot_z, rotation_from_rpy
from ptz_core.scenario import load_scenario


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    yaw, pitch, roll = rng.uniform(-np.pi, np.pi, 3)
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def cameras(rng: np.random.Generator) -> list[PtzCamera]:
    out = [c.model for name in ("exercise", "lab", "hallway") for c in load_scenario(name).cameras]
    out += [PtzCamera(camera_id=f"r{k}", position_m=rng.uniform(-50, 50, 3),
                      R_map_mount=rotation_from_rpy(*rng.uniform(-np.pi, np.pi, 3))) for k in range(20)]
    return out


def test_the_composed_chain_is_the_camera_models_extrinsics():
    """R_cam_map / t_cam_map from the published quaternions and translations, to 1e-12."""
    rng = np.random.default_rng(0)
    for cam in cameras(rng):
        for pan, tilt in [(0.0, 0.0), (np.pi, -np.pi / 2), (-np.pi, 0.5), *rng.uniform(-3.2, 3.2, (10, 2))]:
            chain = frames.camera_transforms(cam, pan, tilt)
            R_map_optical, t_map_optical = frames.compose(chain)
            np.testing.assert_allclose(R_map_optical.T, cam.R_cam_map(pan, tilt), rtol=0, atol=1e-12)
            np.testing.assert_allclose(-R_map_optical.T @ t_map_optical, cam.t_cam_map(pan, tilt),
                                       rtol=0, atol=1e-12)
            # and a map point lands where the model puts it in the optical frame
            p = rng.uniform(-30, 30, 3)
            np.testing.assert_allclose(R_map_optical.T @ (p - t_map_optical), cam.to_camera(p, pan, tilt)[0],
                                       rtol=0, atol=1e-12)


def test_frame_names_and_the_tree():
    cam = load_scenario("exercise").cameras[0].model
    static, head, optical = frames.camera_transforms(cam, 0.3, -0.2)
    cid = cam.camera_id
    assert (static.parent, static.child) == ("map", f"{cid}_mount")
    assert (head.parent, head.child) == (f"{cid}_mount", f"{cid}_head")
    assert (optical.parent, optical.child) == (f"{cid}_head", f"{cid}_optical")
    assert optical.child == cam.optical_frame
    assert static.translation_m == pytest.approx(tuple(cam.position_m), abs=0)
    assert head.translation_m == optical.translation_m == (0.0, 0.0, 0.0)  # pan/tilt about the optical centre
    with pytest.raises(ValueError, match="broken chain"):
        frames.compose([static, optical])


def test_head_conventions_rep103():
    """Pan positive turns the view CCW seen from above; tilt positive looks up; optical z is the view."""
    cam = PtzCamera(camera_id="c", position_m=[0.0, 0.0, 5.0])
    R_head, _ = frames.head_transform(cam, np.pi / 2, 0.0).matrix()
    np.testing.assert_allclose(R_head @ [1, 0, 0], [0, 1, 0], atol=1e-15)  # x forward now looks along +y
    R_head, _ = frames.head_transform(cam, 0.0, 0.4).matrix()
    assert (R_head @ [1, 0, 0])[2] == pytest.approx(np.sin(0.4))  # looks up
    R_opt, _ = frames.optical_transform(cam).matrix()
    # columns: optical x (right), y (down), z (forward) in the head
    np.testing.assert_allclose(R_opt, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-15)


def test_setting_problem():
    assert frames.setting_problem(0.1, -0.2) is None
    assert "not finite" in frames.setting_problem(float("nan"), 0.0)
    assert "not finite" in frames.setting_problem(0.0, float("inf"))
