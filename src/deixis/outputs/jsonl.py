"""Events as JSON Lines: one object per event, appended and flushed as it happens.

The file is only ever appended to; a frame's events are written in one piece and flushed at once,
and ``os.fsync`` runs every ``fsync_interval_s`` seconds (and at close), so a process killed
mid-run loses at most the events of the last interval and the file stays valid JSON Lines up to
its last complete line. Existing files are not overwritten unless asked (``append=True``
continues one, as ``deixis run --resume`` does).

Safety rules:

- The file is locked (``fcntl.flock``, exclusive) while the sink is open: a second run on the
  same file is refused at once instead of interleaving or zeroing its lines.
- A write that fails (full disk, I/O error) cuts the file back to the end of the last complete
  frame, closes it and sets :attr:`JsonlEventSink.failed` (an :class:`OutputWriteError` that says
  what was kept and what was lost); the run stops on it.
- No line holds NaN or Infinity (they are written as ``null``).
- The first line can carry a header (``{"event": "log_started", ...}``: the source's identity and
  the configuration) that ``--resume`` checks, see :mod:`deixis.outputs.resume`.

Example:
    >>> sink = JsonlEventSink("events.jsonl")  # doctest: +SKIP
"""

from __future__ import annotations

import fcntl
import json
import logging
import math
import os
import stat
import time
from pathlib import Path
from typing import Any

from deixis.errors import InputError, OutputExistsError, OutputWriteError
from deixis.outputs.base import Sink
from deixis.outputs.records import event_to_json

__all__ = ["JsonlEventSink", "event_line", "finite_json"]

log = logging.getLogger(__name__)


def finite_json(obj: Any) -> Any:
    """``obj`` made JSON-ready: numpy values converted, every NaN or infinite float replaced by
    None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, str | bytes):
        return finite_json(obj.tolist())
    if hasattr(obj, "item") and not isinstance(obj, str | bytes | int):
        return finite_json(obj.item())
    return obj


def event_line(obj: dict[str, Any]) -> bytes:
    """One JSON Lines record (NaN and infinity as null)."""
    return (json.dumps(finite_json(obj), allow_nan=False, default=str) + "\n").encode("utf-8")


class JsonlEventSink(Sink):
    """Append every event of every result to a JSON Lines file.

    Args:
        path: the output file.
        overwrite: replace an existing file.
        append: continue an existing file (resume).
        heartbeats: also write heartbeat events.
        fsync_interval_s: seconds between fsyncs (0: after every event).
        header: a first line for a new file (source identity, configuration).
        episode_offset: added to every episode id (a resumed run continues the numbering).

    Raises:
        OutputExistsError: the file exists and neither ``overwrite`` nor ``append``.
        InputError: another process holds the file's lock; a bad ``fsync_interval_s``.
    """

    name = "events"
    #: what the file holds, in messages
    kind = "events"

    def __init__(self, path: str | Path, *, overwrite: bool = False, append: bool = False,
                 heartbeats: bool = True, fsync_interval_s: float = 1.0, header: dict[str, Any] | None = None,
                 episode_offset: int = 0) -> None:
        if not (isinstance(fsync_interval_s, int | float) and fsync_interval_s == fsync_interval_s
                and 0 <= fsync_interval_s < float("inf")):
            raise InputError(f"fsync interval must be a finite number of seconds >= 0, got {fsync_interval_s!r}")
        self.path = Path(path)
        if self.path.is_dir():
            raise InputError(f"{self.kind} file {self.path} is a directory; expected a file")
        if self.path.exists() and not (overwrite or append):
            raise OutputExistsError(f"{self.path} exists; pass --overwrite to replace it (or --resume)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)  # never truncates before the lock
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(f"{self.kind} file {self.path} is in use by another deixis run (locked); "
                             f"wait for it or choose another file") from None
        self._fd: int | None = fd
        #: fsync only a regular file: a pipe or terminal (``/dev/stdout``) has nothing to sync
        self._syncable = stat.S_ISREG(os.fstat(fd).st_mode)
        if not append and os.path.isfile(self.path):
            os.ftruncate(fd, 0)
        self._good = os.fstat(fd).st_size if os.path.isfile(self.path) else 0  # end of the last complete frame
        self.heartbeats = heartbeats
        self.fsync_interval_s = float(fsync_interval_s)
        self.episode_offset = int(episode_offset)
        self._last_sync = time.monotonic()
        self.count = 0
        self.last_frame: int | None = None
        self.failed: OutputWriteError | None = None
        self.reader_gone = False
        if header is not None and not append:
            self._write_bytes(event_line(header), None)

    def _write_bytes(self, blob: bytes, frame: int | None) -> None:
        fd = self._fd
        assert fd is not None
        try:
            view = memoryview(blob)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            now = time.monotonic()
            if self._syncable and now - self._last_sync >= self.fsync_interval_s:
                os.fsync(fd)
                self._last_sync = now
        except OSError as exc:
            self._fail(exc, frame)
            return
        self._good += len(blob)

    def _fail(self, exc: OSError, frame: int | None) -> None:
        fd, self._fd = self._fd, None
        kept = "none"
        if fd is not None:
            try:
                if os.path.isfile(self.path):
                    os.ftruncate(fd, self._good)  # no torn line: back to the last complete frame
                    kept = f"{self._good} bytes"
            except OSError:
                kept = "up to the torn line"
            try:
                os.close(fd)
            except OSError:
                pass
        at = f"frame {frame}" if frame is not None else "the header"
        last = f"frames up to {self.last_frame}" if self.last_frame is not None else "no frames"
        self.failed = OutputWriteError(
            f"{self.kind} file {self.path}: writing {at} failed ({exc.strerror or exc}); the file keeps {kept} "
            f"({self.count} records, {last}); {self.kind} from {at} on are lost")
        #: the reader of a pipe went away (``deixis run ... --frames-out - | head``): not a fault
        self.reader_gone = isinstance(exc, BrokenPipeError)
        log.debug("%s", self.failed)

    def write(self, result: Any) -> None:
        if self._fd is None:
            return
        lines = []
        for ev in result.events:
            if ev.kind == "heartbeat" and not self.heartbeats:
                continue
            d = event_to_json(ev)
            if self.episode_offset and ev.kind.startswith("episode_") and isinstance(d.get("episode"), int) \
                    and d["episode"] >= 0:
                d["episode"] += self.episode_offset
            lines.append(event_line(d))
        if lines:
            self._write_bytes(b"".join(lines), result.index)
            if self._fd is None:
                return
            self.count += len(lines)
        self.last_frame = result.index

    def truncate_to(self, offset: int) -> None:
        """Cut the file back to ``offset`` bytes (the end of its last complete frame), through the
        locked descriptor."""
        if self._fd is not None:
            os.ftruncate(self._fd, offset)
            self._good = offset

    def write_record(self, obj: dict[str, Any]) -> None:
        """Append one raw record (e.g. an episode ended by ``--resume``)."""
        if self._fd is not None:
            self._write_bytes(event_line(obj), None)
            if self._fd is not None:
                self.count += 1

    def close(self) -> None:
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if self._syncable:
                os.fsync(fd)
        except OSError as exc:
            self._fd = fd
            self._fail(exc, self.last_frame)
            return
        os.close(fd)  # closing releases the lock
