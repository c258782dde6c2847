"""Intel RealSense cameras and their recordings as a frame source (extra ``realsense``).

**Live** (``bag=None``): a ``pyrealsense2`` pipeline streams depth ``z16`` and colour ``rgb8``
at ``width`` x ``height`` and ``fps``; with ``align_to_color`` (the default) ``rs.align`` maps
the depth into the colour image, so the frame's camera carries the colour stream's intrinsics.
The device list is checked before anything starts: without a camera the constructor raises
:class:`~deixis.errors.SourceError` and says how to read a recording instead. A frame that
does not arrive within ``timeout_ms`` (``wait_for_frames`` raising ``RuntimeError``, also what
an unplugged camera does) becomes an item with ``frame=None`` and an ``error``, so the pipeline
counts the drop; the source waits ``backoff_s``, doubling per miss in a row (capped at
:data:`BACKOFF_CAP_S`), restarts the pipeline from the second miss in a row on, and after
``max_retries`` retries in a row logs an error and ends the iteration. ``live=True``.

**Recordings** (``bag=PATH``): a RealSense file (ROS 1 ``.bag`` as the RealSense Viewer and
older SDKs write it, or the ROS 2 ``.db3`` that pyrealsense2 2.59 records) played once
(``repeat_playback=False``), as fast as it is read (``realtime=False``) or at the recorded
pace (``realtime=True``); the end of the file (no frameset within ``timeout_ms`` once the
playback has stopped) ends the iteration. A missing or unreadable file
is an :class:`~deixis.errors.InputError` naming the path. ``live=False`` and ``length=None``
(the number of frames is not known before reading them).

Either way each frameset is converted once (:func:`frame_from_arrays`, in
:mod:`deixis.sources.realsense_frames`; the device check, stream configuration and profiles are
in :mod:`deixis.sources.realsense_device`): depth in metres as ``z16 * depth_scale`` (the
device's depth sensor scale; 0 stays 0), colour as (H, W, 3) uint8 RGB, timestamp the
frameset's ``get_timestamp()`` in seconds. A frameset whose depth or colour
frame was already delivered (the pipeline fills a stream that has no new frame with its last
one), or whose two frames lie more than half a frame period apart, is skipped (and counted in
``skipped_framesets``), so every frame pairs new depth with colour of the same instant.

Example:
    >>> with RealSenseSource(bag="recording.bag") as src:  # doctest: +SKIP
    ...     for item in src:
    ...         print(item.index, item.timestamp, item.frame is not None)
"""


from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require
from deixis.camera import Camera
from deixis.errors import DeixisError, InputError, SourceError
from deixis.sources.base import FrameSource, SourceItem
from deixis.sources.realsense_device import check_devices, stream_config, stream_setup
from deixis.sources.realsense_frames import (
    COLOR_FORMATS,
    enum_name,
    frame_from_arrays,
    intrinsics_from_realsense,
    unpaired_reason,
)
from deixis.validation import non_negative_int, non_negative_number, positive_int

__all__ = [
    "BACKOFF_CAP_S",
    "COLOR_FORMATS",
    "RealSenseSource",
    "frame_from_arrays",
    "intrinsics_from_realsense",
]

log = logging.getLogger(__name__)

#: the longest wait between two retries, seconds (unless ``backoff_s`` itself is longer)
BACKOFF_CAP_S = 8.0

_sleep = time.sleep  # module attribute, so tests can record the back-off without waiting


def _backoff_delay(miss: int, backoff_s: float) -> float:
    """Seconds to wait after the ``miss``-th failure in a row (1-based)."""
    return min(backoff_s * 2.0 ** (miss - 1), max(backoff_s, BACKOFF_CAP_S))


class _EndOfRecording(Exception):
    """The recording has no more frames."""


