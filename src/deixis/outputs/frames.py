"""Per-frame results as JSON Lines (``deixis run --frames-out FRAMES.jsonl``): one object per
frame with everything the pipeline decided, for debugging a recording and for checks.

Keys of each line:

- ``frame``, ``t`` (seconds), ``error`` (empty when the frame was processed);
- ``people``: ``id`` (track id), ``box`` (x0, y0, x1, y1 pixels), ``score``;
- ``hands``: ``box``, ``handedness`` (the person's own hand), ``gesture``, ``gesture_score``
  (the probability that the hand points), ``person`` (track id or null);
- ``arms``: ``person``, ``arm``, ``elbow_angle_deg`` (the thesis' eq. 4-6), ``bend_deg``,
  ``lift_deg``, ``extension``, ``pointing`` (true/false), ``score``, ``why`` (a short reason);
- ``rays``: ``person``, ``arm``, ``ray_model``, ``origin_cam`` (m) and ``direction_cam`` (unit),
  camera frame; ``origin`` and ``direction``, world frame; ``sigma_deg``, ``hit``, ``plane``,
  ``target``, ``probabilities``;
- ``timing_ms``: per-stage times.

:func:`deixis.outputs.records.frame_to_json` gives the same dict in Python. Lines are flushed as written (a crash keeps
every complete line); an existing file is not replaced without ``overwrite``, the file is locked
while it is written, and a failed write stops the run without a torn line.

Example:
    >>> with FramesJsonlSink("frames.jsonl", overwrite=True) as sink:  # doctest: +SKIP
    ...     for res in pipeline.run(source, [sink]): pass
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from deixis.outputs.jsonl import JsonlEventSink, event_line
from deixis.outputs.records import frame_to_json

__all__ = ["FramesJsonlSink"]


class FramesJsonlSink(JsonlEventSink):
    """Write :func:`deixis.outputs.records.frame_to_json` of every processed frame to a JSON Lines file, with the event
    log's safety rules (:class:`deixis.outputs.jsonl.JsonlEventSink`): an exclusive lock, one
    whole line per frame, and a failed write that cuts the file back to its last complete line
    and stops the run (:attr:`failed`)."""

    name = "frames"
    kind = "frames"

    def __init__(self, path: str | Path, *, overwrite: bool = False, fsync_interval_s: float = 1.0) -> None:
        super().__init__(path, overwrite=overwrite, fsync_interval_s=fsync_interval_s)

    def write(self, result: Any) -> None:
        if self._fd is None or result.meta.get("final"):
            return
        self._write_bytes(event_line(frame_to_json(result)), result.index)
        if self._fd is not None:
            self.count += 1
            self.last_frame = result.index
