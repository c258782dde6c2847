"""Finding a bag file and choosing its colour, depth and camera-info topics.

Topics are the ones given, or found by message type and encoding (names containing
``aligned``, ``depth``, ``color``/``rgb``, ``image_raw`` and a shared namespace break ties);
when that cannot decide, :class:`~deixis.errors.InputError` lists the candidates. CameraInfo is
the depth image's (its namespace) when both colour and depth have one.

Example:
    >>> common_prefix("/camera/color/image_raw", "/camera/depth/image_raw")
    1
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from deixis.errors import InputError
from deixis.sources.ros_messages import (
    CAMERA_INFO,
    COLOR_ENCODINGS,
    COMPRESSED,
    DEPTH_ENCODINGS,
    IMAGE,
)

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader

__all__ = ["BAG_SUFFIXES", "common_prefix", "resolve_bag", "select_info_topic", "select_topics"]

BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def resolve_bag(p: Path) -> Path:
    """The path ``rosbags`` opens for a user's path: a ROS 1 file, a ROS 2 folder or storage file.

    Raises:
        InputError: the path is missing, empty, or neither a bag file nor a bag folder.
    """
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
    if p.suffix not in BAG_SUFFIXES:
        raise InputError(
            f"rosbag {p}: expected a ROS 1 .bag file, a ROS 2 bag folder or a .db3/.mcap "
            f"file, got a {p.suffix or 'suffix-less'} file"
        )
    return p


def common_prefix(a: str, b: str | None) -> int:
    """How many leading name components two topics share."""
    if not b:
        return 0
    n = 0
    for x, y in zip(a.strip("/").split("/"), b.strip("/").split("/"), strict=False):
        if x != y:
            break
        n += 1
    return n


def found(topics: dict[str, Any]) -> str:
    """The topics of a bag for an error message: name (type, message count), ..."""
    return ", ".join(f"{n} ({i.msgtype}, {i.msgcount} msgs)" for n, i in sorted(topics.items())) or "none"


def _first_kind(reader: AnyReader, topic: str, reader_error: type[Exception]) -> str:
    """The encoding (Image) or format (CompressedImage) of a topic's first message, or ''."""
    conns = [c for c in reader.connections if c.topic == topic]
    gen = reader.messages(connections=conns)
    try:
        for conn, _, raw in gen:
            msg = reader.deserialize(raw, conn.msgtype)
            # rosbags builds message classes at run time: read the field by name
            return str(getattr(msg, "encoding" if conn.msgtype == IMAGE else "format"))
    except reader_error:
        return ""
    finally:
        gen.close()
    return ""


def _pick(path: Path, role: str, scored: Mapping[str, tuple[int, ...]], arg: str,
          topics: dict[str, Any], expected: str) -> str:
    if not scored:
        raise InputError(f"rosbag {path} has no {role} topic ({expected}); topics found: {found(topics)}")
    best = max(scored.values())
    winners = sorted(n for n, s in scored.items() if s == best)
    if len(winners) > 1:
        raise InputError(f"rosbag {path}: cannot tell which topic is the {role}; candidates "
                         f"{winners}; pass {arg}=")
    return winners[0]


def _check_topic(path: Path, topic: str, role: str, types: tuple[str, ...], topics: dict[str, Any]) -> None:
    if topic not in topics:
        raise InputError(f"rosbag {path} has no topic {topic!r} ({role}); topics found: {found(topics)}")
    if topics[topic].msgtype not in types:
        raise InputError(f"rosbag {path}: {role} topic {topic} is {topics[topic].msgtype}, "
                         f"expected {' or '.join(types)}")


def select_topics(reader: AnyReader, path: Path, color: str | None, depth: str | None,
                  info: str | None, reader_error: type[Exception]) -> tuple[str, str, str | None]:
    """The (colour, depth, camera info) topics: the ones given (checked), the others found.

    Args:
        reader: an open ``rosbags`` reader of the bag.
        path: the bag as the user named it (for messages).
        color, depth, info: topics given by the user, or None.
        reader_error: what the reader raises on a message it cannot deserialize.

    Returns:
        The colour and depth topics, and the camera-info topic given (None: see
        :func:`select_info_topic`).

    Raises:
        InputError: a given topic is missing or of the wrong type; none or several fit.
    """
    topics = reader.topics
    images = {n: i.msgtype for n, i in topics.items()
              if i.msgtype in (IMAGE, COMPRESSED) and i.msgcount > 0}
    if depth is not None:
        _check_topic(path, depth, "depth image", (IMAGE,), topics)
    if color is not None:
        _check_topic(path, color, "colour image", (IMAGE, COMPRESSED), topics)
    if color is not None and color == depth:
        raise InputError(f"rosbag {path}: color_topic and depth_topic are both {color}")
    kinds = ({n: _first_kind(reader, n, reader_error) for n in images if n not in (color, depth)}
             if color is None or depth is None else {})
    if depth is None:
        cands = [n for n, t in images.items() if t == IMAGE and n != color
                 and (kinds[n] in DEPTH_ENCODINGS or (not kinds[n] and "depth" in n.lower()))]
        depth = _pick(path, "depth image", {
            n: (4 * ("aligned" in n.lower()) + 2 * ("depth" in n.lower())
                + ("image_raw" in n.lower()), common_prefix(n, color)) for n in cands
        }, "depth_topic", topics, "sensor_msgs/msg/Image 16UC1 or 32FC1")
    if color is None:
        cands = [n for n, t in images.items() if n != depth and (
            (t == IMAGE and (kinds[n] in COLOR_ENCODINGS or (not kinds[n] and "depth" not in n.lower())))
            or (t == COMPRESSED and "depth" not in kinds[n].lower()))]
        color = _pick(path, "colour image", {
            n: (2 * any(k in n.lower() for k in ("color", "colour", "rgb"))
                + ("image_raw" in n.lower()) + (images[n] == IMAGE)
                - 4 * ("depth" in n.lower()), common_prefix(n, depth)) for n in cands
        }, "color_topic", topics, f"sensor_msgs/msg/Image {'/'.join(COLOR_ENCODINGS)} or CompressedImage")
    if info is not None:
        _check_topic(path, info, "camera info", (CAMERA_INFO,), topics)
    return color, depth, info


def select_info_topic(path: Path, topics: dict[str, Any], depth: str, color: str) -> str:
    """The CameraInfo topic nearest the depth topic's namespace (then the colour topic's).

    Raises:
        InputError: the bag has no CameraInfo topic, or several fit equally well.
    """
    cands = {n: (common_prefix(n, depth), common_prefix(n, color))
             for n, i in topics.items() if i.msgtype == CAMERA_INFO and i.msgcount > 0}
    if not cands:
        raise InputError(f"rosbag {path} has no sensor_msgs/msg/CameraInfo topic; pass "
                         f"camera= (deixis.io.cameras.load_camera); topics found: {found(topics)}")
    return _pick(path, "camera info", cands, "info_topic", topics, "sensor_msgs/msg/CameraInfo")
