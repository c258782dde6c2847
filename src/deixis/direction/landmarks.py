"""The index finger's direction from a hand detector's 2D landmarks, lifted with depth.

On real RGB-D frames of people a few metres away the finger is 3-5 pixels wide: the depth
camera barely sees it, and the hand segment's covariance axis lines up with the line of sight
(depth noise and mixed edge pixels), whatever the finger does. The 2D landmarks of a hand
detector (MediaPipe: ``INDEX_FINGER_MCP`` = 5, ``INDEX_FINGER_TIP`` = 8) give the finger's
direction in the image precisely. This module lifts that line to 3D:

- the origin is the MCP pixel at the nearest depth cluster around it (the knuckles are wide
  enough for the sensor) -- or, with no depth there, at the wrist's;
- the in-image part of the direction is the MCP -> TIP line, back-projected at that depth;
- the out-of-image part (toward or away from the camera) comes from the detector's own metric
  3D hand landmarks (MediaPipe's ``multi_hand_world_landmarks``, camera-aligned axes: z grows
  away from the camera), which a monocular model estimates from the hand's shape;
- ``sigma_deg`` grows as the finger shortens in the image (a finger seen end-on has no
  reliable image direction): 12 deg for a finger 20 pixels long or more, up to 35 deg at 4.

Example:
    >>> r = index_finger_ray(hand.landmarks_px, hand.landmarks_world, depth_z, intrinsics)  # doctest: +SKIP
    >>> r.direction_cam, r.sigma_deg  # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deixis.camera import Intrinsics, backproject
from deixis.lift import depth_candidates

__all__ = ["FingerRay", "index_finger_ray"]

MCP, TIP, WRIST = 5, 8, 0


@dataclass(frozen=True)
class FingerRay:
    """A finger ray in the camera frame: origin (m), unit direction, angular sigma (deg)."""

    origin_cam: np.ndarray
    direction_cam: np.ndarray
    sigma_deg: float
    length_px: float


def _back(intr: Intrinsics, uv: np.ndarray, z: float) -> np.ndarray:
    return backproject(np.asarray(uv, float), z, intr)


def index_finger_ray(landmarks_px: np.ndarray | None, landmarks_world: np.ndarray | None,
                     depth_z: np.ndarray, intr: Intrinsics, *, min_length_px: float = 4.0) -> FingerRay | None:
    """The index finger's 3D ray (see the module docstring), or None when the landmarks are
    missing, the finger is under ``min_length_px`` long in the image or no depth is near it."""
    if landmarks_px is None or len(landmarks_px) <= TIP:
        return None
    px = np.asarray(landmarks_px, float)
    mcp, tip = px[MCP], px[TIP]
    if not (np.all(np.isfinite(mcp)) and np.all(np.isfinite(tip))):
        return None
    length = float(np.linalg.norm(tip - mcp))
    if length < min_length_px:
        return None
    z = None
    for uv in (mcp, px[WRIST]):
        cands = depth_candidates(depth_z, float(uv[0]), float(uv[1]), radius=3)
        if cands:
            z = cands[0]
            break
    if z is None:
        return None
    origin = _back(intr, mcp, z)
    in_plane = _back(intr, mcp + (tip - mcp) / length, z) - origin
    in_plane /= max(float(np.linalg.norm(in_plane)), 1e-12)
    sin_out = 0.0
    if landmarks_world is not None and len(landmarks_world) > TIP:
        w = np.asarray(landmarks_world, float)
        v = w[TIP] - w[MCP]
        n = float(np.linalg.norm(v))
        if n > 1e-6 and np.all(np.isfinite(v)):
            sin_out = float(np.clip(v[2] / n, -1.0, 1.0))
    d = math.sqrt(max(1.0 - sin_out * sin_out, 0.0)) * in_plane + sin_out * np.array([0.0, 0.0, 1.0])
    d /= np.linalg.norm(d)
    sigma = 12.0 if length >= 20 else 12.0 + (20.0 - length) / 16.0 * 23.0
    return FingerRay(origin, d, sigma, length)
