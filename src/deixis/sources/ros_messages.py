"""Decoding of ROS image and camera messages (pure functions on deserialized messages).

Colour comes from ``sensor_msgs/Image`` (``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``, ``mono8``) or
``sensor_msgs/CompressedImage`` (JPEG/PNG); depth from ``sensor_msgs/Image`` ``16UC1`` (raw units
times ``depth_scale``) or ``32FC1`` (metres; NaN, inf and negative values become 0); intrinsics
from ``sensor_msgs/CameraInfo``. Header stamps are read from the serialized bytes, so pairing
colour and depth by time decodes no image.

Example:
    >>> match_nearest(np.array([0, 100, 200]), np.array([95, 160, 900]), 50).tolist()
    [1, 2, -1]
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from deixis.errors import InputError
from deixis.io.images import check_depth_range, depth_to_metres

__all__ = [
    "CAMERA_INFO",
    "COLOR_ENCODINGS",
    "COMPRESSED",
    "DEPTH_ENCODINGS",
    "IMAGE",
    "camera_info_dict",
    "color_from_msg",
    "depth_from_msg",
    "header_stamp_ns",
    "image_array",
    "match_nearest",
]

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_LAYOUT = {  # encoding -> (channels, dtype)
    "rgb8": (3, "u1"), "bgr8": (3, "u1"), "rgba8": (4, "u1"), "bgra8": (4, "u1"),
    "mono8": (1, "u1"), "16UC1": (1, "u2"), "mono16": (1, "u2"), "32FC1": (1, "f4"),
}


def header_stamp_ns(raw: bytes | memoryview, ros2: bool) -> int | None:
    """The ``header.stamp`` of a serialized Image/CompressedImage without deserializing it.

    Both types start with a Header: ROS 1 ``seq, secs, nsecs`` (little endian), ROS 2 CDR a
    4-byte encapsulation header (byte 1: 1 = little, 0 = big endian) then ``sec, nanosec``.
    """
    if len(raw) < 12:
        return None
    if ros2:
        order = "<" if raw[1] == 1 else ">"
        sec, nsec = struct.unpack_from(order + "iI", raw, 4)
    else:
        sec, nsec = struct.unpack_from("<II", raw, 4)
    return int(sec) * 1_000_000_000 + int(nsec)


def image_array(msg: Any) -> np.ndarray:
    """The pixels of a ``sensor_msgs/Image`` as (H, W) or (H, W, C), native byte order."""
    enc = str(msg.encoding)
    if enc not in _LAYOUT:
        raise InputError(f"image encoding {enc!r} is not supported; expected one of {list(_LAYOUT)}")
    channels, kind = _LAYOUT[enc]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    dt = np.dtype(kind).newbyteorder(">" if msg.is_bigendian else "<")
    row = w * channels * dt.itemsize
    if h <= 0 or w <= 0:
        raise InputError(f"image is empty ({h} x {w})")
    if step < row:
        raise InputError(f"image step {step} is less than width * channels * bytes = {row}")
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    if data.size != h * step:
        raise InputError(f"image data has {data.size} bytes, expected height * step = {h * step}")
    rows = np.ascontiguousarray(data.reshape(h, step)[:, :row])
    arr = rows.view(dt).reshape((h, w, channels) if channels > 1 else (h, w))
    return arr.astype(dt.newbyteorder("="), copy=False)


def color_from_msg(msg: Any, msgtype: str) -> np.ndarray:
    """(H, W, 3) uint8 RGB from an Image or CompressedImage message."""
    if msgtype == COMPRESSED:
        import cv2

        buf = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR) if buf.size else None
        if img is None:
            raise InputError(
                f"CompressedImage (format {msg.format!r}, {buf.size} bytes) could not be decoded "
                f"as JPEG or PNG"
            )
        return np.ascontiguousarray(img[..., ::-1])  # OpenCV decodes to BGR
    enc = str(msg.encoding)
    if enc not in COLOR_ENCODINGS:
        raise InputError(f"colour encoding {enc!r} is not supported; expected one of {list(COLOR_ENCODINGS)}")
    arr = image_array(msg)
    if enc == "mono8":
        return np.repeat(arr[..., None], 3, axis=2)
    rgb = {"rgb8": arr, "bgr8": arr[..., ::-1], "rgba8": arr[..., :3], "bgra8": arr[..., 2::-1]}[enc]
    return np.ascontiguousarray(rgb)


def depth_from_msg(msg: Any, depth_scale: float) -> np.ndarray:
    """(H, W) float32 metres (0 = no reading) from a 16UC1 / 32FC1 Image message."""
    enc = str(msg.encoding)
    if enc not in DEPTH_ENCODINGS:
        raise InputError(
            f"depth encoding {enc!r} is not supported; expected 16UC1 (raw units x depth_scale) "
            f"or 32FC1 (metres)"
        )
    arr = image_array(msg)
    how = "32FC1, read as metres" if enc == "32FC1" else f"{enc} raw units x depth_scale {depth_scale:g}"
    return check_depth_range(depth_to_metres(arr, 1.0 if enc == "32FC1" else depth_scale), "depth image", how)


def camera_info_dict(msg: Any) -> dict[str, Any]:
    """The mapping :func:`camera_from_camera_info` reads (ROS 1 spells K/D, ROS 2 k/d)."""
    out: dict[str, Any] = {"width": int(msg.width), "height": int(msg.height),
                           "distortion_model": str(msg.distortion_model)}
    for key in ("k", "d"):
        value = getattr(msg, key, None)
        value = getattr(msg, key.upper()) if value is None else value
        out[key] = [float(v) for v in np.asarray(value, dtype=np.float64).reshape(-1)]
    return out


def match_nearest(color_ns: np.ndarray, depth_ns: np.ndarray, max_skew_ns: int) -> np.ndarray:
    """For every depth stamp, the index of the nearest colour stamp within the skew, or -1.

    Example:
        >>> match_nearest(np.array([0, 100, 200]), np.array([95, 160, 900]), 50).tolist()
        [1, 2, -1]
    """
    if color_ns.size == 0 or depth_ns.size == 0:
        return np.full(depth_ns.shape, -1, dtype=np.int64)
    order = np.argsort(color_ns, kind="stable")
    c = color_ns[order]
    j = np.searchsorted(c, depth_ns)
    lo = np.clip(j - 1, 0, c.size - 1)
    hi = np.clip(j, 0, c.size - 1)
    pick = np.where(np.abs(depth_ns - c[lo]) <= np.abs(c[hi] - depth_ns), lo, hi)
    return np.where(np.abs(c[pick] - depth_ns) <= max_skew_ns, order[pick], -1)
