"""Pipeline results as a ROS 2 bag, written with ``rosbags`` (no ROS install needed).

Topics (all stamped with the input's ``FrameResult.timestamp``, header ``frame_id`` "world"):

- ``/deixis/hit`` ``geometry_msgs/msg/PointStamped``: the hit point of every ray that has one;
- ``/deixis/markers`` ``visualization_msgs/msg/MarkerArray``, one per frame: a DELETEALL marker
  (so rays of earlier frames disappear in RViz / Foxglove), one ARROW per ray (origin to origin +
  ``arrow_length_m`` * direction, namespace ``deixis/rays``) and, for rays with a target, a SPHERE
  at the hit (namespace ``deixis/targets``);
- ``/deixis/events`` ``std_msgs/msg/String``: the JSON of every event (:func:`deixis.outputs.records.event_to_json`).

Example:
    >>> with Ros2BagSink("out_bag") as sink:  # doctest: +SKIP
    ...     for result in pipeline.run(source):
    ...         sink.write(result)
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require
from deixis.errors import InputError, OutputExistsError
from deixis.outputs.base import Sink, finite_vec3
from deixis.outputs.jsonl import finite_json
from deixis.outputs.records import event_to_json

__all__ = ["Ros2BagSink"]

log = logging.getLogger(__name__)

HIT_TOPIC = "/deixis/hit"
MARKER_TOPIC = "/deixis/markers"
EVENT_TOPIC = "/deixis/events"
_TOPICS = {
    HIT_TOPIC: "geometry_msgs/msg/PointStamped",
    MARKER_TOPIC: "visualization_msgs/msg/MarkerArray",
    EVENT_TOPIC: "std_msgs/msg/String",
}
STORAGES = ("mcap", "sqlite3")
_ARROW, _SPHERE, _ADD, _DELETEALL = 0, 2, 0, 3
_RAY_RGBA = (1.0, 0.55, 0.0, 1.0)
_TARGET_RGBA = (0.1, 0.9, 0.2, 0.9)


def _remove_existing(p: Path) -> None:
    """Delete an old bag at ``p``; refuse folders that are not ROS 2 bags."""
    if p.is_dir() and not p.is_symlink():
        if any(p.iterdir()) and not (p / "metadata.yaml").exists():
            raise OutputExistsError(
                f"output bag {p} exists and is a folder that is not a ROS 2 bag (no metadata.yaml); "
                f"not deleting it even with overwrite=True"
            )
        shutil.rmtree(p)
    else:
        p.unlink()


class Ros2BagSink(Sink):
    """Write rays, hits and events of pipeline results to a ROS 2 bag folder.

    The bag is created when the sink is made and finished by :meth:`close` (idempotent); a bag
    closed after zero writes is valid and empty. A result that cannot be written (non-finite
    timestamp, serialisation failure) is logged and skipped; a ray with a non-finite origin or
    direction is left out.

    Args:
        path: the bag folder to create (``metadata.yaml`` plus one ``.mcap`` / ``.db3`` file).
        storage: ``"mcap"`` (default, what ROS 2 Iron+ records and Foxglove opens) or
            ``"sqlite3"`` (the Humble default).
        overwrite: replace an existing bag at ``path``.
        frame_id: header frame of every message (the world frame, REP 103).
        arrow_length_m: length of the ray arrows, metres.

    Raises:
        OutputExistsError: ``path`` exists and ``overwrite`` is False.
        InputError: an unknown ``storage`` or a bad ``arrow_length_m``.

    Example:
        >>> sink = Ros2BagSink("/tmp/deixis_bag", storage="sqlite3", overwrite=True)  # doctest: +SKIP
        >>> sink.write(result); sink.close()  # doctest: +SKIP
        >>> sink.counts  # doctest: +SKIP
        {'/deixis/hit': 1, '/deixis/markers': 1, '/deixis/events': 0}
    """

    name = "rosbag"

    def __init__(self, path: str | Path, *, storage: str = "mcap", overwrite: bool = False,
                 frame_id: str = "world", arrow_length_m: float = 2.0, flush_interval_s: float | None = 1.0) -> None:
        rosbag2 = require("rosbags.rosbag2", "ros")
        typesys = require("rosbags.typesys", "ros")
        if storage not in STORAGES:
            raise InputError(f"storage must be one of {list(STORAGES)}, got {storage!r}")
        if not (math.isfinite(arrow_length_m) and arrow_length_m > 0):
            raise InputError(f"arrow_length_m must be a finite number > 0 metres, got {arrow_length_m!r}")
        self.path = Path(path)
        if self.path.exists() or self.path.is_symlink():
            if not overwrite:
                raise OutputExistsError(f"output bag {self.path} exists; pass overwrite=True to replace it")
            _remove_existing(self.path)
        self.storage = storage
        self.frame_id = str(frame_id)
        self.arrow_length_m = float(arrow_length_m)
        self._ts = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
        self._t = self._ts.types
        self._errors: tuple[type[Exception], ...] = (
            rosbag2.WriterError, require("rosbags.serde", "ros").SerdeError,
            ValueError, TypeError, AttributeError, KeyError, IndexError, OverflowError, OSError,
        )
        plugin = rosbag2.StoragePlugin.MCAP if storage == "mcap" else rosbag2.StoragePlugin.SQLITE3
        self._writer: Any = rosbag2.Writer(self.path, version=9, storage_plugin=plugin)
        self._writer.open()
        self._conns = {topic: self._writer.add_connection(topic, msgtype, typestore=self._ts)
                       for topic, msgtype in _TOPICS.items()}
        self._counts = dict.fromkeys(_TOPICS, 0)
        self.skipped = 0
        self.flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self.failed: Any = None

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return dict(self._counts)

    # ---------------------------------------------------------------------------- messages

    def _header(self, stamp_ns: int) -> Any:
        t = self._t
        return t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 1_000_000_000,
                                                   nanosec=stamp_ns % 1_000_000_000),
            frame_id=self.frame_id,
        )

    def _point(self, v: np.ndarray) -> Any:
        return self._t["geometry_msgs/msg/Point"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def _marker(self, header: Any, ns: str, marker_id: int, kind: int, action: int,
                position: np.ndarray, scale: tuple[float, float, float],
                rgba: tuple[float, float, float, float], points: list[Any]) -> Any:
        t = self._t
        empty = np.zeros(0, dtype=np.uint8)
        return t["visualization_msgs/msg/Marker"](
            header=header, ns=ns, id=marker_id, type=kind, action=action,
            pose=t["geometry_msgs/msg/Pose"](
                position=self._point(position),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=t["geometry_msgs/msg/Vector3"](x=scale[0], y=scale[1], z=scale[2]),
            color=t["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False, points=points, colors=[], texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](header=header, format="", data=empty),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=empty),
            mesh_use_embedded_materials=False,
        )

    # ---------------------------------------------------------------------------- protocol

    def write(self, result: Any) -> None:
        """Write the hits, markers and events of one ``FrameResult`` (never raises)."""
        if self._writer is None:
            log.warning("Ros2BagSink %s is closed; result %s dropped", self.path,
                        getattr(result, "index", "?"))
            return
        try:
            ts = float(result.timestamp)
            if not (math.isfinite(ts) and ts >= 0):
                raise ValueError(f"timestamp must be finite and >= 0 seconds for a bag, got {ts!r}")
            self._write(result, round(ts * 1e9))
        except OSError as exc:
            from deixis.errors import OutputWriteError

            self.failed = OutputWriteError(f"ROS 2 bag {self.path}: could not write result {result.index} "
                                           f"({exc.strerror or exc}); later results are lost")
            self._writer = None
        except self._errors as exc:
            self.skipped += 1
            log.warning("Ros2BagSink %s: result %s not written: %s", self.path,
                        getattr(result, "index", "?"), exc)

    def _write(self, result: Any, stamp_ns: int) -> None:
        header = self._header(stamp_ns)
        zero = np.zeros(3)
        markers = [self._marker(header, "", 0, _ARROW, _DELETEALL, zero, (1.0, 1.0, 1.0),
                                (0.0, 0.0, 0.0, 0.0), [])]
        hits: list[np.ndarray] = []
        for i, ray in enumerate(result.rays):
            origin, direction = finite_vec3(ray.origin), finite_vec3(ray.direction)
            if origin is None or direction is None:
                log.warning("Ros2BagSink %s: result %s ray %d has no finite origin/direction; "
                            "left out", self.path, result.index, i)
                continue
            tip = origin + self.arrow_length_m * direction
            markers.append(self._marker(header, "deixis/rays", i, _ARROW, _ADD, zero,
                                        (0.02, 0.04, 0.08), _RAY_RGBA,
                                        [self._point(origin), self._point(tip)]))
            hit = finite_vec3(ray.hit)
            if hit is None:
                continue
            hits.append(hit)
            if ray.target is not None:
                markers.append(self._marker(header, "deixis/targets", i, _SPHERE, _ADD, hit,
                                            (0.1, 0.1, 0.1), _TARGET_RGBA, []))
        msgs: list[tuple[str, Any]] = [
            (HIT_TOPIC, self._t["geometry_msgs/msg/PointStamped"](header=header, point=self._point(h)))
            for h in hits
        ]
        msgs.append((MARKER_TOPIC, self._t["visualization_msgs/msg/MarkerArray"](markers=markers)))
        msgs.extend(
            (EVENT_TOPIC, self._t["std_msgs/msg/String"](
                data=json.dumps(finite_json(event_to_json(event)), allow_nan=False, default=str)))
            for event in result.events
        )
        raws = [(topic, self._ts.serialize_cdr(msg, _TOPICS[topic])) for topic, msg in msgs]
        for topic, raw in raws:  # serialised first, so a bad result writes nothing
            self._writer.write(self._conns[topic], stamp_ns, raw)
            self._counts[topic] += 1
        self._maybe_flush()

    def _maybe_flush(self) -> None:
        """Finish the open MCAP chunk and flush it to disk every ``flush_interval_s`` seconds, so a
        SIGKILL keeps every complete chunk (``metadata.yaml`` is only written at close; deixis reads
        the bag without it, and ``ros2 bag reindex BAG`` rebuilds it for ROS tools)."""
        if self.flush_interval_s is None or self.storage != "mcap":
            return
        now = time.monotonic()
        if now - self._last_flush < self.flush_interval_s:
            return
        self._last_flush = now
        st = getattr(self._writer, "storage", None)
        chunk = getattr(st, "chunk", None)
        if st is None or chunk is None or not hasattr(st, "close_chunk"):
            return  # another rosbags layout: only the 1 MB chunks are written as they fill
        try:
            if chunk.msgs:
                st.close_chunk()
            st.bio.flush()
            os.fsync(st.bio.fileno())
        except OSError as exc:
            from deixis.errors import OutputWriteError

            self.failed = OutputWriteError(f"ROS 2 bag {self.path}: could not write ({exc.strerror or exc}); "
                                           f"the chunks written before are kept, later results are lost")

    def close(self) -> None:
        """Finish the bag (writes ``metadata.yaml``); idempotent."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()
            log.info("Ros2BagSink %s: wrote %s (%d results skipped)", self.path, self._counts,
                     self.skipped)

    def __repr__(self) -> str:
        return f"Ros2BagSink({str(self.path)!r}, storage={self.storage!r})"
