"""The frame-source protocol: everything the pipeline reads frames from.

A source is iterable and yields :class:`SourceItem` in time order; a frame that cannot be read
comes as an item with ``frame=None`` and an ``error`` (the pipeline logs and counts it and goes
on). Finite sources know their ``length``; live ones have ``length=None`` and ``live=True``.
``close()`` releases files and devices; sources are context managers.

An item may carry annotations the source knows (a synthetic source's ground truth): ready
``detections`` (:class:`deixis.perception.Detections`) and per-hand ``gestures``; the pipeline
then skips its own detector and classifier for that frame.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from deixis.closing import Closing
from deixis.frame import RGBDFrame

if TYPE_CHECKING:
    from deixis.perception.gesture import GestureResult
    from deixis.perception.types import Detections

__all__ = ["FrameSource", "SourceItem", "prefetch"]


@dataclass(frozen=True, eq=False)
class SourceItem:
    """One frame from a source (or the reason it is missing).

    Attributes:
        index: position in the source (0-based, counting unreadable frames too).
        timestamp: seconds (the source's clock; monotonic within a source).
        frame: the RGB-D frame, or None when it could not be read.
        error: why the frame is missing (empty when it is there).
        detections: annotations the source provides instead of running a detector.
        gestures: per hand of ``detections``, a ``GestureResult``.
        meta: anything else (ground truth, file names).
    """

    index: int
    timestamp: float
    frame: RGBDFrame | None
    error: str = ""
    detections: Detections | None = None
    gestures: Sequence[GestureResult] | None = None
    meta: dict[str, Any] = field(default_factory=dict)


class FrameSource(Closing):
    """Base class of sources: iterate, ``length`` (None when live), ``close()``."""

    live: bool = False
    name: str = "source"

    @property
    def length(self) -> int | None:
        return None

    def __iter__(self) -> Iterator[SourceItem]:
        raise NotImplementedError

    def close(self) -> None:
        """Release files or devices (idempotent)."""


def prefetch(items: Iterator[SourceItem] | Any, depth: int = 4) -> Iterator[SourceItem]:
    """Read items ahead in a background thread (image decoding releases the GIL, so reading
    overlaps with processing). The order is kept; an exception in the reader is re-raised."""
    import queue
    import threading

    q: queue.Queue[Any] = queue.Queue(maxsize=max(depth, 1))
    done = object()
    stop = threading.Event()

    def reader() -> None:
        try:
            for it in items:
                while not stop.is_set():
                    try:
                        q.put(it, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    return
            q.put(done)
        except BaseException as exc:  # handed to the consumer
            q.put(exc)

    th = threading.Thread(target=reader, name="deixis-prefetch", daemon=True)
    th.start()
    try:
        while True:
            it = q.get()
            if it is done:
                return
            if isinstance(it, BaseException):
                raise it
            yield it
    finally:
        stop.set()
