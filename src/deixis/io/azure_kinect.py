"""Azure Kinect factory calibration (``calibration.json``, as the k4a SDK stores it).

The file gives, per camera, Brown-Conrady parameters ``[cx, cy, fx, fy, k1..k6, codx, cody,
p2, p1]`` with the centre and focal lengths as fractions of the full sensor (1024 x 1024 depth,
4096 x 3072 colour) and ``Rt`` from the depth camera. :func:`load_azure_kinect_calibration`
turns it into deixis :class:`~deixis.camera.Intrinsics` for a depth and a colour *mode* (the
crop and scale of each mode, with the SDK's half-pixel convention) and a ``depth2color``
transform. Depth is z in millimetres.

Example:
    >>> cam = load_azure_kinect_calibration("calibration.json")  # doctest: +SKIP
    >>> cam.intrinsics.width, cam.color_intrinsics.width  # doctest: +SKIP
    (640, 1280)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from deixis.camera import Camera, Intrinsics
from deixis.errors import InputError
from deixis.io.structured import load_structured

__all__ = ["DEPTH_MODES", "COLOR_MODES", "load_azure_kinect_calibration", "mode_intrinsics"]

#: depth modes: (width, height, binning, sensor crop offset x, y) on the 1024 x 1024 sensor
DEPTH_MODES: dict[str, tuple[int, int, int]] = {
    "NFOV_UNBINNED": (640, 576, 1),
    "NFOV_2X2BINNED": (320, 288, 2),
    "WFOV_UNBINNED": (1024, 1024, 1),
    "WFOV_2X2BINNED": (512, 512, 2),
}
#: colour modes: (width, height) cut from the 4096 x 3072 sensor (16:9 modes crop rows)
COLOR_MODES: dict[str, tuple[int, int]] = {
    "720P": (1280, 720), "1080P": (1920, 1080), "1440P": (2560, 1440),
    "2160P": (3840, 2160), "1536P": (2048, 1536), "3072P": (4096, 3072),
}


def _camera_entry(data: dict[str, Any], purpose: str, where: str) -> dict[str, Any]:
    try:
        cams = data["CalibrationInformation"]["Cameras"]
    except (KeyError, TypeError):
        raise InputError(f"{where}: missing CalibrationInformation.Cameras") from None
    for c in cams:
        if not isinstance(c, dict):
            raise InputError(f"{where}: CalibrationInformation.Cameras entries must be objects, "
                             f"got {type(c).__name__}")
        if c.get("Purpose") == purpose:
            return c
    raise InputError(f"{where}: no camera with Purpose {purpose}")


def mode_intrinsics(entry: dict[str, Any], width: int, height: int, sensor_w: int,
                    sensor_h: int, where: str = "calibration") -> Intrinsics:
    """Intrinsics of one mode from a camera entry of ``calibration.json``."""
    try:
        m = [float(x) for x in entry["Intrinsics"]["ModelParameters"]]
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{where}: Intrinsics.ModelParameters must be a list of numbers") from None
    if len(m) < 14:
        raise InputError(f"{where}: expected 14 Brown-Conrady parameters, got {len(m)}")
    scale = width / sensor_w
    crop_y = (sensor_h * scale - height) / 2.0
    crop_x = (sensor_w * scale - width) / 2.0
    if sensor_w == sensor_h == 1024 and width < 1024 and abs(width / height - 640 / 576) < 1e-6:
        # narrow field of view: an unscaled (or binned) centre crop of the depth sensor
        binning = 1024 // 512 if width == 320 else 1
        scale = 1.0 / binning
        crop_x = (1024 / binning - width) / 2.0
        crop_y = (1024 / binning - height) / 2.0
    cx = m[0] * sensor_w * scale - crop_x - 0.5
    cy = m[1] * sensor_h * scale - crop_y - 0.5
    fx = m[2] * sensor_w * scale
    fy = m[3] * sensor_h * scale
    k1, k2, k3, k4, k5, k6 = m[4:10]
    p2, p1 = m[12], m[13]
    return Intrinsics(fx, fy, cx, cy, width, height, distortion=(k1, k2, p1, p2, k3, k4, k5, k6),
                      distortion_model="rational_polynomial")


def load_azure_kinect_calibration(path: str | Path, depth_mode: str = "NFOV_UNBINNED",
                                  color_mode: str = "720P") -> Camera:
    """A :class:`Camera` for the depth sensor, with the colour sensor and ``depth2color``.

    Args:
        path: ``calibration.json`` (as extracted from a recording or the device).
        depth_mode: one of :data:`DEPTH_MODES`.
        color_mode: one of :data:`COLOR_MODES`.
    """
    p = Path(path)
    data = load_structured(p, "calibration file", fmt="json")
    if depth_mode not in DEPTH_MODES:
        raise InputError(f"depth_mode must be one of {sorted(DEPTH_MODES)}, got {depth_mode!r}")
    if color_mode not in COLOR_MODES:
        raise InputError(f"color_mode must be one of {sorted(COLOR_MODES)}, got {color_mode!r}")
    where = f"calibration file {p}"
    dcam = _camera_entry(data, "CALIBRATION_CameraPurposeDepth", where)
    ccam = _camera_entry(data, "CALIBRATION_CameraPurposePhotoVideo", where)
    dw, dh, _ = DEPTH_MODES[depth_mode]
    cw, ch = COLOR_MODES[color_mode]
    d_intr = mode_intrinsics(dcam, dw, dh, int(dcam.get("SensorWidth", 1024)),
                             int(dcam.get("SensorHeight", 1024)), where)
    c_intr = mode_intrinsics(ccam, cw, ch, int(ccam.get("SensorWidth", 4096)),
                             int(ccam.get("SensorHeight", 3072)), where)

    def rt(entry: dict[str, Any]) -> np.ndarray:
        try:
            r = np.asarray(entry["Rt"]["Rotation"], float).reshape(3, 3)
            t = np.asarray(entry["Rt"]["Translation"], float).reshape(3)
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{where}: camera Rt must have 9 rotation and 3 translation numbers") from None
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r, t
        return m

    depth2color = rt(ccam) @ np.linalg.inv(rt(dcam))
    return Camera(d_intr, depth_scale=0.001, depth_encoding="z", color_intrinsics=c_intr,
                  depth2color=depth2color)
