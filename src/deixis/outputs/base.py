"""The output protocol: sinks receive every :class:`deixis.pipeline.FrameResult` and are closed
at the end (also on Ctrl-C / SIGTERM). Sinks must never raise on one bad result: they log it."""

from __future__ import annotations

import logging
from collections.abc import Iterable
from typing import Any

import numpy as np

from deixis.closing import Closing

__all__ = ["Sink", "finite_vec3", "write_to_sinks"]

log = logging.getLogger(__name__)


class Sink(Closing):
    """Base class of outputs: ``write(result)`` per frame, ``close()`` once (idempotent)."""

    name: str = "sink"

    def write(self, result: Any) -> None:
        raise NotImplementedError

    def close(self) -> None:
        """Flush and close files, stop servers."""


def write_to_sinks(result: Any, sinks: Iterable[Sink]) -> None:
    """Write one result to every sink; a sink that fails is logged, and the others still write
    (an output must not end the run)."""
    for s in sinks:
        try:
            s.write(result)
        except Exception as exc:
            log.error("output %s failed on frame %d: %s", getattr(s, "name", s), getattr(result, "index", -1), exc)


def finite_vec3(value: Any) -> np.ndarray | None:
    """``value`` as a finite (3,) float64 vector, or None (missing, another size, or not
    finite): what an output draws or writes of a point or direction."""
    if value is None:
        return None
    v = np.asarray(value, dtype=np.float64).reshape(-1)
    return v if v.shape == (3,) and bool(np.all(np.isfinite(v))) else None
