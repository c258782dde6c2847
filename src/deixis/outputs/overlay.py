"""Annotated image sequence: each frame's colour image with hand boxes, rays and targets."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import cv2

from deixis.errors import InputError, OutputExistsError, OutputWriteError
from deixis.outputs.base import Sink
from deixis.viz.overlay import draw_box, draw_direction, put_label

__all__ = ["OverlaySink", "draw_result"]


def draw_result(result: Any) -> Any:
    """The frame's colour image with the result drawn on it (RGB)."""
    f = result.frame
    img = f.color.copy()
    for p in result.people:
        draw_box(img, p.box, (255, 255, 0))
    for h in result.hands:
        color = (255, 40, 40) if h.gesture.label == "pointing" else (0, 220, 0)
        draw_box(img, h.detection.box, color, f"{h.detection.handedness} {h.gesture.label}")
    for r in result.rays:
        if r.origin_cam is None:
            continue
        col = {"hand_geometry": (255, 40, 40), "fused": (255, 0, 255)}.get(r.model, (40, 120, 255))
        draw_direction(img, f.camera.intrinsics, r.origin_cam, r.direction_cam, 0.5, col, 2)
        if r.target:
            put_label(img, f"{r.model}: {r.target}", (10, 40 + 18 * result.rays.index(r)), col)
    put_label(img, f"t={result.timestamp:.2f}s  frame {result.index}", (10, 18))
    return img


class OverlaySink(Sink):
    """Writes ``DIR/frame_000123.png`` per frame (``every`` N-th)."""

    name = "overlay"

    def __init__(self, folder: str | Path, *, every: int = 1, overwrite: bool = False) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and any(self.folder.glob("frame_*.png")) and not overwrite:
            raise OutputExistsError(f"{self.folder} already holds overlay frames; pass --overwrite")
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError(f"--overlay {self.folder} is a file; expected a folder for the frames")
        self.folder.mkdir(parents=True, exist_ok=True)
        if not os.access(self.folder, os.W_OK | os.X_OK):
            raise OutputWriteError(f"overlay folder {self.folder} is not writable")
        self.every = max(int(every), 1)
        self.count = 0

        self.failed: OutputWriteError | None = None

    def write(self, result: Any) -> None:
        if self.failed is not None or result.frame is None or result.index % self.every:
            return
        path = self.folder / f"frame_{result.index:06d}.png"
        try:
            ok = cv2.imwrite(str(path), cv2.cvtColor(draw_result(result), cv2.COLOR_RGB2BGR))
        except cv2.error:
            ok = False
        if not ok:
            if path.is_file() and path.stat().st_size == 0:
                path.unlink()  # no empty file left behind
            self.failed = OutputWriteError(
                f"overlay {path} could not be written (read-only folder or disk full); {self.count} overlay "
                f"frame(s) before it are kept, frames from {result.index} on are lost")
            return
        self.count += 1
