"""The output protocol: sinks receive every :class:`deixis.pipeline.FrameResult` and are closed
at the end (also on Ctrl-C / SIGTERM). Sinks must never raise on one bad result: they log it."""

from __future__ import annotations

from typing import Any

__all__ = ["Sink"]


class Sink:
    """Base class of outputs: ``write(result)`` per frame, ``close()`` once (idempotent)."""

    name: str = "sink"

    def write(self, result: Any) -> None:
        raise NotImplementedError

    def close(self) -> None:
        """Flush and close files, stop servers."""

    def __enter__(self) -> Sink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
