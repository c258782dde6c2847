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
import math
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from deixis._deps import require
from deixis.camera import points_from_depth, transform_points
from deixis.errors import DeixisError, InputError, InputTypeError, OutputExistsError
from deixis.frame import RGBDFrame
from deixis.outputs.base import Sink
from deixis.outputs.records import event_to_json
from deixis.pipeline.types import Event, FrameResult, PointingRay
from deixis.targets import Scene
from deixis.viz.overlay import draw_box, draw_direction

__all__ = ["TOPICS", "FoxgloveSink"]

log = logging.getLogger(__name__)

#: Topic of each kind of message the sink publishes.
TOPICS: dict[str, str] = {
    "events": "/deixis/events",
    "image": "/deixis/image",
    "scene": "/deixis/scene",
    "points": "/deixis/points",
    "tf": "/tf",
    "camera_info": "/deixis/camera_info",
}

WORLD_FRAME = "world"
CAMERA_FRAME = "camera"
RAY_LENGTH_M = 2.0
PLANE_EXTENT_M = 8.0

_EVENT_SCHEMA: dict[str, Any] = {
    "title": "deixis.Event",
    "type": "object",
    "properties": {
        "event": {"type": "string",
                  "description": "episode_started, episode_updated, episode_ended or heartbeat"},
        "t": {"type": "number", "description": "seconds"},
        "frame": {"type": "integer"},
    },
    "required": ["event", "t", "frame"],
}

_GREY = (0.55, 0.55, 0.55)
_HOT = (1.0, 0.35, 0.05)
_RAY_COLOURS = {"fused": (1.0, 0.15, 0.15), "hand_geometry": (0.2, 0.5, 1.0),
                "shoulder_wrist": (0.2, 0.85, 0.3), "eye_fingertip": (0.95, 0.8, 0.1)}


# --------------------------------------------------------------------------------------------
# pure helpers (numpy / plain data)


def _ns(t: float) -> int | None:
    """Seconds to integer nanoseconds (None for a non-finite time: the SDK then uses now)."""
    try:
        v = float(t)
    except (TypeError, ValueError):
        return None
    return max(round(v * 1e9), 0) if math.isfinite(v) else None


def _quat_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) unit quaternion of a (3, 3) rotation matrix (``scipy.spatial.transform``)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(np.asarray(r, dtype=np.float64)).as_quat()
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _frame_with_x(d: np.ndarray) -> np.ndarray:
    """A (3, 3) rotation whose first column is the unit vector ``d`` (arrows point along +x)."""
    x = np.asarray(d, dtype=np.float64)
    x = x / np.linalg.norm(x)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def _heat(p: float) -> tuple[float, float, float, float]:
    """RGBA for a probability: grey at 0, orange at 1."""
    p = min(max(float(p), 0.0), 1.0) if math.isfinite(p) else 0.0
    rgb = tuple(g + (h - g) * p for g, h in zip(_GREY, _HOT, strict=True))
    return (rgb[0], rgb[1], rgb[2], 0.6 + 0.35 * p)


def _max_probabilities(rays: tuple[PointingRay, ...], scene: Scene) -> dict[str, float]:
    """Per target id, the largest probability any ray gives it (0 when none does)."""
    out = {t.id: 0.0 for t in scene.targets}
    for ray in rays:
        for tid, p in (ray.probabilities or {}).items():
            if tid in out and math.isfinite(p):
                out[tid] = max(out[tid], float(p))
    return out


