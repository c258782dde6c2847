"""The RealSense device side: the device check, the stream configuration and the stream profiles.

:func:`check_devices` says before anything starts that no camera (or none with the serial) is
connected; :func:`stream_config` asks for depth ``z16`` and colour ``rgb8`` at one mode, or
plays a recording once; :func:`stream_setup` reads what a started pipeline streams (formats,
intrinsics, depth scale, depth-to-colour extrinsics) into a :class:`StreamSetup`.

Example:
    >>> cfg = stream_config(rs, bag=None, serial=None, width=640, height=480, fps=30)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from deixis.errors import InputError, SourceError
from deixis.sources.realsense_frames import (
    COLOR_FORMATS,
    enum_name,
    extrinsics_matrix,
    intrinsics_from_realsense,
)

__all__ = ["StreamSetup", "check_devices", "stream_config", "stream_setup"]

log = logging.getLogger(__name__)


def check_devices(rs: Any, serial: str | None) -> None:
    """Raise :class:`SourceError` when no RealSense camera (or none with ``serial``) is connected."""
    devices = list(rs.context().query_devices())
    if not devices:
        raise SourceError(
            "no RealSense camera found (rs.context().query_devices() is empty); connect one "
            "or read a recording with bag=PATH"
        )
    if serial is not None:
        serials = [d.get_info(rs.camera_info.serial_number) for d in devices
                   if d.supports(rs.camera_info.serial_number)]
        if serial not in serials:
            raise SourceError(f"no RealSense camera with serial {serial!r}; connected: {serials}")


def stream_config(rs: Any, *, bag: Path | None, serial: str | None, width: int, height: int,
                  fps: int) -> Any:
    """An ``rs.config``: the recording played once, or depth z16 and colour rgb8 at one mode."""
    cfg = rs.config()
    if bag is not None:
        cfg.enable_device_from_file(str(bag), repeat_playback=False)
        return cfg
    if serial is not None:
        cfg.enable_device(serial)
    cfg.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
    cfg.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
    return cfg


@dataclass(frozen=True)
class StreamSetup:
    """What a started pipeline streams, as the source needs it.

    Attributes:
        intr_args: the :class:`~deixis.camera.Camera` arguments but ``depth_scale``
            (``intrinsics``; unaligned also ``color_intrinsics`` and ``depth2color``).
        device_scale: the depth sensor's metres per unit (None: read from the first frame).
        playback: the playback device of a recording (None live).
        align: an ``rs.align`` to colour, or None.
        max_skew_ms: the most a pair's depth and colour may lie apart (half the slower
            stream's frame period; None when a stream reports no rate).
    """

    intr_args: dict[str, Any]
    device_scale: float | None
    playback: Any
    align: Any
    max_skew_ms: float | None


def stream_setup(rs: Any, profile: Any, align_to_color: bool, where: str) -> StreamSetup:
    """Read a started pipeline's profile (see :class:`StreamSetup`).

    Raises:
        InputError: no depth or colour stream, a format other than z16 / :data:`COLOR_FORMATS`,
            or unaligned streams of different sizes.
        RuntimeError: from ``pyrealsense2`` when the profiles cannot be read.
    """
    streams = {enum_name(s.stream_type()): s for s in profile.get_streams()}
    if "depth" not in streams or "color" not in streams:
        raise InputError(f"{where} has streams {sorted(streams)}; expected depth and color")
    depth_p = streams["depth"].as_video_stream_profile()
    color_p = streams["color"].as_video_stream_profile()
    if enum_name(depth_p.format()) != "z16":
        raise InputError(f"{where}: depth format must be z16, got {enum_name(depth_p.format())}")
    fmt = enum_name(color_p.format())
    if fmt not in COLOR_FORMATS:
        raise InputError(f"{where}: colour format must be one of {COLOR_FORMATS}, got {fmt}")
    device = profile.get_device()
    playback = device.as_playback() if device.is_playback() else None
    try:
        device_scale: float | None = float(device.first_depth_sensor().get_depth_scale())
    except RuntimeError:
        device_scale = None  # taken from the first depth frame's units instead
    color_intr = intrinsics_from_realsense(color_p.get_intrinsics())
    align = None
    if align_to_color:
        align = rs.align(rs.stream.color)
        intr_args: dict[str, Any] = {"intrinsics": color_intr}
    else:
        depth_intr = intrinsics_from_realsense(depth_p.get_intrinsics())
        if depth_intr.shape != color_intr.shape:
            raise InputError(
                f"{where}: align_to_color=False needs depth and colour of one size, got "
                f"depth {depth_intr.width}x{depth_intr.height} and colour "
                f"{color_intr.width}x{color_intr.height}; use align_to_color=True"
            )
        intr_args = {
            "intrinsics": depth_intr, "color_intrinsics": color_intr,
            "depth2color": extrinsics_matrix(depth_p.get_extrinsics_to(color_p)),
        }
    slower_fps = min(depth_p.fps(), color_p.fps())
    log.info("%s: depth %s, colour %s %s, depth scale %s m, %s", where, depth_p, color_p, fmt,
             device_scale, "aligned to colour" if align_to_color else "not aligned")
    return StreamSetup(intr_args, device_scale, playback, align,
                       500.0 / slower_fps if slower_fps > 0 else None)
