"""RealSense framesets to deixis frames: intrinsics, extrinsics, depth and colour conversion.

Each frameset is converted once (:func:`frame_from_arrays`): depth in metres as
``z16 * depth_scale`` (the device's depth sensor scale; 0 stays 0), colour as (H, W, 3) uint8
RGB. :func:`unpaired_reason` says why a frameset's depth and colour are not a new pair of the
same instant. These functions take plain arrays and ``pyrealsense2``-like objects, so they run
without the SDK.

Example:
    >>> cam = Camera(Intrinsics(50, 50, 1.5, 1.5, 4, 4), depth_scale=0.001)
    >>> f = frame_from_arrays(np.full((4, 4), 2000, np.uint16), np.zeros((4, 4, 3), np.uint8), cam)
    >>> float(f.depth[1, 1])
    2.0
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from deixis.camera import Camera, Intrinsics
from deixis.errors import InputError
from deixis.frame import RGBDFrame

__all__ = [
    "COLOR_FORMATS",
    "FrameKey",
    "enum_name",
    "extrinsics_matrix",
    "frame_from_arrays",
    "intrinsics_from_realsense",
    "unpaired_reason",
]

log = logging.getLogger(__name__)

#: colour formats a recording may hold, and how each becomes RGB
COLOR_FORMATS = ("rgb8", "bgr8", "rgba8", "bgra8")


def enum_name(value: Any) -> str:
    """The member name of a ``pyrealsense2`` enum value (``format.z16`` -> ``"z16"``)."""
    return str(getattr(value, "name", str(value).rsplit(".", 1)[-1]))


def intrinsics_from_realsense(intr: Any) -> Intrinsics:
    """deixis :class:`Intrinsics` from a ``pyrealsense2.intrinsics``.

    ``brown_conrady`` coefficients are OpenCV's ``plumb_bob`` (k1, k2, p1, p2, k3). RealSense's
    other models (``inverse_brown_conrady``, ``modified_brown_conrady``, ``ftheta``,
    ``kannala_brandt4``) have no OpenCV equivalent: with all-zero coefficients (as most
    RealSense streams report) that loses nothing; otherwise a warning says the image is taken
    as undistorted.

    Args:
        intr: any object with ``fx, fy, ppx, ppy, width, height, coeffs, model``.

    Example:
        >>> from types import SimpleNamespace as NS
        >>> i = intrinsics_from_realsense(NS(fx=600.0, fy=600.0, ppx=319.5, ppy=239.5,
        ...     width=640, height=480, coeffs=[0.0] * 5, model="distortion.brown_conrady"))
        >>> i.fx, i.width, i.distortion
        (600.0, 640, ())
    """
    model = enum_name(intr.model)
    coeffs = tuple(float(c) for c in intr.coeffs)
    dist: tuple[float, ...] = ()
    if any(coeffs):
        if model == "brown_conrady":
            dist = coeffs
        else:
            log.warning(
                "RealSense distortion model %s (coefficients %s) has no OpenCV equivalent; "
                "the image is taken as undistorted", model, list(coeffs),
            )
    return Intrinsics(
        float(intr.fx), float(intr.fy), float(intr.ppx), float(intr.ppy),
        int(intr.width), int(intr.height), dist,
    )


def extrinsics_matrix(ext: Any) -> np.ndarray:
    """(4, 4) from a ``pyrealsense2.extrinsics`` (rotation stored column-major)."""
    out = np.eye(4)
    out[:3, :3] = np.asarray(ext.rotation, dtype=np.float64).reshape(3, 3).T
    out[:3, 3] = np.asarray(ext.translation, dtype=np.float64)
    return out


def frame_from_arrays(depth_z16: np.ndarray, color: np.ndarray, camera: Camera,
                      timestamp_s: float = 0.0, *, color_format: str = "rgb8",
                      frame_id: str = "") -> RGBDFrame:
    """Convert one RealSense depth and colour image to an :class:`RGBDFrame` (copies both).

    Args:
        depth_z16: (H, W) uint16 raw depth in units of ``camera.depth_scale`` metres; 0 = no
            reading (stays 0).
        color: (H, W, 3) or (H, W, 4) uint8 in ``color_format``.
        camera: the camera of the images (intrinsics (H, W), ``depth_scale``).
        timestamp_s: seconds.
        color_format: one of :data:`COLOR_FORMATS`.
        frame_id: optional name.

    Raises:
        InputError: a wrong dtype, shape or colour format (the message says which).

    Example:
        >>> cam = Camera(Intrinsics(50, 50, 1.5, 1.5, 4, 4), depth_scale=0.001)
        >>> f = frame_from_arrays(np.full((4, 4), 1000, np.uint16), np.zeros((4, 4, 3), np.uint8), cam)
        >>> float(f.depth[0, 0])
        1.0
    """
    depth_raw = np.asarray(depth_z16)
    if depth_raw.dtype != np.uint16 or depth_raw.ndim != 2:
        raise InputError(
            f"RealSense depth must be (H, W) uint16 (z16), got {depth_raw.shape} {depth_raw.dtype}"
        )
    if color_format not in COLOR_FORMATS:
        raise InputError(f"colour format must be one of {COLOR_FORMATS}, got {color_format!r}")
    img = np.asarray(color)
    channels = 4 if color_format.endswith("a8") else 3
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != channels:
        raise InputError(
            f"RealSense colour in {color_format} must be (H, W, {channels}) uint8, "
            f"got {img.shape} {img.dtype}"
        )
    rgb = img[..., 2::-1] if color_format.startswith("bgr") else img[..., :3]
    depth = depth_raw.astype(np.float32) * np.float32(camera.depth_scale)
    return RGBDFrame(np.array(rgb, dtype=np.uint8, order="C", copy=True), depth, camera,
                     timestamp_s, frame_id)


FrameKey = tuple[int, float]  # (frame number, timestamp in ms) of one frame


def unpaired_reason(keys: tuple[FrameKey, FrameKey], last: tuple[Any, Any],
                     max_skew_ms: float | None) -> str:
    """Why a frameset's (depth, colour) frames are not a new pair; empty when they are.

    Args:
        keys: (depth, colour) keys of the frameset.
        last: the keys of the last pair delivered ((None, None) before the first).
        max_skew_ms: the most the two timestamps may differ (None: not checked, e.g. when the
            frames run on different clocks).
    """
    if keys[0] == last[0] or keys[1] == last[1]:
        return "one of them was delivered already"
    skew = abs(keys[0][1] - keys[1][1])
    if max_skew_ms is not None and skew > max_skew_ms:
        return f"they are {skew:.1f} ms apart, more than half a frame ({max_skew_ms:.1f} ms)"
    return ""
