"""plumb_bob lens distortion (k1 k2 p1 p2 k3, OpenCV's model) on normalised image coordinates.

``coeffs`` is the camera's ``distortion`` array [k1, k2, p1, p2, k3]; x, y are the undistorted
normalised coordinates (X / Z, Y / Z in the optical frame), of any shape.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ptz_core.camera.rotation import FloatArray


def distort(coeffs: FloatArray, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Distorted normalised coordinates (xd, yd): radial polynomial in r^2 plus tangential terms."""
    k1, k2, p1, p2, k3 = coeffs
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return xd, yd


def distortion_derivatives(
    coeffs: FloatArray, x: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(dxd/dx, dxd/dy, dyd/dy) of ``distort`` (dyd/dx equals dxd/dy): the chain-rule factor of the
    measurement Jacobian (2012 Eq. 14) with distortion."""
    k1, k2, p1, p2, k3 = coeffs
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
    dxd_dx = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x
    dxd_dy = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y
    dyd_dy = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x
    return dxd_dx, dxd_dy, dyd_dy


def on_monotonic_branch(coeffs: FloatArray, r2: FloatArray) -> NDArray[np.bool_]:
    """True where d(r * radial(r)) / dr > 0 at r^2 = ``r2``: the point lies before the first turning point
    of the radial polynomial (beyond it far off-axis points fold back into the image)."""
    k1, k2, _, _, k3 = coeffs
    return 1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + 7.0 * k3 * r2)) > 0.0
