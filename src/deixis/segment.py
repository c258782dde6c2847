"""3D segmentation of the hand (or the person) inside a 2D box.

The seed's method (section III-A): lift the box to the depth data inside it, split it into
connected 3D segments, score each by how large and how close it is, and keep the best.
Neighbouring pixels (4-connected) join when their depths differ by less than ``threshold_m``
(5 cm in the reference implementation). The score is the reference's: the sum of ``1/z`` over
the segment's pixels in the box.

Labelling is exact and has no Python loop over pixels: pixels and the edges between them are laid
out on a grid of twice the resolution (pixel nodes at even positions, an edge cell between two
nodes set when they join) and OpenCV labels its 4-connected components.

Example:
    >>> import numpy as np
    >>> from deixis.camera import Intrinsics
    >>> intr = Intrinsics(525, 525, 319.5, 239.5, 640, 480)
    >>> depth = np.full((480, 640), 3.0, np.float32); depth[200:260, 300:340] = 1.0
    >>> seg = segment_box(depth, intr, (290, 190, 350, 270), min_points=100)
    >>> seg.ok, len(seg.points_cam)
    (True, 2400)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from deixis._numeric import median
from deixis.camera import DEPTH_ENCODINGS, Intrinsics, backproject, pixel_ray_norms
from deixis.errors import InputError
from deixis.frame import Box, check_box

__all__ = ["HAND_AREA_M2", "PERSON_AREA_M2", "SCORES", "Segment", "auto_min_points", "segment_box"]

#: How segments compete for the box (see :func:`segment_box`).
SCORES = ("inverse_depth", "nearest")

#: Frontal area of a hand with one finger out (m^2), used by ``min_points="auto"``.
HAND_AREA_M2 = 0.012
#: Frontal area of an adult's upper body (m^2), for person boxes.
PERSON_AREA_M2 = 0.35


@dataclass(frozen=True, eq=False)
class Segment:
    """The chosen 3D segment inside a box, or the reason there is none.

    Attributes:
        points_cam: (N, 3) float64 metres, camera frame (empty on failure).
        pixels_uv: (N, 2) int pixel (column, row) of each point.
        score: the segment's score (sum of 1/z over its pixels).
        n_candidates: segments in the box that met ``min_points``.
        min_points: the minimum that was applied.
        reason: empty when a segment was found, otherwise why not.
    """

    points_cam: np.ndarray
    pixels_uv: np.ndarray
    score: float = 0.0
    n_candidates: int = 0
    min_points: int = 0
    reason: str = ""
    box: Box | None = field(default=None)

    @property
    def ok(self) -> bool:
        return not self.reason

    @property
    def center(self) -> np.ndarray | None:
        """Centroid of the segment's points (3,), or None when it failed."""
        return self.points_cam.mean(axis=0) if self.ok else None


def _failed(reason: str, min_points: int = 0, box: Box | None = None, n: int = 0) -> Segment:
    return Segment(np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64), 0.0, n, min_points,
                   reason, box)


def auto_min_points(median_z_m: float, intr: Intrinsics, area_m2: float = HAND_AREA_M2) -> int:
    """The ``"auto"`` minimum segment size: 10% of the pixels an object of ``area_m2`` covers.

    At 1 m with a 525 px lens a hand covers ~3300 px, so this gives the reference's 300; at 4 m
    it gives 20, where a fixed 300 would reject every hand. Clipped to 15..300 for hands.
    """
    if not np.isfinite(median_z_m) or median_z_m <= 0:
        return 300
    expected = area_m2 * intr.fx * intr.fy / (median_z_m * median_z_m)
    cap = 300 if area_m2 <= HAND_AREA_M2 else 3000
    return int(min(max(round(0.1 * expected), 15), cap))


def _label_components(z: np.ndarray, valid: np.ndarray, threshold_m: float) -> tuple[np.ndarray, int]:
    """Label 4-connected components of valid pixels whose depth steps are below the threshold.

    Returns (labels (h, w) int32 with 0 for invalid pixels, number of labels incl. 0).
    """
    h, w = z.shape
    grid = np.zeros((2 * h - 1, 2 * w - 1), np.uint8)
    grid[::2, ::2] = valid
    if w > 1:
        join_h = valid[:, 1:] & valid[:, :-1] & (np.abs(z[:, 1:] - z[:, :-1]) < threshold_m)
        grid[::2, 1::2] = join_h
    if h > 1:
        join_v = valid[1:, :] & valid[:-1, :] & (np.abs(z[1:, :] - z[:-1, :]) < threshold_m)
        grid[1::2, ::2] = join_v
    n, labels = cv2.connectedComponents(grid, connectivity=4, ltype=cv2.CV_32S)
    return labels[::2, ::2], n


