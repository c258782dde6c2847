"""Drawing boxes, landmarks and projected 3D directions on RGB images (OpenCV, in place).

Example:
    >>> import numpy as np
    >>> from deixis.camera import Intrinsics
    >>> img = np.zeros((480, 640, 3), np.uint8)
    >>> intr = Intrinsics(525, 525, 319.5, 239.5, 640, 480)
    >>> _ = draw_direction(img, intr, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]))
    >>> int(img.sum()) > 0
    True
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from deixis.camera import Intrinsics, project_points
from deixis.frame import Box

__all__ = ["draw_box", "draw_direction", "draw_landmarks", "put_label"]

Color = tuple[int, int, int]


def put_label(img: np.ndarray, text: str, xy: tuple[int, int], color: Color = (255, 255, 255)) -> None:
    """Text with a dark outline so it reads on any background."""
    org = (int(xy[0]), int(xy[1]))
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, color, 1, cv2.LINE_AA)


def draw_box(img: np.ndarray, box: Box | Sequence[int], color: Color = (0, 255, 0),
             label: str | None = None) -> np.ndarray:
    """Draw a pixel box (and a label above it) on an (H, W, 3) uint8 RGB image."""
    b = box if isinstance(box, Box) else Box.from_xyxy(box)
    cv2.rectangle(img, (b.x0, b.y0), (b.x1 - 1, b.y1 - 1), color, 2)
    if label:
        put_label(img, label, (b.x0, max(b.y0 - 5, 12)), color)
    return img


def draw_landmarks(img: np.ndarray, points_px: np.ndarray, color: Color = (255, 200, 0),
                   edges: Sequence[tuple[int, int]] = ()) -> np.ndarray:
    """Draw (N, 2) pixel landmarks and optional skeleton edges."""
    pts = np.asarray(points_px, dtype=np.float64).reshape(-1, 2)
    for i, j in edges:
        if i < len(pts) and j < len(pts) and np.all(np.isfinite(pts[[i, j]])):
            cv2.line(img, tuple(np.rint(pts[i]).astype(int)), tuple(np.rint(pts[j]).astype(int)),
                     color, 1, cv2.LINE_AA)
    for p in pts:
        if np.all(np.isfinite(p)):
            cv2.circle(img, tuple(np.rint(p).astype(int)), 2, color, -1, cv2.LINE_AA)
    return img


def draw_direction(img: np.ndarray, intr: Intrinsics, origin_cam: np.ndarray,
                   direction_cam: np.ndarray, length_m: float = 0.4, color: Color = (255, 40, 40),
                   thickness: int = 2) -> np.ndarray:
    """Draw a 3D ray (camera frame) projected into the image as an arrow.

    Args:
        img: (H, W, 3) uint8 RGB, drawn on in place.
        intr: the image's intrinsics.
        origin_cam: (3,) ray origin, metres.
        direction_cam: (3,) direction (normalised here).
        length_m: length of the drawn segment; shortened if it would cross behind the camera.
    """
    o = np.asarray(origin_cam, dtype=np.float64)
    d = np.asarray(direction_cam, dtype=np.float64)
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    end = o + d * length_m
    if end[2] <= 0.05 and d[2] < 0:  # stop in front of the camera
        end = o + d * max((o[2] - 0.05) / -d[2], 0.0)
    uv = project_points(np.stack([o, end]), intr)
    if not np.all(np.isfinite(uv)):
        return img
    p0, p1 = (tuple(np.rint(x).astype(int)) for x in uv)
    cv2.arrowedLine(img, p0, p1, color, thickness, cv2.LINE_AA, tipLength=0.15)
    return img
