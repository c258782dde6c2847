"""Events as JSON Lines: one object per event, appended and flushed as it happens.

The file is only ever appended to; every line is written whole and flushed at once, and
``os.fsync`` runs every ``fsync_interval_s`` seconds (and at close), so a process killed
mid-run loses at most the events of the last interval and the file stays valid JSON Lines up to
its last complete line. Existing files are not overwritten unless asked (``append=True``
continues one, as ``deixis run --resume`` does).

Example:
    >>> sink = JsonlEventSink("events.jsonl")  # doctest: +SKIP
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path
from typing import Any

from deixis.errors import OutputExistsError
from deixis.outputs.base import Sink

__all__ = ["JsonlEventSink"]

log = logging.getLogger(__name__)


def _default(o: Any) -> Any:
    if hasattr(o, "tolist"):
        return o.tolist()
    if hasattr(o, "item"):
        return o.item()
    return str(o)


class JsonlEventSink(Sink):
    """Append every event of every result to a JSON Lines file.

    Args:
        path: the output file.
        overwrite: replace an existing file.
        append: continue an existing file (resume).
        heartbeats: also write heartbeat events.
        fsync_interval_s: seconds between fsyncs (0: after every event).
    """

    name = "events"

    def __init__(self, path: str | Path, *, overwrite: bool = False, append: bool = False,
                 heartbeats: bool = True, fsync_interval_s: float = 1.0) -> None:
        self.path = Path(path)
        if self.path.exists() and not (overwrite or append):
            raise OutputExistsError(f"{self.path} exists; pass --overwrite to replace it (or --resume)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = self.path.open("a" if append else "w", encoding="utf-8")
        self.heartbeats = heartbeats
        self.fsync_interval_s = fsync_interval_s
        self._last_sync = time.monotonic()
        self.count = 0

    def write(self, result: Any) -> None:
        if self._fh is None:
            return
        for ev in result.events:
            if ev.kind == "heartbeat" and not self.heartbeats:
                continue
            self._fh.write(json.dumps(ev.to_dict(), default=_default) + "\n")
            self._fh.flush()
            self.count += 1
        now = time.monotonic()
        if now - self._last_sync >= self.fsync_interval_s:
            os.fsync(self._fh.fileno())
            self._last_sync = now

    def close(self) -> None:
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None
