"""Registering a depth image to the colour camera when the sensors are not the same.

RGB-D cameras whose depth and colour sensors sit apart (Azure Kinect, Kinect v2, RealSense
without hardware alignment) deliver depth in the depth sensor's geometry. deixis works on
registered frames: :func:`register_depth_to_color` back-projects every depth pixel (undistorting
with the depth lens model), moves the points into the colour sensor's frame with
``depth2color`` and splats them into the colour image with a z-buffer (the nearest surface
wins). Each depth pixel covers ``ceil(colour focal / depth focal)`` colour pixels so that
upsampling leaves no holes.

Example:
    >>> import numpy as np
    >>> from deixis.camera import Intrinsics
    >>> d = Intrinsics(500, 500, 319.5, 239.5, 640, 480)
    >>> out = register_depth_to_color(np.full((480, 640), 2.0, np.float32), d, d, np.eye(4))
    >>> float(out[240, 320])
    2.0
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from deixis.camera import (
    DEPTH_ENCODINGS,
    Camera,
    Intrinsics,
    check_transform,
    pixel_rays,
    project_points,
)
from deixis.errors import InputError

__all__ = ["register_depth_to_color", "register_to_color_camera", "registered_for", "unproject_pixels"]


def unproject_pixels(u: np.ndarray, v: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Normalised image coordinates (x', y') of pixels, undistorted with the lens model.

    Args:
        u, v: (N,) pixel columns and rows.
        intr: intrinsics (with distortion, if any).

    Returns:
        (N, 2) float64 normalised coordinates (z = 1 plane).
    """
    pix = np.stack([np.asarray(u, np.float64), np.asarray(v, np.float64)], axis=1)
    return pixel_rays(pix, intr)[:, :2]


@lru_cache(maxsize=8)
def _grid_rays(intr: Intrinsics) -> np.ndarray:
    """(H, W, 2) undistorted normalised coordinates of every pixel (cached per lens)."""
    v, u = np.mgrid[0 : intr.height, 0 : intr.width]
    xy = unproject_pixels(u.reshape(-1), v.reshape(-1), intr).reshape(intr.height, intr.width, 2)
    xy.setflags(write=False)
    return xy


def register_depth_to_color(
    depth_m: np.ndarray,
    depth_intr: Intrinsics,
    color_intr: Intrinsics,
    depth2color: np.ndarray,
    *,
    encoding: str = "z",
) -> np.ndarray:
    """Depth in the colour camera's geometry: (Hc, Wc) float32 z metres, 0 = no reading.

    Args:
        depth_m: (Hd, Wd) depth in metres from the depth sensor.
        depth_intr: the depth sensor's intrinsics (distortion is undone).
        color_intr: the colour sensor's intrinsics (distortion is applied).
        depth2color: (4, 4) transform from the depth sensor frame to the colour sensor frame.
        encoding: ``"z"`` or ``"range"`` for ``depth_m``.
    """
    d = np.asarray(depth_m, dtype=np.float32)
    if d.shape != depth_intr.shape:
        raise InputError(f"depth must be (H, W) = {depth_intr.shape} like the depth camera, got {d.shape}")
    if encoding not in DEPTH_ENCODINGS:
        raise InputError(f"encoding must be one of {DEPTH_ENCODINGS}, got {encoding!r}")
    t = check_transform("depth2color", depth2color, "registration")
    rows, cols = np.nonzero(np.isfinite(d) & (d > 0))
    out = np.zeros(color_intr.shape, np.float32)
    if rows.size == 0:
        return out
    xy = _grid_rays(depth_intr)[rows, cols]
    val = d[rows, cols].astype(np.float64)
    z = val / np.sqrt(xy[:, 0] ** 2 + xy[:, 1] ** 2 + 1.0) if encoding == "range" else val
    pts = np.column_stack([xy * z[:, None], z])
    pc = pts @ t[:3, :3].T + t[:3, 3]
    uv = project_points(pc, color_intr)
    ok = np.isfinite(uv[:, 0]) & (pc[:, 2] > 0)
    uv, zc = uv[ok], pc[ok, 2].astype(np.float32)
    k = max(1, math.ceil(color_intr.fx / depth_intr.fx))
    base_u = np.floor(uv[:, 0] - (k - 1) / 2.0 + 0.5).astype(np.int64)
    base_v = np.floor(uv[:, 1] - (k - 1) / 2.0 + 0.5).astype(np.int64)
    zbuf = np.full(color_intr.height * color_intr.width, np.inf, np.float32)
    for du in range(k):
        for dv in range(k):
            uu, vv = base_u + du, base_v + dv
            inside = (uu >= 0) & (uu < color_intr.width) & (vv >= 0) & (vv < color_intr.height)
            np.minimum.at(zbuf, vv[inside] * color_intr.width + uu[inside], zc[inside])
    zbuf[~np.isfinite(zbuf)] = 0.0
    return zbuf.reshape(color_intr.shape)


def register_to_color_camera(depth_m: np.ndarray, camera: Camera) -> tuple[np.ndarray, Camera]:
    """Depth of an unregistered ``camera`` in its colour image, and the camera it is then in.

    Args:
        depth_m: (Hd, Wd) float32 metres from the depth sensor (``camera.intrinsics``).
        camera: a camera with ``color_intrinsics`` and ``depth2color``; its ``cam2world`` is the
            depth sensor's.

    Returns:
        (Hc, Wc) float32 z metres in the colour image, and a :class:`Camera` of the colour
        sensor (z encoding, the same ``depth_scale``, ``cam2world`` of the colour sensor).
    """
    if camera.color_intrinsics is None or camera.depth2color is None:
        raise InputError("camera: registering depth to colour needs its color intrinsics and depth2color")
    d = register_depth_to_color(depth_m, camera.intrinsics, camera.color_intrinsics, camera.depth2color,
                                encoding=camera.depth_encoding)
    cam = Camera(camera.color_intrinsics, depth_scale=camera.depth_scale, depth_encoding="z",
                 cam2world=camera.cam2world @ np.linalg.inv(camera.depth2color))
    return d, cam


def registered_for(color_shape: tuple[int, ...], depth_m: np.ndarray, camera: Camera) -> tuple[np.ndarray, Camera]:
    """Depth and camera for a colour image of ``color_shape``: registered to colour when the
    camera is an unregistered one (``color_intrinsics`` and ``depth2color``) and the images have
    its two sensors' sizes; unchanged otherwise (a registered frame, or sizes that
    :class:`~deixis.frame.RGBDFrame` then refuses with its own message)."""
    hw = tuple(color_shape[:2])
    if (depth_m.shape != hw and camera.color_intrinsics is not None and camera.depth2color is not None
            and depth_m.shape == camera.intrinsics.shape and hw == camera.color_intrinsics.shape):
        return register_to_color_camera(depth_m, camera)
    return depth_m, camera