def segment_box(
    depth_m: np.ndarray,
    intr: Intrinsics,
    box: Box | tuple[int, int, int, int],
    *,
    encoding: str = "z",
    mask: np.ndarray | None = None,
    threshold_m: float = 0.05,
    min_points: int | Literal["auto"] = "auto",
    object_area_m2: float = HAND_AREA_M2,
    min_depth_m: float = 0.1,
    max_depth_m: float = 20.0,
    stride: int = 1,
    score: str = "nearest",
) -> Segment:
    """Find the best connected 3D segment inside a box.

    Args:
        depth_m: (H, W) float depth, metres, 0 = no reading.
        intr: intrinsics of the depth image.
        box: pixel box (x0, y0, x1, y1), exclusive ends; clipped to the image.
        encoding: ``"z"`` or ``"range"`` for ``depth_m``.
        mask: optional (H, W) bool mask (e.g. a person segmentation); only its pixels count.
        threshold_m: largest depth step between neighbouring pixels of one segment (5 cm).
        min_points: smallest segment accepted, or ``"auto"`` (see :func:`auto_min_points`).
        object_area_m2: the object's frontal area for ``"auto"`` (hand or person).
        min_depth_m, max_depth_m: readings outside this range are ignored.
        score: how segments compete: ``"inverse_depth"`` (the reference: the sum of 1/z over
            the segment's pixels, large and close wins) or ``"nearest"`` (the segment with the
            smallest mean depth among those with ``min_points``).
        stride: use every ``stride``-th pixel in both directions (a person's centre needs far
            fewer pixels than a hand's shape); ``"auto"`` minimums scale with it.

    Returns:
        A :class:`Segment`; when nothing qualifies its ``reason`` says why (never raises for
        empty or all-invalid depth).

    Raises:
        InputError: bad shapes, an empty box or one outside the image.
    """
    depth = np.asarray(depth_m)
    if depth.ndim != 2 or depth.shape != intr.shape:
        raise InputError(f"depth must be (H, W) = {intr.shape} like the camera, got {depth.shape}")
    if encoding not in DEPTH_ENCODINGS:
        raise InputError(f"encoding must be one of {DEPTH_ENCODINGS}, got {encoding!r}")
    if not (threshold_m > 0):
        raise InputError(f"threshold_m must be > 0, got {threshold_m!r}")
    if score not in SCORES:
        raise InputError(f"score must be one of {SCORES}, got {score!r}")
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise InputError(f"stride must be a whole number >= 1, got {stride!r}")
    b = check_box(box, intr.width, intr.height)
    x0, y0, x1, y1 = b.xyxy
    d = depth[y0:y1:stride, x0:x1:stride].astype(np.float32, copy=False)
    if encoding == "range":
        v, u = np.mgrid[y0:y1:stride, x0:x1:stride]
        z = (d / pixel_ray_norms(intr, u, v)).astype(np.float32)
    else:
        z = d
    valid = np.isfinite(z) & (z > min_depth_m) & (z < max_depth_m)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        if m.shape != depth.shape:
            raise InputError(f"mask must be (H, W) = {depth.shape}, got {m.shape}")
        valid &= m[y0:y1:stride, x0:x1:stride]
    zv = z[valid]  # the valid depths in row-major order (the order of every per-pixel result)
    n_valid = len(zv)
    if min_points == "auto":
        mp = auto_min_points(median(zv) if n_valid else float("nan"), intr, object_area_m2)
        mp = max(1, round(mp / (stride * stride)))
    else:
        if isinstance(min_points, bool) or not isinstance(min_points, int) or min_points < 1:
            raise InputError(f"min_points must be a whole number >= 1 or 'auto', got {min_points!r}")
        mp = min_points
    if n_valid == 0:
        return _failed("no valid depth inside the box", mp, b)
    labels, n = _label_components(z, valid, threshold_m)
    flat = labels[valid]
    counts = np.bincount(flat, minlength=n)
    counts[0] = 0
    eligible = counts >= mp
    n_cand = int(eligible.sum())
    if n_cand == 0:
        return _failed(
            f"no segment with at least {mp} points in the box (largest has {int(counts.max())})",
            mp, b,
        )
    if score == "nearest":
        # mean depth per label (O(N) with bincount); the nearest eligible segment wins
        zsum = np.bincount(flat, weights=zv, minlength=n)
        mean_z = np.where(eligible, zsum / np.maximum(counts, 1), np.inf)
        best = int(np.argmin(mean_z))
    else:
        scores = np.bincount(flat, weights=1.0 / zv, minlength=n)
        best = int(np.argmax(np.where(eligible, scores, -np.inf)))
    # the winner's pixels from the valid ones (no second pass over the box)
    sel = flat == best
    rows, cols = np.divmod(np.flatnonzero(valid)[sel], valid.shape[1])
    zb = zv[sel]
    # its score summed in the same order as the per-label sums (bincount adds one by one, in
    # float64: so does a float64 cumsum)
    best_score = float(np.cumsum(1.0 / zb, dtype=np.float64)[-1])
    uv = np.empty((len(zb), 2), np.int64)
    np.multiply(cols, stride, out=uv[:, 0])
    uv[:, 0] += x0
    np.multiply(rows, stride, out=uv[:, 1])
    uv[:, 1] += y0
    return Segment(
        points_cam=backproject(uv, zb, intr),
        pixels_uv=uv,
        score=best_score,
        n_candidates=n_cand,
        min_points=mp,
        box=b,
    )
