"""Annotated image sequence: each frame's colour image with hand boxes, rays and targets."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import cv2

from deixis.errors import InputError, OutputExistsError, OutputWriteError
from deixis.outputs.base import Sink
from deixis.viz.overlay import draw_box, draw_direction, put_label

__all__ = ["RAY_COLORS", "OverlaySink", "draw_result", "ray_color", "ray_color_hex"]

#: one colour per ray model (matplotlib's tab10, RGB), the same in overlays and plots
RAY_COLORS = {
    "hand_geometry": (214, 39, 40), "fused": (148, 103, 189), "shoulder_wrist": (31, 119, 180),
    "elbow_wrist": (140, 86, 75), "head_wrist": (127, 127, 127), "eye_fingertip": (44, 160, 44),
    "wrist_fingertip": (255, 127, 14), "index_finger": (23, 190, 207),
}
_OTHER = (188, 189, 34)


def ray_color(model: str) -> tuple[int, int, int]:
    """The RGB colour of a ray model in every picture deixis draws."""
    return RAY_COLORS.get(model, _OTHER)


def ray_color_hex(model: str) -> str:
    """The same colour as ``#rrggbb`` (for matplotlib)."""
    return "#{:02x}{:02x}{:02x}".format(*ray_color(model))


def _draw_targets(img: Any, frame: Any, scene: Any, named: set[str]) -> None:
    """Each target's centre projected into the image (the ones a ray names ringed and labelled)."""
    import numpy as np

    w2c = np.linalg.inv(frame.camera.cam2world)
    intr = frame.camera.intrinsics
    for t in scene.targets:
        p = w2c[:3, :3] @ np.asarray(t.center, float) + w2c[:3, 3]
        if p[2] <= 0.05:
            continue  # behind the camera
        u, v = intr.fx * p[0] / p[2] + intr.cx, intr.fy * p[1] / p[2] + intr.cy
        if not (0 <= u < intr.width and 0 <= v < intr.height):
            continue
        hit = t.id in named
        col = (255, 255, 255) if hit else (200, 200, 200)
        cv2.circle(img, (int(u), int(v)), 9 if hit else 5, col, 2 if hit else 1, cv2.LINE_AA)
        put_label(img, t.id, (int(u) + 8, int(v) - 8), col)


def draw_result(result: Any, scene: Any = None) -> Any:
    """The frame's colour image with the result drawn on it (RGB); with ``scene``, its targets
    too (the ones a ray names ringed)."""
    f = result.frame
    img = f.color.copy()
    for p in result.people:
        draw_box(img, p.box, (255, 255, 0))
    for h in result.hands:
        color = (255, 40, 40) if h.gesture.label == "pointing" else (0, 220, 0)
        g = h.gesture
        label = g.display if hasattr(g, "display") else f"{g.label.replace('_', ' ')}, P(pointing) {g.score:.2f}"
        draw_box(img, h.detection.box, color, f"{h.detection.handedness} {label}")
    if scene is not None:
        _draw_targets(img, f, scene, {r.target for r in result.rays if r.target})
    for r in result.rays:
        if r.origin_cam is None:
            continue
        col = ray_color(r.model)
        draw_direction(img, f.camera.intrinsics, r.origin_cam, r.direction_cam, 0.5, col, 2)
        if r.target:
            put_label(img, f"{r.model}: {r.target}", (10, 40 + 18 * result.rays.index(r)), col)
    if not result.people and not result.hands:
        put_label(img, "nothing found", (10, 58), (255, 255, 255))
    put_label(img, f"t={result.timestamp:.2f}s  frame {result.index}", (10, 18))
    return img


class OverlaySink(Sink):
    """Writes ``DIR/frame_000123.png`` per frame (``every`` N-th)."""

    name = "overlay"

    def __init__(self, folder: str | Path, *, every: int = 1, overwrite: bool = False, scene: Any = None) -> None:
        self.scene = scene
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
            ok = cv2.imwrite(str(path), cv2.cvtColor(draw_result(result, self.scene), cv2.COLOR_RGB2BGR))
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
