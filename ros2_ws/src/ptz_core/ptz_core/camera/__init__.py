"""The one PTZ camera model of ptz-network (shared by simulator, tracker and planner).

- ``model``: PtzCamera, pinhole projection with mounting pose, pan/tilt and zoom (Ilie & Welch 2012,
  Eq. 9-13) and the analytic measurement Jacobian (Eq. 14); frames and broadcasting in its docstring.
- ``distortion``: the plumb_bob lens distortion and its derivatives.
- ``rotation``: rotation matrices (REP-103) and the FloatArray alias.
- ``zoom``: how the focal length follows the zoom (``PtzCamera.zoom_model``: hfov, focal, table).
- ``batch``: several cameras projecting the same points at once (hot paths).
"""

from ptz_core.camera.batch import camera_origins, project_in_frustum_many, rotation_cached
from ptz_core.camera.model import MIN_DEPTH_M, PtzCamera, wrap_pi
from ptz_core.camera.rotation import (
    R_HEAD_OPTICAL,
    FloatArray,
    quaternion_xyzw,
    rot_x,
    rot_y,
    rot_z,
    rotation_from_quaternion,
    rotation_from_rodrigues,
    rotation_from_rpy,
)
from ptz_core.camera.zoom import ZOOM_MODELS

__all__ = [
    "MIN_DEPTH_M",
    "R_HEAD_OPTICAL",
    "ZOOM_MODELS",
    "FloatArray",
    "PtzCamera",
    "camera_origins",
    "project_in_frustum_many",
    "quaternion_xyzw",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_cached",
    "rotation_from_quaternion",
    "rotation_from_rodrigues",
    "rotation_from_rpy",
    "wrap_pi",
]