class RealSenseSource(FrameSource):
    """A RealSense camera or recording (see the module docstring).

    Args:
        serial: the camera to use when several are connected (live only).
        bag: a RealSense recording to read instead of a camera (``.bag`` or ``.db3``).
        width, height, fps: the live streams' mode (recordings play as recorded).
        align_to_color: map depth into the colour image (``rs.align``); otherwise depth stays
            in the depth sensor's image and the camera carries ``color_intrinsics`` and
            ``depth2color`` (both streams must then have one size).
        timeout_ms: how long to wait for one frameset.
        max_retries: missed framesets in a row tolerated before the iteration ends.
        backoff_s: the wait after the first miss; it doubles per miss in a row.
        realtime: play a recording at its recorded pace (frames may then be dropped).
        _pipeline_factory: test hook: a callable returning a pipeline-like object (``start``,
            ``wait_for_frames``, ``try_wait_for_frames``, ``stop``); the device check is then
            skipped.

    Raises:
        SourceError: no camera is connected (or none with ``serial``), or it cannot stream
            the mode.
        InputError: a bad argument, or a recording that is missing or unreadable.
        MissingDependencyError: pyrealsense2 is not installed.

    Example:
        >>> src = RealSenseSource(width=848, height=480)  # doctest: +SKIP
        >>> item = next(iter(src))  # doctest: +SKIP
        >>> src.close()  # doctest: +SKIP
    """

    name = "realsense"

    def __init__(self, *, serial: str | None = None, bag: str | Path | None = None,
                 width: int = 640, height: int = 480, fps: int = 30,
                 align_to_color: bool = True, timeout_ms: int = 1000, max_retries: int = 5,
                 backoff_s: float = 0.5, realtime: bool = False,
                 _pipeline_factory: Callable[[], Any] | None = None) -> None:
        if serial is not None and bag is not None:
            raise InputError(
                f"give serial= (a camera) or bag= (a recording), not both; got serial={serial!r}, "
                f"bag={str(bag)!r}"
            )
        self.serial = None if serial is None else str(serial)
        self.bag = None if bag is None else Path(bag)
        self.width = positive_int("width", width)
        self.height = positive_int("height", height)
        self.fps = positive_int("fps", fps)
        self.timeout_ms = positive_int("timeout_ms", timeout_ms)
        self.max_retries = non_negative_int("max_retries", max_retries)
        self.backoff_s = non_negative_number("backoff_s", backoff_s, unit_name="seconds")
        self.align_to_color = bool(align_to_color)
        self.realtime = bool(realtime)
        self.live = self.bag is None
        if self.bag is not None:
            if not self.bag.exists():
                raise InputError(f"RealSense recording {self.bag} does not exist")
            if not self.bag.is_file():
                raise InputError(f"RealSense recording {self.bag} is not a file (expected .bag or .db3)")
        self._rs = require("pyrealsense2", "realsense")
        self._factory = _pipeline_factory
        self._pipe: Any = None
        self._playback: Any = None
        self._resumer: threading.Thread | None = None
        self._align: Any = None
        self._camera: Camera | None = None
        self._intr_args: dict[str, Any] = {}
        self._device_scale: float | None = None
        self._last_keys: tuple[Any, Any] = (None, None)
        self._last_ts = 0.0
        self._index = 0
        self._max_skew_ms: float | None = None
        #: framesets skipped: depth or colour delivered already, or the two too far apart
        self.skipped_framesets = 0
        self._open()

    # ---------------------------------------------------------------------------- opening

    def _where(self) -> str:
        if self.bag is not None:
            return f"RealSense recording {self.bag}"
        return f"RealSense camera {self.serial}" if self.serial else "RealSense camera"

    def _start_pipeline(self) -> tuple[Any, Any]:
        """A started pipeline and its active profile."""
        rs = self._rs
        cfg = stream_config(rs, bag=self.bag, serial=self.serial, width=self.width,
                            height=self.height, fps=self.fps)
        if self._factory is not None:
            pipe = self._factory()
            return pipe, pipe.start(cfg)
        if self.bag is None:
            check_devices(rs, self.serial)
        pipe = rs.pipeline()
        try:
            # resolving first gives the playback device: its pace is set before start, and it
            # stays paused until every sensor has started (else the first sensor's frames can
            # play before the other one listens, and the pipeline pairs them with stale ones)
            resolved = cfg.resolve(rs.pipeline_wrapper(pipe))
            playback = None
            if self.bag is not None:
                playback = resolved.get_device().as_playback()
                playback.set_real_time(self.realtime)
                playback.pause()
            profile = pipe.start(cfg)
            if playback is not None:
                # resume() can wait (up to 10 s) for frames to be taken from the pipeline, so
                # it runs beside the reading loop rather than before it
                self._resumer = threading.Thread(target=playback.resume, daemon=True,
                                                 name="deixis-realsense-resume")
                self._resumer.start()
            return pipe, profile
        except RuntimeError as exc:
            if self.bag is not None:
                raise InputError(f"cannot read RealSense recording {self.bag}: {exc}") from None
            raise SourceError(
                f"{self._where()} cannot stream depth z16 and colour rgb8 at "
                f"{self.width}x{self.height} @ {self.fps} fps: {exc}"
            ) from None

    def _open(self) -> None:
        pipe, profile = self._start_pipeline()
        self._pipe = pipe
        if self.bag is not None:  # a recording plays from its start again
            self._index, self._last_ts = 0, 0.0
        try:
            self._setup(profile)
        except RuntimeError as exc:
            self.close()
            err = InputError if self.bag is not None else SourceError
            raise err(f"{self._where()}: cannot read the stream profiles: {exc}") from None
        except BaseException:
            self.close()
            raise

    def _setup(self, profile: Any) -> None:
        setup = stream_setup(self._rs, profile, self.align_to_color, self._where())
        self._playback, self._align = setup.playback, setup.align
        self._device_scale, self._intr_args = setup.device_scale, setup.intr_args
        self._camera = None if self._device_scale is None else Camera(
            depth_scale=self._device_scale, **self._intr_args
        )
        self._last_keys = (None, None)
        self._max_skew_ms = setup.max_skew_ms

    def _restart(self) -> None:
        """Stop and start the live pipeline again (after a disconnect)."""
        self._stop_pipeline()
        self._open()
        log.info("%s: pipeline restarted", self._where())

    # ---------------------------------------------------------------------------- reading

    def _wait(self) -> Any:
        if self.bag is None:
            return self._pipe.wait_for_frames(self.timeout_ms)
        ok, frames = self._pipe.try_wait_for_frames(self.timeout_ms)
        if ok:
            return frames
        pb = self._playback
        if pb is None or enum_name(pb.current_status()) == "stopped":
            raise _EndOfRecording
        raise RuntimeError("the playback has not ended")

    def _convert(self, frames: Any) -> SourceItem | None:
        depth, color = frames.get_depth_frame(), frames.get_color_frame()
        if not depth or not color:
            log.debug("%s: frameset without depth or colour skipped", self._where())
            return None
        keys = ((depth.get_frame_number(), depth.get_timestamp()),
                (color.get_frame_number(), color.get_timestamp()))
        same_clock = depth.get_frame_timestamp_domain() == color.get_frame_timestamp_domain()
        why = unpaired_reason(keys, self._last_keys, self._max_skew_ms if same_clock else None)
        if why:
            self.skipped_framesets += 1
            log.debug("%s: frameset of depth #%d and colour #%d skipped: %s", self._where(),
                      keys[0][0], keys[1][0], why)
            return None
        self._last_keys = keys
        ts = float(frames.get_timestamp()) / 1000.0
        meta = {"depth_frame_number": int(keys[0][0]), "color_frame_number": int(keys[1][0]),
                "timestamp_domain": enum_name(frames.get_frame_timestamp_domain())}
        index = self._index
        self._index += 1
        try:
            if self._align is not None:
                aligned = self._align.process(frames)
                depth, color = aligned.get_depth_frame(), aligned.get_color_frame()
            if self._camera is None:
                self._camera = Camera(depth_scale=float(depth.get_units()), **self._intr_args)
            frame = frame_from_arrays(
                np.asanyarray(depth.get_data()), np.asanyarray(color.get_data()), self._camera, ts,
                color_format=enum_name(color.get_profile().format()), frame_id=str(index),
            )
        except (DeixisError, ValueError, RuntimeError) as exc:
            return SourceItem(index, ts, None, f"{self._where()}: frameset unreadable: {exc}", meta=meta)
        self._last_ts = ts
        return SourceItem(index, ts, frame, meta=meta)

    def _miss(self, error: str, miss: int) -> SourceItem:
        item = SourceItem(self._index, self._last_ts, None, error,
                          meta={"miss": miss, "max_retries": self.max_retries})
        self._index += 1
        return item

    def __iter__(self) -> Iterator[SourceItem]:
        if self._pipe is None:
            self._open()
        misses = 0
        restart = False
        while True:
            try:
                if restart:
                    self._restart()
                    restart = False
                frames = self._wait()
            except _EndOfRecording:
                log.info("%s: end of recording after %d items", self._where(), self._index)
                self.close()
                return
            except (RuntimeError, SourceError) as exc:
                misses += 1
                yield self._miss(
                    f"{self._where()}: no frameset within {self.timeout_ms} ms "
                    f"(miss {misses} in a row, {self.max_retries} retries allowed): {exc}", misses,
                )
                if misses > self.max_retries:
                    log.error("%s: %d framesets missed in a row, giving up (last error: %s)",
                              self._where(), misses, exc)
                    self.close()
                    return
                delay = _backoff_delay(misses, self.backoff_s)
                log.warning("%s: frameset missed (%s); retry %d of %d in %.2f s",
                            self._where(), exc, misses, self.max_retries, delay)
                _sleep(delay)
                restart = self.bag is None and misses >= 2
                continue
            misses = 0
            item = self._convert(frames)
            if item is not None:
                yield item

    # ---------------------------------------------------------------------------- closing

    def _stop_pipeline(self) -> None:
        pipe, self._pipe = self._pipe, None
        resumer, self._resumer = self._resumer, None
        self._playback = None
        if pipe is None:
            return
        try:
            pipe.stop()
        except RuntimeError as exc:  # stopping a pipeline whose camera is gone
            log.debug("%s: stop failed: %s", self._where(), exc)
        if resumer is not None:
            resumer.join(timeout=1.0)

    def close(self) -> None:
        """Stop the pipeline (idempotent); iterating again starts it anew."""
        self._stop_pipeline()
