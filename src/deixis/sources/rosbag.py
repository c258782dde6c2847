"""RGB-D frames from ROS 1 and ROS 2 bags, read with ``rosbags`` (no ROS install needed).

Supported inputs: a ROS 1 ``.bag`` file, a ROS 2 bag folder (``metadata.yaml`` beside ``.db3`` or
``.mcap`` files) or a single ``.db3`` / ``.mcap`` file. Colour comes from ``sensor_msgs/Image``
(``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``, ``mono8``) or ``sensor_msgs/CompressedImage`` (JPEG/PNG);
depth from ``sensor_msgs/Image`` ``16UC1`` (raw units times ``depth_scale``) or ``32FC1`` (metres;
NaN, inf and negative values become 0); intrinsics from ``sensor_msgs/CameraInfo``. Depth must be
registered to colour (same size, e.g. RealSense's ``aligned_depth_to_color``), as REP 118 z depth.

Example:
    >>> with RosbagSource("recording.bag") as src:  # doctest: +SKIP
    ...     for item in src:
    ...         if item.frame is not None:
    ...             print(item.index, item.timestamp, item.frame.shape)
"""

from __future__ import annotations

import logging
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis._deps import require
from deixis.camera import Camera
from deixis.errors import InputError, SourceError
from deixis.frame import RGBDFrame
from deixis.io.cameras import camera_from_camera_info
from deixis.io.images import depth_to_metres
from deixis.sources.base import FrameSource, SourceItem

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader

__all__ = ["RosbagSource"]

log = logging.getLogger(__name__)

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_LAYOUT = {  # encoding -> (channels, dtype)
    "rgb8": (3, "u1"), "bgr8": (3, "u1"), "rgba8": (4, "u1"), "bgra8": (4, "u1"),
    "mono8": (1, "u1"), "16UC1": (1, "u2"), "mono16": (1, "u2"), "32FC1": (1, "f4"),
}
_BAG_SUFFIXES = (".bag", ".db3", ".mcap")


# --------------------------------------------------------------------------------------------
# message decoding (pure functions on deserialized messages)


def _header_stamp_ns(raw: bytes | memoryview, ros2: bool) -> int | None:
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


def _image_array(msg: Any) -> np.ndarray:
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


def _color_from_msg(msg: Any, msgtype: str) -> np.ndarray:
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
    arr = _image_array(msg)
    if enc == "mono8":
        return np.repeat(arr[..., None], 3, axis=2)
    rgb = {"rgb8": arr, "bgr8": arr[..., ::-1], "rgba8": arr[..., :3], "bgra8": arr[..., 2::-1]}[enc]
    return np.ascontiguousarray(rgb)


def _depth_from_msg(msg: Any, depth_scale: float) -> np.ndarray:
    """(H, W) float32 metres (0 = no reading) from a 16UC1 / 32FC1 Image message."""
    enc = str(msg.encoding)
    if enc not in DEPTH_ENCODINGS:
        raise InputError(
            f"depth encoding {enc!r} is not supported; expected 16UC1 (raw units x depth_scale) "
            f"or 32FC1 (metres)"
        )
    arr = _image_array(msg)
    return depth_to_metres(arr, 1.0 if enc == "32FC1" else depth_scale)


def _camera_info_dict(msg: Any) -> dict[str, Any]:
    """The mapping :func:`camera_from_camera_info` reads (ROS 1 spells K/D, ROS 2 k/d)."""
    out: dict[str, Any] = {"width": int(msg.width), "height": int(msg.height),
                           "distortion_model": str(msg.distortion_model)}
    for key in ("k", "d"):
        value = getattr(msg, key, None)
        value = getattr(msg, key.upper()) if value is None else value
        out[key] = [float(v) for v in np.asarray(value, dtype=np.float64).reshape(-1)]
    return out


