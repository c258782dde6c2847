"""Detection one frame ahead: the detector runs on the next frame in a worker thread while the
current frame goes through the later stages (lift, arms, rays, resolve, episodes).

The detector still sees the frames one at a time and in order (one worker), so a tracking
detector (MediaPipe in video mode) gives the same detections as without the look-ahead; only
the stages overlap. A finite source gains the later stages' time per frame; a live source is not
held back (``enabled=False``): its frame would wait for the next one to arrive.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator, Iterable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from deixis.sources.base import SourceItem

__all__ = ["detect_ahead"]

Ahead = Future[tuple[Any, float]]


def detect_ahead(source: Iterable[SourceItem], detector: Callable[[], Any], *,
                 enabled: bool = True) -> Generator[tuple[SourceItem, Ahead | None], None, None]:
    """The source's items, each with a future of ``(detections, detect_ms)`` from
    ``detector().detect(item.frame.color)`` started one item ahead, or None for an item with no
    frame, with its own detections, or when there is no detector (``detector()`` is None, asked
    for only when an item needs it) or ``enabled`` is False. Closing the generator waits for the
    running detection, so the detector can be closed after it."""
    if not enabled:
        yield from ((item, None) for item in source)
        return
    pool: ThreadPoolExecutor | None = None

    def detect(det: Any, item: SourceItem) -> tuple[Any, float]:
        t0 = time.perf_counter()
        out = det.detect(item.frame.color)  # type: ignore[union-attr]
        return out, (time.perf_counter() - t0) * 1e3

    held: tuple[SourceItem, Ahead | None] | None = None
    try:
        for item in source:
            fut = None
            if item.frame is not None and item.detections is None:
                det = detector()
                if det is not None:
                    pool = pool or ThreadPoolExecutor(max_workers=1, thread_name_prefix="deixis-detect")
                    fut = pool.submit(detect, det, item)
            if held is not None:
                yield held
            held = (item, fut)
        if held is not None:
            yield held
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