def _jsonable(value: Any) -> Any:
    """Plain JSON values: numpy to lists/numbers, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def _finite3(a: Any) -> np.ndarray | None:
    if a is None:
        return None
    v = np.asarray(a, dtype=np.float64).reshape(-1)
    return v if v.size == 3 and np.all(np.isfinite(v)) else None


def _overlay_jpeg(frame: RGBDFrame, rays: tuple[PointingRay, ...], quality: int = 85) -> bytes:
    """The colour image with hand boxes and projected rays, JPEG-encoded."""
    img = frame.color.copy()
    intr = frame.camera.intrinsics
    for ray in rays:
        if ray.hand_box is not None:
            label = ray.target or ray.arm
            draw_box(img, ray.hand_box, (40, 255, 40), label)
        o, d = _finite3(ray.origin_cam), _finite3(ray.direction_cam)
        if o is not None and d is not None and np.linalg.norm(d) > 0:
            draw_direction(img, intr, o, d)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise DeixisError(f"OpenCV could not JPEG-encode an image of shape {img.shape}")
    return buf.tobytes()


_POINT_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                         ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1")])


def _world_points(frame: RGBDFrame, stride: int) -> np.ndarray:
    """Every ``stride``-th valid depth pixel as a packed (N,) record array in the world frame."""
    cam = frame.camera
    mask = np.zeros(frame.depth.shape, dtype=bool)
    mask[::stride, ::stride] = True
    pts_cam, uv = points_from_depth(frame.depth, cam.intrinsics, encoding=cam.depth_encoding,
                                    mask=mask)
    pts = transform_points(pts_cam, cam.cam2world)
    rec = np.empty(len(pts), dtype=_POINT_DTYPE)
    rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    rgb = frame.color[uv[:, 1], uv[:, 0]]
    rec["red"], rec["green"], rec["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    rec["alpha"] = 255
    return rec


# --------------------------------------------------------------------------------------------
# the sink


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
        self._ch_events = fg.Channel(TOPICS["events"], schema=_EVENT_SCHEMA, context=ctx)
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
            t_ns = _ns(result.timestamp)
            parts = [("events", lambda: self._log_events(result.events, t_ns))]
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

    def _stamp(self, t_ns: int | None) -> Any:
        if t_ns is None:
            return self._m.Timestamp.now()
        return self._m.Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)

    def _log_events(self, events: tuple[Event, ...], t_ns: int | None) -> None:
        for ev in events:
            data = json.dumps(_jsonable(event_to_json(ev)), allow_nan=False).encode("utf-8")
            self._ch_events.log(data, log_time=t_ns)

    def _log_camera(self, frame: RGBDFrame, t_ns: int | None) -> None:
        m, cam, intr = self._m, frame.camera, frame.camera.intrinsics
        stamp = self._stamp(t_ns)
        x, y, z, w = _quat_from_matrix(cam.cam2world[:3, :3])
        tx, ty, tz = (float(v) for v in cam.cam2world[:3, 3])
        self._ch_tf.log(m.FrameTransform(
            timestamp=stamp, parent_frame_id=WORLD_FRAME, child_frame_id=CAMERA_FRAME,
            translation=m.Vector3(x=tx, y=ty, z=tz), rotation=m.Quaternion(x=x, y=y, z=z, w=w),
        ), log_time=t_ns)
        dist = list(intr.distortion) or [0.0] * 5
        model = "rational_polynomial" if len(dist) > 5 else "plumb_bob"
        k = intr.K
        p = np.zeros((3, 4))
        p[:, :3] = k
        self._ch_info.log(m.CameraCalibration(
            timestamp=stamp, frame_id=CAMERA_FRAME, width=intr.width, height=intr.height,
            distortion_model=model, D=[float(v) for v in dist], K=k.reshape(-1).tolist(),
            R=np.eye(3).reshape(-1).tolist(), P=p.reshape(-1).tolist(),
        ), log_time=t_ns)

    def _log_image(self, frame: RGBDFrame, rays: tuple[PointingRay, ...], t_ns: int | None) -> None:
        if not self._ch_image.has_sinks():
            return
        self._ch_image.log(self._m.CompressedImage(
            timestamp=self._stamp(t_ns), frame_id=CAMERA_FRAME,
            data=_overlay_jpeg(frame, rays), format="jpeg"), log_time=t_ns)

    def _log_points(self, frame: RGBDFrame, t_ns: int | None) -> None:
        if not self._ch_points.has_sinks():
            return
        m = self._m
        rec = _world_points(frame, self.point_stride)
        num = m.PackedElementFieldNumericType
        fields = [m.PackedElementField(name=n, offset=int(_POINT_DTYPE.fields[n][1]),
                                       type=num.Float32 if n in ("x", "y", "z") else num.Uint8)
                  for n in _POINT_DTYPE.names]
        self._ch_points.log(m.PointCloud(
            timestamp=self._stamp(t_ns), frame_id=WORLD_FRAME, pose=self._pose(np.zeros(3)),
            point_stride=_POINT_DTYPE.itemsize, fields=fields, data=rec.tobytes()), log_time=t_ns)

    def _pose(self, position: np.ndarray, rotation: np.ndarray | None = None) -> Any:
        m = self._m
        x, y, z, w = (0.0, 0.0, 0.0, 1.0) if rotation is None else _quat_from_matrix(rotation)
        px, py, pz = (float(v) for v in position)
        return m.Pose(position=m.Vector3(x=px, y=py, z=pz),
                      orientation=m.Quaternion(x=x, y=y, z=z, w=w))

    def _color(self, rgba: tuple[float, ...]) -> Any:
        return self._m.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3] if len(rgba) > 3 else 1.0)

    def _log_scene(self, rays: tuple[PointingRay, ...], t_ns: int | None) -> None:
        m = self._m
        stamp = self._stamp(t_ns)
        arrows, hits = [], []
        for ray in rays:
            o, d = _finite3(ray.origin), _finite3(ray.direction)
            if o is None or d is None or np.linalg.norm(d) == 0:
                continue
            colour = _RAY_COLOURS.get(ray.model, (1.0, 0.5, 0.0))
            head = 0.15
            arrows.append(m.ArrowPrimitive(
                pose=self._pose(o, _frame_with_x(d)), shaft_length=RAY_LENGTH_M - head,
                shaft_diameter=0.02, head_length=head, head_diameter=0.06,
                color=self._color(colour)))
            h = _finite3(ray.hit)
            if h is not None:
                hits.append(m.SpherePrimitive(pose=self._pose(h),
                                              size=m.Vector3(x=0.08, y=0.08, z=0.08),
                                              color=self._color((1.0, 1.0, 0.2, 0.95))))
        entities = [
            m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="rays", arrows=arrows),
            m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="hits", spheres=hits),
        ]
        if self.scene is not None:
            entities += self._scene_entities(rays, stamp)
        self._ch_scene.log(m.SceneUpdate(entities=entities), log_time=t_ns)

    def _scene_entities(self, rays: tuple[PointingRay, ...], stamp: Any) -> list[Any]:
        m, scene = self._m, self.scene
        if scene is None:
            return []
        slabs = []
        for pl in scene.planes:
            u, v = pl.axes
            slabs.append(m.CubePrimitive(
                pose=self._pose(pl.point, np.stack([u, v, pl.normal], axis=1)),
                size=m.Vector3(x=PLANE_EXTENT_M, y=PLANE_EXTENT_M, z=0.005),
                color=self._color((0.7, 0.7, 0.75, 0.15))))
        probs = _max_probabilities(rays, scene)
        cubes, spheres, texts = [], [], []
        for t in scene.targets:
            colour = self._color(_heat(probs[t.id]))
            if t.plane is not None and t.size is not None:
                pl = scene.plane(t.plane)
                u, v = pl.axes
                cubes.append(m.CubePrimitive(
                    pose=self._pose(t.center, np.stack([u, v, pl.normal], axis=1)),
                    size=m.Vector3(x=t.size[0], y=t.size[1], z=0.01), color=colour))
            else:
                spheres.append(m.SpherePrimitive(pose=self._pose(t.center),
                                                 size=m.Vector3(x=0.1, y=0.1, z=0.1),
                                                 color=colour))
            texts.append(m.TextPrimitive(
                pose=self._pose(t.center), billboard=True, font_size=14.0, scale_invariant=True,
                color=self._color((1.0, 1.0, 1.0, 1.0)), text=f"{t.id} {probs[t.id]:.2f}"))
        return [
            m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="planes", cubes=slabs),
            m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="targets", cubes=cubes,
                          spheres=spheres, texts=texts),
        ]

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
