"""Surviving faulty sources: a fault-injecting source for tests and drills, and a retrying
wrapper for live sources.

:class:`FaultInjectingSource` wraps any source and, on a schedule keyed by item number, drops a
frame (an error item), delays it, corrupts it (an error item, as a decoder would report) or
disconnects (raises :class:`SourceError` for the next ``n`` reads, then comes back).

:class:`RetryingSource` reopens a source whose iteration raises :class:`SourceError` (a camera
unplugged), waiting ``backoff_s`` doubling up to ``max_backoff_s``; each failed attempt becomes an
error item, so the pipeline counts it and its heartbeat reports it; after ``max_retries``
attempts in a row it gives up and ends the stream with a logged error.

Example:
    >>> src = FaultInjectingSource(SyntheticSequenceSource(frames=50), {3: "drop", 10: "disconnect:2"})  # doctest: +SKIP
    >>> live = RetryingSource(lambda: FaultInjectingSource(...), max_retries=5)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

from deixis.errors import InputError, SourceError
from deixis.sources.base import FrameSource, SourceItem

__all__ = ["FaultInjectingSource", "RetryingSource"]

log = logging.getLogger(__name__)

FAULTS = ("drop", "delay", "corrupt", "disconnect")


def _parse(fault: str) -> tuple[str, float]:
    kind, _, arg = fault.partition(":")
    if kind not in FAULTS:
        raise InputError(f"unknown fault {fault!r}; expected one of {FAULTS} (delay:SECONDS, disconnect:N)")
    try:
        return kind, float(arg) if arg else (1.0 if kind == "disconnect" else 0.0)
    except ValueError:
        raise InputError(f"fault {fault!r}: the argument must be a number") from None


class FaultInjectingSource(FrameSource):
    """A real source with faults injected on a schedule (item number -> fault).

    Faults: ``drop`` (the frame is lost), ``delay:S`` (it arrives S seconds late), ``corrupt``
    (it cannot be decoded), ``disconnect:N`` (the device is gone for the next N reads: each read
    raises :class:`SourceError`; the stream goes on afterwards).
    """

    name = "faults"

    def __init__(self, inner: Any, schedule: dict[int, str], live: bool = True) -> None:
        self.inner = inner
        self.schedule = {int(k): _parse(v) for k, v in schedule.items()}
        self.live = live
        self._it: Iterator[SourceItem] | None = None
        self._pos = 0
        self._down = 0

    @property
    def length(self) -> int | None:
        return None if self.live else getattr(self.inner, "length", None)

    def __iter__(self) -> Iterator[SourceItem]:
        if self._it is None:
            self._it = iter(self.inner)
        while True:
            if self._down > 0:
                self._down -= 1
                raise SourceError("camera disconnected (injected fault)")
            try:
                item = next(self._it)
            except StopIteration:
                return
            k = self._pos
            self._pos += 1
            kind, arg = self.schedule.get(k, ("", 0.0))
            if kind == "drop":
                yield SourceItem(item.index, item.timestamp, None, "frame dropped (injected fault)")
            elif kind == "delay":
                time.sleep(arg)
                yield item
            elif kind == "corrupt":
                yield replace(item, frame=None, error="corrupt frame: could not be decoded (injected fault)")
            elif kind == "disconnect":
                self._down = int(arg)
                yield SourceItem(item.index, item.timestamp, None, "camera disconnected (injected fault)")
            else:
                yield item

    def close(self) -> None:
        if hasattr(self.inner, "close"):
            self.inner.close()


class RetryingSource(FrameSource):
    """Reopen-and-continue around a live source (see the module docstring).

    Args:
        open_source: returns the source to read (called again after a failure); a source that
            can resume where it failed may return itself.
        max_retries: failed attempts in a row before giving up.
        backoff_s, max_backoff_s: the first wait and its cap (the wait doubles per attempt).
    """

    live = True
    name = "retrying"

    def __init__(self, open_source: Callable[[], Any], *, max_retries: int = 5, backoff_s: float = 0.5,
                 max_backoff_s: float = 8.0) -> None:
        self.open_source = open_source
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        self.max_backoff_s = max_backoff_s
        self.retries = 0
        self.reconnects = 0
        self.gave_up = False
        self._src: Any = None

    def __iter__(self) -> Iterator[SourceItem]:
        failures, wait, last_index, last_t = 0, self.backoff_s, -1, 0.0
        while True:
            try:
                if self._src is None:
                    self._src = self.open_source()
                for item in self._src:
                    if failures:
                        self.reconnects += 1
                        log.info("source back after %d failed attempt(s)", failures)
                    failures, wait = 0, self.backoff_s
                    last_index, last_t = item.index, item.timestamp
                    yield item
                return
            except SourceError as exc:
                failures += 1
                self.retries += 1
                if failures > self.max_retries:
                    self.gave_up = True
                    log.error("source failed %d times in a row, giving up: %s", failures - 1, exc)
                    return
                log.warning("source failed (%s); retry %d of %d in %.2f s", exc, failures, self.max_retries, wait)
                yield SourceItem(last_index + 1, last_t, None, f"source failed: {exc}; retrying in {wait:.2f} s")
                time.sleep(wait)
                wait = min(wait * 2, self.max_backoff_s)

    def close(self) -> None:
        if self._src is not None and hasattr(self._src, "close"):
            self._src.close()
