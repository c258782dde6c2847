"""The checked RGB-D frame type and the pixel box record.

Example:
    >>> import numpy as np
    >>> from deixis.camera import Camera, Intrinsics
    >>> cam = Camera(Intrinsics(525, 525, 319.5, 239.5, 640, 480))
    >>> f = RGBDFrame(np.zeros((480, 640, 3), np.uint8), np.zeros((480, 640), np.float32), cam)
    >>> f.shape
    (480, 640)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from deixis.camera import Camera
from deixis.errors import InputError, InputTypeError

__all__ = ["Box", "RGBDFrame", "check_box", "check_depth", "check_color"]


def check_color(color: Any, name: str = "color") -> np.ndarray:
    """Check an (H, W, 3) uint8 RGB image and return it."""
    if not isinstance(color, np.ndarray):
        raise InputTypeError(f"{name} must be a numpy array (H, W, 3) uint8 RGB, got {type(color).__name__}")
    if color.dtype != np.uint8:
        raise InputTypeError(f"{name} must have dtype uint8, got {color.dtype}")
    if color.ndim != 3 or color.shape[2] != 3:
        raise InputError(f"{name} must have shape (H, W, 3), got {color.shape}")
    if color.shape[0] == 0 or color.shape[1] == 0:
        raise InputError(f"{name} must not be empty, got shape {color.shape}")
    return color


def check_depth(depth: Any, name: str = "depth") -> np.ndarray:
    """Check an (H, W) float32 depth image in metres (0 = no reading) and return it.

    NaN, inf and negative values are not allowed inside the library: readers turn them into 0.
    """
    if not isinstance(depth, np.ndarray):
        raise InputTypeError(f"{name} must be a numpy array (H, W) float32 metres, got {type(depth).__name__}")
    if depth.dtype != np.float32:
        raise InputTypeError(
            f"{name} must have dtype float32 (metres); got {depth.dtype} - convert sensor units "
            f"with deixis.io.images.depth_to_metres"
        )
    if depth.ndim != 2 or depth.shape[0] == 0 or depth.shape[1] == 0:
        raise InputError(f"{name} must have shape (H, W), got {depth.shape}")
    if not np.all(np.isfinite(depth)):
        raise InputError(f"{name} must be finite (use 0 for no reading); found NaN or inf")
    if np.any(depth < 0):
        raise InputError(f"{name} must be >= 0 metres (0 = no reading); found {float(depth.min())}")
    return depth


@dataclass(frozen=True)
class Box:
    """An axis-aligned pixel box, ``x1``/``y1`` exclusive, in image pixels.

    Example:
        >>> Box(10, 20, 50, 80).area
        2400
    """

    x0: int
    y0: int
    x1: int
    y1: int

    @classmethod
    def from_xyxy(cls, xyxy: Any) -> Box:
        """From a sequence of 4 numbers (floats are rounded outward)."""
        try:
            vals = [float(v) for v in xyxy]
        except (TypeError, ValueError) as exc:
            raise InputError(f"a box must be 4 numbers x0,y0,x1,y1, got {xyxy!r}") from exc
        if len(vals) != 4:
            raise InputError(f"a box must be 4 numbers x0,y0,x1,y1, got {len(vals)}: {xyxy!r}")
        if not all(math.isfinite(v) for v in vals):
            raise InputError(f"a box must be finite numbers, got {xyxy!r}")
        x0, y0, x1, y1 = vals
        return cls(math.floor(x0), math.floor(y0), math.ceil(x1), math.ceil(y1))

    @classmethod
    def parse(cls, text: str) -> Box:
        """From ``"x0,y0,x1,y1"`` as written on a command line."""
        return cls.from_xyxy([t for t in str(text).replace(" ", "").split(",") if t != ""])

    @property
    def xyxy(self) -> tuple[int, int, int, int]:
        return (self.x0, self.y0, self.x1, self.y1)

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0

    @property
    def area(self) -> int:
        return max(self.width, 0) * max(self.height, 0)

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)

    def clip(self, width: int, height: int) -> Box:
        """The part of the box inside a ``width`` x ``height`` image."""
        return Box(
            min(max(self.x0, 0), width), min(max(self.y0, 0), height),
            min(max(self.x1, 0), width), min(max(self.y1, 0), height),
        )

    def expand(self, margin: float) -> Box:
        """Grow by ``margin`` (fraction of the size) on every side."""
        dx, dy = self.width * margin, self.height * margin
        return Box.from_xyxy((self.x0 - dx, self.y0 - dy, self.x1 + dx, self.y1 + dy))

    def iou(self, other: Box) -> float:
        """Intersection over union with another box (0..1)."""
        ix = max(min(self.x1, other.x1) - max(self.x0, other.x0), 0)
        iy = max(min(self.y1, other.y1) - max(self.y0, other.y0), 0)
        inter = ix * iy
        union = self.area + other.area - inter
        return inter / union if union > 0 else 0.0

    def contains(self, u: float, v: float) -> bool:
        return self.x0 <= u < self.x1 and self.y0 <= v < self.y1


def check_box(box: Any, width: int, height: int, name: str = "box") -> Box:
    """Check that a box is non-empty and overlaps a ``width`` x ``height`` image; clip it.

    Raises:
        InputError: an empty box (x1 <= x0 or y1 <= y0) or one entirely outside the image.
    """
    b = box if isinstance(box, Box) else Box.from_xyxy(box)
    if b.x1 <= b.x0 or b.y1 <= b.y0:
        raise InputError(f"{name} must have x1 > x0 and y1 > y0, got {list(b.xyxy)}")
    c = b.clip(width, height)
    if c.area == 0:
        raise InputError(
            f"{name} {list(b.xyxy)} lies outside the image (0, 0, {width}, {height})"
        )
    return c


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One registered RGB-D frame.

    Attributes:
        color: (H, W, 3) uint8 RGB.
        depth: (H, W) float32 metres in ``camera.depth_encoding`` (z or range), 0 = no reading.
        camera: the camera (its intrinsics are those of ``color`` and ``depth``).
        timestamp: seconds (any epoch; monotonic within a sequence).
        frame_id: optional name (file stem, sequence index).
    """

    color: np.ndarray
    depth: np.ndarray
    camera: Camera
    timestamp: float = 0.0
    frame_id: str = ""

    def __post_init__(self) -> None:
        check_color(self.color)
        check_depth(self.depth)
        if not isinstance(self.camera, Camera):
            raise InputTypeError(f"camera must be a deixis Camera, got {type(self.camera).__name__}")
        if self.depth.shape != self.color.shape[:2]:
            raise InputError(
                f"depth must be (H, W) like color {self.color.shape[:2]}, got {self.depth.shape}"
            )
        if self.camera.intrinsics.shape != self.depth.shape:
            raise InputError(
                f"camera intrinsics are for (H, W) = {self.camera.intrinsics.shape}, "
                f"but the images are {self.depth.shape}"
            )
        try:
            ts = float(self.timestamp)
        except (TypeError, ValueError) as exc:
            raise InputError(f"timestamp must be a number of seconds, got {self.timestamp!r}") from exc
        if not math.isfinite(ts):
            raise InputError(f"timestamp must be finite, got {self.timestamp!r}")
        object.__setattr__(self, "timestamp", ts)

    @property
    def shape(self) -> tuple[int, int]:
        h, w = self.depth.shape
        return int(h), int(w)

    @cached_property
    def depth_z(self) -> np.ndarray:
        """The depth as z (converted from range when the camera says so), float32 metres."""
        if self.camera.depth_encoding == "z":
            return self.depth
        from deixis.camera import z_from_range

        return z_from_range(self.depth, self.camera.intrinsics)