def _match_nearest(color_ns: np.ndarray, depth_ns: np.ndarray, max_skew_ns: int) -> np.ndarray:
    """For every depth stamp, the index of the nearest colour stamp within the skew, or -1.

    Example:
        >>> _match_nearest(np.array([0, 100, 200]), np.array([95, 160, 900]), 50).tolist()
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


def _common_prefix(a: str, b: str | None) -> int:
    """How many leading name components two topics share."""
    if not b:
        return 0
    n = 0
    for x, y in zip(a.strip("/").split("/"), b.strip("/").split("/"), strict=False):
        if x != y:
            break
        n += 1
    return n


# --------------------------------------------------------------------------------------------
# the source


class RosbagSource(FrameSource):
    """Registered RGB-D frames from a ROS 1 / ROS 2 bag, colour and depth paired by header time.

    Topics are the ones given, or found by message type and encoding (names containing
    ``aligned``, ``depth``, ``color``/``rgb``, ``image_raw`` and a shared namespace break ties);
    when that cannot decide, :class:`InputError` lists the candidates. CameraInfo is the depth
    image's (its namespace) when both colour and depth have one.

    At construction, one pass over the colour and depth messages reads only their header stamps
    (from the raw bytes, no image decoding) and pairs every depth image with the nearest colour
    image within ``max_skew_s``; ``length`` is the number of these pairs, and unpaired images are
    skipped (logged). Messages out of order in the bag are tolerated: items come sorted by the
    depth image's header stamp (a message whose header stamp is 0 or unreadable uses its bag
    time). A message that cannot be decoded gives an item with ``frame=None`` and ``error``.

    Args:
        path: a ``.bag`` file, a ROS 2 bag folder, or a ``.db3`` / ``.mcap`` file.
        color_topic, depth_topic, info_topic: topic names; None finds them automatically.
        depth_scale: metres per raw unit of 16UC1 depth (0.001 for millimetres).
        max_skew_s: largest header-time difference between paired colour and depth, seconds.
        camera: used instead of the bag's CameraInfo (needed when the bag has none).

    Raises:
        InputError: the path is missing, empty or not a bag; needed topics are missing or
            ambiguous; the CameraInfo is unusable.

    Example:
        >>> src = RosbagSource("run.db3", depth_topic="/camera/aligned_depth_to_color/image_raw")  # doctest: +SKIP
        >>> src.length, src.color_topic  # doctest: +SKIP
        (300, '/camera/color/image_raw')
    """

    live = False
    name = "rosbag"

    def __init__(self, path: str | Path, *, color_topic: str | None = None,
                 depth_topic: str | None = None, info_topic: str | None = None,
                 depth_scale: float = 0.001, max_skew_s: float = 0.02,
                 camera: Camera | None = None) -> None:
        self._highlevel = require("rosbags.highlevel", "ros")
        if not (np.isfinite(depth_scale) and depth_scale > 0):
            raise InputError(f"depth_scale must be a finite number > 0 (metres per unit), got {depth_scale!r}")
        if not (np.isfinite(max_skew_s) and max_skew_s >= 0):
            raise InputError(f"max_skew_s must be a finite number >= 0 seconds, got {max_skew_s!r}")
        if camera is not None and not isinstance(camera, Camera):
            raise InputError(f"camera must be a deixis Camera or None, got {type(camera).__name__}")
        self.path = Path(path)
        self.depth_scale = float(depth_scale)
        self.max_skew_s = float(max_skew_s)
        self._bag = self._resolve(self.path)
        self._tmp: str | None = None
        from deixis.sources.mcap_recover import needs_recovery, recovered_copy

        if needs_recovery(self._bag):  # a writer killed before its footer: read a repaired copy
            import tempfile

            self._tmp = tempfile.mkdtemp(prefix="deixis-mcap-")
            crashed = self._bag
            self._bag, dropped = recovered_copy(crashed, self._tmp)
            log.warning("rosbag %s was not closed (a crash?); reading its %d complete bytes, dropping a torn "
                        "tail of %d bytes (ros2 bag reindex rebuilds metadata.yaml for ROS tools)",
                        crashed, self._bag.stat().st_size, dropped)
        self._closed = False
        self._readers: list[AnyReader] = []
        self._read_errors = (self._highlevel.AnyReaderError, OSError,
                             require("rosbags.rosbag1", "ros").ReaderError,
                             require("rosbags.rosbag2", "ros").ReaderError)
        reader = self._open()
        try:
            self._select_topics(reader, color_topic, depth_topic, info_topic)
            self.camera = camera if camera is not None else self._read_camera(reader)
            self._first_pass(reader)
        except self._read_errors as exc:
            raise InputError(f"rosbag {self.path} could not be read: {exc}") from None
        finally:
            reader.close()

    # ---------------------------------------------------------------------------- opening

    def _resolve(self, p: Path) -> Path:
        if not p.exists():
            raise InputError(f"rosbag {p} does not exist")
        if p.is_dir():
            if (p / "metadata.yaml").exists():
                return p
            files = sorted([*p.glob("*.db3"), *p.glob("*.mcap")])
            if len(files) == 1:  # a ROS 2 storage file whose metadata.yaml was lost
                return files[0]
            raise InputError(
                f"rosbag {p} is a folder without metadata.yaml (not a ROS 2 bag); expected one "
                f".db3 or .mcap file inside, found {[f.name for f in files]}"
            )
        if p.name == "metadata.yaml":
            return p.parent
        if p.stat().st_size == 0:
            raise InputError(f"rosbag {p} is empty (0 bytes)")
        if p.suffix not in _BAG_SUFFIXES:
            raise InputError(
                f"rosbag {p}: expected a ROS 1 .bag file, a ROS 2 bag folder or a .db3/.mcap "
                f"file, got a {p.suffix or 'suffix-less'} file"
            )
        return p

    def _open(self) -> AnyReader:
        typesys = require("rosbags.typesys", "ros")
        ros2 = self._bag.suffix != ".bag"
        store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE if ros2 else typesys.Stores.ROS1_NOETIC)
        reader = self._highlevel.AnyReader([self._bag], default_typestore=store)
        try:
            reader.open()
        except (self._highlevel.AnyReaderError, OSError) as exc:
            kind = "ROS 2" if ros2 else "ROS 1"
            raise InputError(f"rosbag {self.path} could not be read as a {kind} bag: {exc}") from None
        return reader

    def _found(self, topics: dict[str, Any]) -> str:
        return ", ".join(f"{n} ({i.msgtype}, {i.msgcount} msgs)" for n, i in sorted(topics.items())) or "none"

    def _first_kind(self, reader: AnyReader, topic: str) -> str:
        """The encoding (Image) or format (CompressedImage) of a topic's first message, or ''."""
        conns = [c for c in reader.connections if c.topic == topic]
        gen = reader.messages(connections=conns)
        try:
            for conn, _, raw in gen:
                msg = reader.deserialize(raw, conn.msgtype)
                return str(msg.encoding if conn.msgtype == IMAGE else msg.format)
        except self._highlevel.AnyReaderError:
            return ""
        finally:
            gen.close()
        return ""

    def _pick(self, role: str, scored: dict[str, tuple[int, ...]], arg: str, topics: dict[str, Any],
              expected: str) -> str:
        if not scored:
            raise InputError(f"rosbag {self.path} has no {role} topic ({expected}); topics found: "
                             f"{self._found(topics)}")
        best = max(scored.values())
        winners = sorted(n for n, s in scored.items() if s == best)
        if len(winners) > 1:
            raise InputError(f"rosbag {self.path}: cannot tell which topic is the {role}; candidates "
                             f"{winners}; pass {arg}=")
        return winners[0]

    def _check_topic(self, topic: str, role: str, types: tuple[str, ...], topics: dict[str, Any]) -> None:
        if topic not in topics:
            raise InputError(f"rosbag {self.path} has no topic {topic!r} ({role}); topics found: "
                             f"{self._found(topics)}")
        if topics[topic].msgtype not in types:
            raise InputError(f"rosbag {self.path}: {role} topic {topic} is {topics[topic].msgtype}, "
                             f"expected {' or '.join(types)}")

    def _select_topics(self, reader: AnyReader, color: str | None, depth: str | None,
                       info: str | None) -> None:
        topics = reader.topics
        images = {n: i.msgtype for n, i in topics.items()
                  if i.msgtype in (IMAGE, COMPRESSED) and i.msgcount > 0}
        if depth is not None:
            self._check_topic(depth, "depth image", (IMAGE,), topics)
        if color is not None:
            self._check_topic(color, "colour image", (IMAGE, COMPRESSED), topics)
        if color is not None and color == depth:
            raise InputError(f"rosbag {self.path}: color_topic and depth_topic are both {color}")
        kinds = ({n: self._first_kind(reader, n) for n in images if n not in (color, depth)}
                 if color is None or depth is None else {})
        if depth is None:
            cands = [n for n, t in images.items() if t == IMAGE and n != color
                     and (kinds[n] in DEPTH_ENCODINGS or (not kinds[n] and "depth" in n.lower()))]
            depth = self._pick("depth image", {
                n: (4 * ("aligned" in n.lower()) + 2 * ("depth" in n.lower())
                    + ("image_raw" in n.lower()), _common_prefix(n, color)) for n in cands
            }, "depth_topic", topics, "sensor_msgs/msg/Image 16UC1 or 32FC1")
        if color is None:
            cands = [n for n, t in images.items() if n != depth and (
                (t == IMAGE and (kinds[n] in COLOR_ENCODINGS or (not kinds[n] and "depth" not in n.lower())))
                or (t == COMPRESSED and "depth" not in kinds[n].lower()))]
            color = self._pick("colour image", {
                n: (2 * any(k in n.lower() for k in ("color", "colour", "rgb"))
                    + ("image_raw" in n.lower()) + (images[n] == IMAGE)
                    - 4 * ("depth" in n.lower()), _common_prefix(n, depth)) for n in cands
            }, "color_topic", topics, f"sensor_msgs/msg/Image {'/'.join(COLOR_ENCODINGS)} or CompressedImage")
        if info is not None:
            self._check_topic(info, "camera info", (CAMERA_INFO,), topics)
        self.color_topic, self.depth_topic, self.info_topic = color, depth, info
        self._topics = topics

    def _read_camera(self, reader: AnyReader) -> Camera:
        topics = self._topics
        info = self.info_topic
        if info is None:
            cands = {n: (_common_prefix(n, self.depth_topic), _common_prefix(n, self.color_topic))
                     for n, i in topics.items() if i.msgtype == CAMERA_INFO and i.msgcount > 0}
            if not cands:
                raise InputError(f"rosbag {self.path} has no sensor_msgs/msg/CameraInfo topic; pass "
                                 f"camera= (deixis.io.cameras.load_camera); topics found: "
                                 f"{self._found(topics)}")
            info = self._pick("camera info", cands, "info_topic", topics, "sensor_msgs/msg/CameraInfo")
            self.info_topic = info
        where = f"rosbag {self.path} topic {info}"
        last = "it has no messages"
        conns = [c for c in reader.connections if c.topic == info]
        gen = reader.messages(connections=conns)
        try:
            for conn, _, raw in gen:
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                    return camera_from_camera_info(_camera_info_dict(msg), depth_scale=self.depth_scale,
                                                   where=where)
                except (self._highlevel.AnyReaderError, InputError) as exc:
                    last = str(exc)
        finally:
            gen.close()
        raise InputError(f"{where}: no usable sensor_msgs/CameraInfo ({last}); pass camera=")

    def _first_pass(self, reader: AnyReader) -> None:
        conns = [c for c in reader.connections if c.topic in (self.color_topic, self.depth_topic)]
        stamps: dict[str, list[int]] = {self.color_topic: [], self.depth_topic: []}
        for conn, log_ns, raw in reader.messages(connections=conns):
            stamp = _header_stamp_ns(raw, reader.is2)
            stamps[conn.topic].append(stamp if stamp else log_ns)
        color_ns = np.asarray(stamps[self.color_topic], dtype=np.int64)
        depth_ns = np.asarray(stamps[self.depth_topic], dtype=np.int64)
        match = _match_nearest(color_ns, depth_ns, round(self.max_skew_s * 1e9))
        depth_seq = np.flatnonzero(match >= 0)
        order = np.argsort(depth_ns[depth_seq], kind="stable")
        self._pair_depth = depth_seq[order]
        self._pair_color = match[self._pair_depth]
        self._pair_ns = depth_ns[self._pair_depth]
        self._color_ns, self._n_color = color_ns, color_ns.size
        if self._pair_depth.size < max(depth_ns.size, color_ns.size):
            (log.warning if self._pair_depth.size == 0 else log.info)(
                "rosbag %s: %d depth (%s) and %d colour (%s) images, %d pairs within %.3f s",
                self.path, depth_ns.size, self.depth_topic, color_ns.size, self.color_topic,
                self._pair_depth.size, self.max_skew_s)

    # ---------------------------------------------------------------------------- protocol

    @property
    def length(self) -> int:
        """Number of (colour, depth) pairs (found by the first pass over the header stamps)."""
        return int(self._pair_depth.size)

    def __iter__(self) -> Iterator[SourceItem]:
        if self._closed:
            raise SourceError(f"rosbag {self.path} source is closed")
        try:
            reader = self._open()
        except InputError as exc:
            raise SourceError(f"rosbag {self.path} could not be reopened: {exc}") from None
        self._readers.append(reader)
        try:
            yield from self._stream(reader)
        finally:
            if reader in self._readers:
                self._readers.remove(reader)
                reader.close()

    def _stream(self, reader: AnyReader) -> Iterator[SourceItem]:
        """Stream the bag once, keeping only messages a pending pair still needs."""
        n = self.length
        need_color = np.bincount(self._pair_color, minlength=self._n_color)
        need_depth = np.zeros(int(self._pair_depth.max()) + 1 if n else 0, dtype=bool)
        need_depth[self._pair_depth] = True
        buf_c: dict[int, tuple[str, bytes]] = {}
        buf_d: dict[int, tuple[str, bytes]] = {}
        seq = {self.color_topic: 0, self.depth_topic: 0}
        k = 0
        conns = [c for c in reader.connections if c.topic in seq]
        try:
            for conn, _, raw in reader.messages(connections=conns) if n else ():
                s = seq[conn.topic]
                seq[conn.topic] += 1
                if conn.topic == self.depth_topic:
                    if s < need_depth.size and need_depth[s]:
                        buf_d[s] = (conn.msgtype, bytes(raw))
                elif s < need_color.size and need_color[s]:
                    buf_c[s] = (conn.msgtype, bytes(raw))
                while k < n and int(self._pair_color[k]) in buf_c and int(self._pair_depth[k]) in buf_d:
                    c, d = int(self._pair_color[k]), int(self._pair_depth[k])
                    yield self._item(reader, k, buf_c[c], buf_d.pop(d))
                    need_color[c] -= 1
                    if need_color[c] == 0:
                        del buf_c[c]
                    k += 1
                    if self._closed:
                        return
                if k == n:
                    break
            reason = "its messages were not found on the second read (was the bag changed?)"
        except self._read_errors as exc:  # the storage itself failed: no message after this is readable
            log.warning("rosbag %s: reading stopped after %d of %d frames: %s", self.path, k, n, exc)
            reason = f"the bag could not be read further: {exc}"
        for j in range(k, n):
            t = int(self._pair_ns[j]) / 1e9
            yield SourceItem(j, t, None, error=f"rosbag {self.path} frame {j} (t={t:.6f} s): {reason}")

    def _deserialize(self, reader: AnyReader, msgtype: str, raw: bytes) -> Any:
        try:
            return reader.deserialize(raw, msgtype)
        except self._highlevel.AnyReaderError as exc:
            raise InputError(f"could not deserialize {msgtype} ({len(raw)} bytes): {exc}") from None

    def _item(self, reader: AnyReader, k: int, color: tuple[str, bytes],
              depth: tuple[str, bytes]) -> SourceItem:
        stamp_ns = int(self._pair_ns[k])
        t = stamp_ns / 1e9
        c_ns = int(self._color_ns[self._pair_color[k]])
        meta = {"stamp_ns": stamp_ns, "color_stamp_ns": c_ns, "color_topic": self.color_topic,
                "depth_topic": self.depth_topic, "bag": str(self.path)}
        prefix = f"rosbag {self.path} frame {k} (t={t:.6f} s)"
        try:
            rgb = _color_from_msg(self._deserialize(reader, *color), color[0])
        except (InputError, ValueError) as exc:
            return SourceItem(k, t, None, error=f"{prefix}: {self.color_topic}: {exc}", meta=meta)
        try:
            d = _depth_from_msg(self._deserialize(reader, *depth), self.depth_scale)
        except (InputError, ValueError) as exc:
            return SourceItem(k, t, None, error=f"{prefix}: {self.depth_topic}: {exc}", meta=meta)
        if rgb.shape[:2] != d.shape:
            return SourceItem(k, t, None, meta=meta, error=(
                f"{prefix}: colour {self.color_topic} is {rgb.shape[:2]} but depth "
                f"{self.depth_topic} is {d.shape}; colour and depth must be registered (same size), "
                f"e.g. record aligned_depth_to_color"))
        try:
            frame = RGBDFrame(rgb, d, self.camera, timestamp=t, frame_id=str(k))
        except InputError as exc:
            return SourceItem(k, t, None, error=f"{prefix}: camera ({self.info_topic or 'camera='}): {exc}", meta=meta)
        return SourceItem(k, t, frame, meta=meta)

    def close(self) -> None:
        """Close the bag (idempotent); a running iteration ends."""
        self._closed = True
        if getattr(self, "_tmp", None):
            import shutil

            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None
        readers, self._readers = self._readers, []
        for reader in readers:
            reader.close()

    def __repr__(self) -> str:
        return (f"RosbagSource({str(self.path)!r}, color_topic={self.color_topic!r}, depth_topic="
                f"{self.depth_topic!r}, info_topic={self.info_topic!r}, length={self.length})")

