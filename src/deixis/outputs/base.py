"""The output protocol: sinks receive every :class:`deixis.pipeline.FrameResult` and are closed
at the end (also on Ctrl-C / SIGTERM). Sinks must never raise on one bad result: they log it."""

from __future__ import annotations

from typing import Any

from deixis.closing import Closing

__all__ = ["Sink"]


class Sink(Closing):
    """Base class of outputs: ``write(result)`` per frame, ``close()`` once (idempotent)."""

    name: str = "sink"

    def write(self, result: Any) -> None:
        raise NotImplementedError

    def close(self) -> None:
        """Flush and close files, stop servers."""
