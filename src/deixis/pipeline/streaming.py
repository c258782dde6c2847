"""Streaming a source through a :class:`~deixis.pipeline.Pipeline`: one result per source item,
written to every sink, with dropped and failed frames reported instead of ending the run.

From a finite source each result is passed on one frame later, so the last frame's result also
carries the events that end the open episodes; a live source gets every result at once, and its
closing events come in one more result with no frame (``meta["final"]``). A finite source's next
frame is detected one frame ahead (:mod:`deixis.pipeline.ahead`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import replace
from typing import TYPE_CHECKING

from deixis.errors import DeixisError
from deixis.outputs.base import write_to_sinks
from deixis.pipeline.ahead import Ahead, detect_ahead
from deixis.pipeline.types import Event, FrameResult, Heartbeat
from deixis.sources.base import SourceItem

if TYPE_CHECKING:
    from deixis.outputs.base import Sink
    from deixis.pipeline.pipeline import Pipeline

__all__ = ["stream"]

log = logging.getLogger(__name__)


def stream(p: Pipeline, source: Iterable[SourceItem], sinks: Iterable[Sink] = (), *,
           on_result: Callable[[FrameResult], None] | None = None,
           stop: Callable[[], bool] | None = None) -> Iterator[FrameResult]:
    """The results of ``source`` through ``p`` (see :meth:`deixis.pipeline.Pipeline.run`)."""
    sinks = list(sinks)

    def emit(res: FrameResult) -> FrameResult:
        write_to_sinks(res, sinks)
        if on_result is not None:
            on_result(res)
        return res

    live = bool(getattr(source, "live", False))
    pending: FrameResult | None = None
    items = detect_ahead(source, lambda: p.detector, enabled=not live)
    try:
        for item, ahead in items:
            if stop is not None and stop():
                break
            p.items_read += 1
            res = item_result(p, item, ahead)
            if live:
                yield emit(res)
                continue
            if pending is not None:
                yield emit(pending)
            pending = res
    finally:
        items.close()  # the look-ahead thread ends before the caller may close the detector
    final = p.finish()
    if pending is not None:
        yield emit(replace(pending, events=pending.events + tuple(final)) if final else pending)
    elif final:
        yield emit(FrameResult(p.frames_seen, p.last_timestamp_s, None, events=tuple(final), meta={"final": True}))


def item_result(p: Pipeline, item: SourceItem, ahead: Ahead | None = None) -> FrameResult:
    """One source item's result: a dropped frame's heartbeat, a failed frame's error, or the
    processed frame (with the detections run ahead, when there are)."""
    if item.frame is None:
        p.frames_dropped += 1
        log.warning("frame %d dropped: %s", item.index, item.error)
        stalled = time.monotonic() - p.last_good_monotonic_s > p.stall_s
        return FrameResult(item.index, item.timestamp, None, error=item.error or "no frame",
                           events=(Event("heartbeat", item.timestamp, item.index,
                                         Heartbeat(p.frames_seen, p.frames_dropped, dropped=True,
                                                   stalled=stalled, error=item.error)),))
    p.last_good_monotonic_s = time.monotonic()
    try:
        det, ms = ahead.result() if ahead is not None else (item.detections, None)
        res = p.process(item.frame, index=item.index, detections=det, gestures=item.gestures, detect_ms=ms)
    except (DeixisError, ValueError) as exc:
        p.frames_dropped += 1
        log.warning("frame %d failed: %s", item.index, exc)
        res = FrameResult(item.index, item.timestamp, item.frame, error=str(exc))
    res.meta.update(item.meta)
    return res
