"""Assigning each hand to the person it belongs to (the person gives the sign reference).

A hand goes to the person whose wrist keypoint is nearest its wrist (or box centre), within
``max_wrist_distance`` of the hand's size; without keypoints, to the person box that holds the
largest part of the hand box. With a wrist match the person's side (left or right wrist) also
gives the hand's handedness, which overrides the hand detector's guess.

Example:
    >>> hands = associate(detections)  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from deixis.frame import Box
from deixis.perception.types import Detections, HandDetection

__all__ = ["associate", "box_overlap"]


def box_overlap(inner: Box, outer: Box) -> float:
    """Fraction of ``inner``'s area inside ``outer`` (0..1)."""
    x0, y0 = max(inner.x0, outer.x0), max(inner.y0, outer.y0)
    x1, y1 = min(inner.x1, outer.x1), min(inner.y1, outer.y1)
    inter = max(x1 - x0, 0) * max(y1 - y0, 0)
    return inter / max(inner.area, 1)


def _hand_wrist(h: HandDetection) -> np.ndarray:
    if h.landmarks_px is not None:
        return np.asarray(h.landmarks_px[0], float)
    return np.asarray(h.box.center, float)


def associate(det: Detections, max_wrist_distance: float = 1.5, min_overlap: float = 0.3) -> Detections:
    """The same detections with ``hand.person`` set (and handedness from the pose wrist)."""
    if not det.people or not det.hands:
        return det
    out = []
    taken: dict[tuple[int, str], float] = {}
    for h in det.hands:
        size = max(h.box.width, h.box.height, 1)
        best: tuple[float, int, str] | None = None
        for pi, p in enumerate(det.people):
            for side in ("left", "right"):
                k = f"{side}_wrist"
                if k not in p.keypoints_px or p.visibility.get(k, 1.0) < 0.2:
                    continue
                d = float(np.linalg.norm(_hand_wrist(h) - p.keypoints_px[k])) / size
                if d <= max_wrist_distance and (best is None or d < best[0]):
                    best = (d, pi, side)
        if best is not None and taken.get((best[1], best[2]), np.inf) > best[0]:
            taken[(best[1], best[2])] = best[0]
            out.append(replace(h, person=best[1], handedness=best[2]))
            continue
        overlaps = [box_overlap(h.box, p.box) for p in det.people]
        pi = int(np.argmax(overlaps))
        out.append(replace(h, person=pi if overlaps[pi] >= min_overlap else None))
    return replace(det, hands=tuple(out))
