"""Annotated image sequence: each frame's colour image with hand boxes, rays and targets."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2

from deixis.errors import OutputExistsError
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
        self.folder.mkdir(parents=True, exist_ok=True)
        self.every = max(int(every), 1)
        self.count = 0

    def write(self, result: Any) -> None:
        if result.frame is None or result.index % self.every:
            return
        cv2.imwrite(str(self.folder / f"frame_{result.index:06d}.png"),
                    cv2.cvtColor(draw_result(result), cv2.COLOR_RGB2BGR))
        self.count += 1
