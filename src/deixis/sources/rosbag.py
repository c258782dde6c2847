"""RGB-D frames from ROS 1 and ROS 2 bags, read with ``rosbags`` (no ROS install needed).

Supported inputs: a ROS 1 ``.bag`` file, a ROS 2 bag folder (``metadata.yaml`` beside ``.db3`` or
``.mcap`` files) or a single ``.db3`` / ``.mcap`` file. The messages it decodes are listed in
:mod:`deixis.sources.ros_messages`, how topics are chosen in :mod:`deixis.sources.rosbag_topics`.
Depth must be registered to colour (same size, e.g. RealSense's ``aligned_depth_to_color``), as
REP 118 z depth.

Example:
    >>> with RosbagSource("recording.bag") as src:  # doctest: +SKIP
    ...     for item in src:
    ...         if item.frame is not None:
    ...             print(item.index, item.timestamp, item.frame.shape)
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis._deps import require
from deixis.camera import Camera
from deixis.errors import InputError, SourceError
from deixis.frame import RGBDFrame
from deixis.io.cameras import camera_from_camera_info
from deixis.sources.base import FrameSource, SourceItem
from deixis.sources.ros_messages import (
    camera_info_dict,
    color_from_msg,
    depth_from_msg,
    header_stamp_ns,
    match_nearest,
)
from deixis.sources.rosbag_topics import resolve_bag, select_info_topic, select_topics

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader

__all__ = ["RosbagSource"]

log = logging.getLogger(__name__)



class RosbagSource(FrameSource):
    """Registered RGB-D frames from a ROS 1 / ROS 2 bag, colour and depth paired by header time.

    Topics are the ones given, or found as :mod:`deixis.sources.rosbag_topics` says; when that
    cannot decide, :class:`InputError` lists the candidates.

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
        self._bag = resolve_bag(self.path)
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

    def _open(self) -> AnyReader:
        typesys = require("rosbags.typesys", "ros")
        ros2 = self._bag.suffix != ".bag"
        store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE if ros2 else typesys.Stores.ROS1_NOETIC)
        reader: AnyReader = self._highlevel.AnyReader([self._bag], default_typestore=store)
        try:
            reader.open()
        except (self._highlevel.AnyReaderError, OSError) as exc:
            kind = "ROS 2" if ros2 else "ROS 1"
            raise InputError(f"rosbag {self.path} could not be read as a {kind} bag: {exc}") from None
        return reader

    def _select_topics(self, reader: AnyReader, color: str | None, depth: str | None,
                       info: str | None) -> None:
        self.color_topic, self.depth_topic, self.info_topic = select_topics(
            reader, self.path, color, depth, info, self._highlevel.AnyReaderError)
        self._topics = reader.topics

    def _read_camera(self, reader: AnyReader) -> Camera:
        info = self.info_topic
        if info is None:
            info = self.info_topic = select_info_topic(self.path, self._topics, self.depth_topic,
                                                       self.color_topic)
        where = f"rosbag {self.path} topic {info}"
        last = "it has no messages"
        conns = [c for c in reader.connections if c.topic == info]
        gen = reader.messages(connections=conns)
        try:
            for conn, _, raw in gen:
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                    return camera_from_camera_info(camera_info_dict(msg), depth_scale=self.depth_scale,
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
            stamp = header_stamp_ns(raw, reader.is2)
            stamps[conn.topic].append(stamp if stamp else log_ns)
        color_ns = np.asarray(stamps[self.color_topic], dtype=np.int64)
        depth_ns = np.asarray(stamps[self.depth_topic], dtype=np.int64)
        match = match_nearest(color_ns, depth_ns, round(self.max_skew_s * 1e9))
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
            rgb = color_from_msg(self._deserialize(reader, *color), color[0])
        except (InputError, ValueError) as exc:
            return SourceItem(k, t, None, error=f"{prefix}: {self.color_topic}: {exc}", meta=meta)
        try:
            d = depth_from_msg(self._deserialize(reader, *depth), self.depth_scale)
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
        tmp = getattr(self, "_tmp", None)  # None too when __init__ failed before setting it
        if tmp:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
            self._tmp = None
        readers, self._readers = self._readers, []
        for reader in readers:
            reader.close()

    def __repr__(self) -> str:
        return (f"RosbagSource({str(self.path)!r}, color_topic={self.color_topic!r}, depth_topic="
                f"{self.depth_topic!r}, info_topic={self.info_topic!r}, length={self.length})")

