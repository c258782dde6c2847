"""OpenCV's lens model, vectorised: radial (k1..k6), tangential (p1, p2) and thin-prism (s1..s4)
distortion of points in front of a camera, for up to 12 coefficients in OpenCV order.

:func:`deixis.camera.project_points` uses it instead of ``cv2.projectPoints`` (the same pixels to
1e-9 px, ``tests/test_camera.py``; 2-3x faster on a whole depth image, which registering an Azure
Kinect frame to colour projects); the tilted-sensor model (14 coefficients) stays OpenCV's.

Example:
    >>> import numpy as np
    >>> distorted_pixels(np.array([[0.0, 0.0, 2.0]]), 500.0, 500.0, 320.0, 240.0, (0.1, -0.02, 0.0, 0.0))
    array([[320., 240.]])
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["distorted_pixels"]


def distorted_pixels(q: np.ndarray, fx: float, fy: float, cx: float, cy: float,
                     distortion: Sequence[float]) -> np.ndarray:
    """(N, 2) pixels of (N, 3) camera-frame points with z > 0 through the lens ``distortion``
    (at most 12 coefficients, OpenCV order: k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4)."""
    if len(distortion) > 12:
        raise ValueError(f"distorted_pixels takes at most 12 coefficients, got {len(distortion)}")
    c = np.zeros(12)
    c[: len(distortion)] = distortion
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = c
    x, y = q[:, 0] / q[:, 2], q[:, 1] / q[:, 2]
    r2 = x * x + y * y
    r4 = r2 * r2
    r6 = r4 * r2
    radial = (1.0 + k1 * r2 + k2 * r4 + k3 * r6) / (1.0 + k4 * r2 + k5 * r4 + k6 * r6)
    xy2 = 2.0 * x * y
    xd = x * radial + p1 * xy2 + p2 * (r2 + 2.0 * x * x) + s1 * r2 + s2 * r4
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + p2 * xy2 + s3 * r2 + s4 * r4
    out: np.ndarray = np.stack([fx * xd + cx, fy * yd + cy], axis=1)
    return out
