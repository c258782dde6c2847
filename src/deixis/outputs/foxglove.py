"""Live view in Foxglove and MCAP recording of pipeline results (foxglove-sdk adapter).

:class:`FoxgloveSink` publishes every :class:`deixis.pipeline.types.FrameResult` on these topics
(frame ids ``world`` and ``camera``; times are the result's ``timestamp`` in nanoseconds):

- ``/deixis/events`` (JSON, schema ``deixis.Event``): every :class:`Event` as ``event_to_json(event)``;
- ``/deixis/image`` (``foxglove.CompressedImage``, JPEG, ``camera``): the colour image with hand
  boxes and the rays projected into it;
- ``/deixis/scene`` (``foxglove.SceneUpdate``, ``world``): an arrow per ray (origin to 2 m along
  it), a sphere at each hit, the scene's planes as large thin slabs and its targets (panels as
  thin cubes, point targets as spheres) coloured by probability (the largest over the frame's
  rays; grey at 0);
- ``/deixis/points`` (``foxglove.PointCloud``, ``world``): every ``point_stride``-th depth pixel
  back-projected and moved to the world with ``camera.cam2world``, coloured from the image;
- ``/tf`` (``foxglove.FrameTransform``): ``world`` -> ``camera`` (``cam2world``) and
  ``/deixis/camera_info`` (``foxglove.CameraCalibration``), so the 3D panel can place the image.

The messages are built in :mod:`deixis.outputs.foxglove_messages`; this module holds the sink:
the live server, the MCAP writer and its flushing.

The WebSocket server listens on 127.0.0.1 unless ``host`` names another interface; it has no
authentication, so only bind other interfaces on networks you trust. foxglove-sdk 0.30 speaks
the ``foxglove.sdk.v1`` subprotocol (clients offering only ``foxglove.websocket.v1`` are
refused); subscriptions follow the Foxglove WebSocket protocol's ``subscribe`` op.

Durability: the SDK writes MCAP in zstd-compressed chunks of 1 MiB (uncompressed) and keeps the
open chunk in memory; the summary (indexes, statistics) is only written by :meth:`close`. When
the process is killed with SIGKILL the file keeps every complete chunk (the SDK does not fsync,
so a power loss can lose what the OS had not yet written): the
header, the completed chunks and their message indexes, then a chunk record whose length is
still the placeholder. Streaming readers (``mcap.stream_reader.StreamReader``) read every
message of the complete chunks and then stop with an error on the open one; the ``mcap``
CLI's ``mcap recover`` is made to rewrite such a file with a summary (not tried here). What is
lost is the open chunk: at most 1 MiB of
messages, and since the sink also finishes the chunk on the first write after
``flush_interval_s`` (1 s by default), at most the results of the last second or so (a 640x480
frame with ``point_stride=4`` is ~0.23 MB of messages, so a chunk also closes every 4-5
frames). ``flush_interval_s=0`` makes every written result survive a SIGKILL, at some cost in
compression. Ctrl-C / SIGTERM handled by the pipeline call :meth:`close`, which writes a
complete file; so does the SDK's ``atexit`` hook on a normal interpreter exit.

Example:
    >>> from deixis.outputs.foxglove import FoxgloveSink
    >>> with FoxgloveSink(mcap_path="run.mcap", serve=True) as sink:  # doctest: +SKIP
    ...     for result in results:
    ...         sink.write(result)
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from deixis._deps import require
from deixis.errors import DeixisError, InputError, InputTypeError, OutputExistsError
from deixis.frame import RGBDFrame
from deixis.outputs.base import Sink
from deixis.outputs.foxglove_messages import (
    EVENT_SCHEMA,
    TOPICS,
    camera_messages,
    image_message,
    ns,
    point_cloud,
    scene_update,
)
from deixis.outputs.jsonl import finite_json
from deixis.outputs.records import event_to_json
from deixis.pipeline.types import Event, FrameResult, PointingRay
from deixis.targets import Scene

__all__ = ["TOPICS", "FoxgloveSink"]

log = logging.getLogger(__name__)


class FoxgloveSink(Sink):
    """Publish results to a Foxglove WebSocket server and/or record them to an MCAP file.

    Args:
        serve: start a live WebSocket server (open it in Foxglove as ``ws://host:port``).
        host: interface the server binds; loopback unless you name another one.
        port: server port; 0 picks a free one (see :attr:`port`).
        mcap_path: record to this MCAP file (parent folders are created).
        overwrite: replace an existing ``mcap_path``; without it an existing file raises.
        scene: planes and targets to draw (targets coloured by the rays' probabilities).
        point_stride: publish every ``point_stride``-th depth pixel in each direction (>= 1).
        flush_interval_s: finish the open MCAP chunk when this long has passed since the last
            flush (checked on each write), bounding what a SIGKILL loses; None: only when a
            chunk is full (1 MiB).

    Raises:
        InputError: neither ``serve`` nor ``mcap_path``, or a bad argument.
        OutputExistsError: ``mcap_path`` exists and ``overwrite`` is False.
        MissingDependencyError: foxglove-sdk is not installed (extra ``foxglove``).
        DeixisError: the server could not bind ``host:port``.

    Example:
        >>> sink = FoxgloveSink(serve=True, port=0)  # doctest: +SKIP
        >>> sink.port > 0  # doctest: +SKIP
        True
        >>> sink.close()  # doctest: +SKIP
    """

    name = "foxglove"

    def __init__(self, *, serve: bool = False, host: str = "127.0.0.1", port: int = 8765,
                 mcap_path: str | Path | None = None, overwrite: bool = False,
                 scene: Scene | None = None, point_stride: int = 4,
                 flush_interval_s: float | None = 1.0) -> None:
        self._check_args(serve, host, port, mcap_path, scene, point_stride, flush_interval_s)
        fg = require("foxglove", "foxglove", package="foxglove-sdk")
        self._m = require("foxglove.messages", "foxglove", package="foxglove-sdk")
        chans = require("foxglove.channels", "foxglove", package="foxglove-sdk")
        self.host = host
        self.scene = scene
        self.point_stride = int(point_stride)
        self.flush_interval_s = flush_interval_s
        self.mcap_path = None if mcap_path is None else Path(mcap_path)
        self._lock = threading.RLock()  # re-entrant: close() may run from a signal handler mid-write
        self._closed = False
        self._server: Any = None
        self._writer: Any = None
        self._last_flush = time.monotonic()
        self.failed: Any = None
        self._failures = 0
        # a context of its own: two sinks (or a test and a sink) never share channels
        self._ctx = fg.Context()
        if self.mcap_path is not None:
            self._writer = self._open_mcap(fg, self.mcap_path, overwrite)
        if serve:
            try:
                self._server = fg.start_server(name="deixis", host=host, port=int(port),
                                               context=self._ctx)
            except RuntimeError as exc:
                self._close_writer()
                raise DeixisError(
                    f"could not start the Foxglove server on {host}:{port} ({exc}); expected a "
                    f"free port on a local interface (port=0 picks a free one)"
                ) from exc
            if host not in ("127.0.0.1", "localhost", "::1"):
                log.warning("Foxglove server listens on %s:%d without authentication",
                            host, self.port)
            log.info("Foxglove server on ws://%s:%d", host, self.port)
        ctx = self._ctx
        self._ch_events = fg.Channel(TOPICS["events"], schema=EVENT_SCHEMA, context=ctx)
        self._ch_image = chans.CompressedImageChannel(TOPICS["image"], context=ctx)
        self._ch_scene = chans.SceneUpdateChannel(TOPICS["scene"], context=ctx)
        self._ch_points = chans.PointCloudChannel(TOPICS["points"], context=ctx)
        self._ch_tf = chans.FrameTransformChannel(TOPICS["tf"], context=ctx)
        self._ch_info = chans.CameraCalibrationChannel(TOPICS["camera_info"], context=ctx)

    @staticmethod
    def _check_args(serve: Any, host: Any, port: Any, mcap_path: Any, scene: Any,
                    point_stride: Any, flush_interval_s: Any) -> None:
        if not serve and mcap_path is None:
            raise InputError("FoxgloveSink needs serve=True or an mcap_path; got neither")
        if not isinstance(host, str) or not host:
            raise InputError(f"host must be a non-empty interface name or address, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise InputError(f"port must be an integer in 0..65535 (0: any free port), got {port!r}")
        if scene is not None and not isinstance(scene, Scene):
            raise InputTypeError(f"scene must be a deixis Scene or None, got {type(scene).__name__}")
        if (isinstance(point_stride, bool) or not isinstance(point_stride, int)
                or point_stride < 1):
            raise InputError(f"point_stride must be an integer >= 1, got {point_stride!r}")
        if flush_interval_s is not None and not (
                isinstance(flush_interval_s, int | float) and flush_interval_s >= 0):
            raise InputError(f"flush_interval_s must be seconds >= 0 or None, got {flush_interval_s!r}")

    def _open_mcap(self, fg: Any, path: Path, overwrite: bool) -> Any:
        if path.is_dir():
            raise InputError(f"mcap_path {path} is a directory; expected a file name")
        if path.exists() and not overwrite:
            raise OutputExistsError(f"{path} exists; pass overwrite=True to replace it")
        path.parent.mkdir(parents=True, exist_ok=True)
        writer = fg.open_mcap(str(path), allow_overwrite=bool(overwrite), context=self._ctx)
        log.info("recording Foxglove MCAP to %s", path)
        return writer

    @property
    def port(self) -> int | None:
        """The port the server listens on (the free one chosen for ``port=0``), or None."""
        return None if self._server is None else int(self._server.port)

    # ---------------------------------------------------------------------------------------

    def write(self, result: FrameResult) -> None:
        """Publish one result; a failing part is logged and the others still go out."""
        with self._lock:
            if self._closed:
                log.debug("FoxgloveSink.write after close; result ignored")
                return
            if not isinstance(result, FrameResult):
                log.warning("FoxgloveSink expected a FrameResult, got %s; ignored",
                            type(result).__name__)
                return
            t_ns = ns(result.timestamp)
            parts: list[tuple[str, Callable[[], None]]] = [
                ("events", lambda: self._log_events(result.events, t_ns))]
            if result.frame is not None:
                frame = result.frame
                parts += [("tf", lambda: self._log_camera(frame, t_ns)),
                          ("image", lambda: self._log_image(frame, result.rays, t_ns)),
                          ("scene", lambda: self._log_scene(result.rays, t_ns)),
                          ("points", lambda: self._log_points(frame, t_ns))]
            for what, fn in parts:
                try:
                    fn()
                except Exception:  # a sink must not stop the pipeline over one result
                    self._failures += 1
                    log.warning("FoxgloveSink: could not publish %s of frame %s", what,
                                result.index, exc_info=True)
            self._maybe_flush()

    def _log_events(self, events: tuple[Event, ...], t_ns: int | None) -> None:
        for ev in events:
            data = json.dumps(finite_json(event_to_json(ev)), allow_nan=False).encode("utf-8")
            self._ch_events.log(data, log_time=t_ns)

    def _log_camera(self, frame: RGBDFrame, t_ns: int | None) -> None:
        tf, info = camera_messages(self._m, frame, t_ns)
        self._ch_tf.log(tf, log_time=t_ns)
        self._ch_info.log(info, log_time=t_ns)

    def _log_image(self, frame: RGBDFrame, rays: tuple[PointingRay, ...], t_ns: int | None) -> None:
        if self._ch_image.has_sinks():
            self._ch_image.log(image_message(self._m, frame, rays, t_ns), log_time=t_ns)

    def _log_points(self, frame: RGBDFrame, t_ns: int | None) -> None:
        if self._ch_points.has_sinks():
            self._ch_points.log(point_cloud(self._m, frame, self.point_stride, t_ns), log_time=t_ns)

    def _log_scene(self, rays: tuple[PointingRay, ...], t_ns: int | None) -> None:
        self._ch_scene.log(scene_update(self._m, rays, self.scene, t_ns), log_time=t_ns)

    def _maybe_flush(self) -> None:
        if self._writer is None or self.flush_interval_s is None:
            return
        now = time.monotonic()
        if now - self._last_flush >= self.flush_interval_s:
            self._last_flush = now
            try:
                self._writer.flush()
            except Exception as exc:  # full disk, I/O error: the run stops on `failed`
                self._write_failed("flush", exc)

    # ---------------------------------------------------------------------------------------

    def _close_writer(self) -> None:
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
                log.info("closed Foxglove MCAP %s", self.mcap_path)
            except Exception as exc:
                self._write_failed("finish", exc)

    def _write_failed(self, what: str, exc: BaseException) -> None:
        from deixis.errors import OutputWriteError

        if getattr(self, "failed", None) is None:
            self.failed = OutputWriteError(
                f"MCAP recording {self.mcap_path}: could not {what} it ({exc}); the chunks flushed before "
                f"are kept (readable after a crash), the results after them are lost")
            log.debug("%s", self.failed)

    def close(self) -> None:
        """Stop the server and finish the MCAP file (summary and footer); idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self._server is not None:
                server, self._server = self._server, None
                server.stop()
                log.info("stopped the Foxglove server")
            self._close_writer()
            if self._failures:
                log.warning("FoxgloveSink: %d part(s) of results could not be published",
                            self._failures)
