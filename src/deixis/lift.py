"""Lifting 2D body keypoints to 3D with depth and the camera (the second system, eq. 1-3).

For each keypoint a robust depth is read from a small patch around it: invalid pixels are
ignored, and so is the background behind the body (pixels outside the person mask when one is
given, else pixels more than ``max_spread_m`` behind the nearest surface in the patch, which
also handles a wrist held in front of the torso: the nearest cluster wins). The point is then
back-projected and moved into the world frame with ``cam2world`` (REP 103, z up). A keypoint
that is missing, of low visibility, outside the image or without valid depth is marked missing,
never invented.

Example:
    >>> sk = lift_keypoints({"right_wrist": np.array([320.0, 240.0])}, depth_z, camera)  # doctest: +SKIP
    >>> sk.joints_world["right_wrist"], sk.missing  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from deixis.camera import Camera, transform_points

__all__ = ["Skeleton3D", "keypoint_depth", "lift_keypoints"]


@dataclass(frozen=True, eq=False)
class Skeleton3D:
    """3D joints of one person: world and camera frame, and which keypoints are missing."""

    joints_world: dict[str, np.ndarray]
    joints_cam: dict[str, np.ndarray]
    missing: dict[str, str] = field(default_factory=dict)


def keypoint_depth(depth_z: np.ndarray, u: float, v: float, *, radius: int = 4,
                   mask: np.ndarray | None = None, max_spread_m: float = 0.15) -> float | None:
    """Robust z (m) at pixel (u, v): median of the nearest depth cluster in the patch."""
    h, w = depth_z.shape
    iu, iv = int(round(u)), int(round(v))
    if not (0 <= iu < w and 0 <= iv < h):
        return None
    y0, y1, x0, x1 = max(iv - radius, 0), iv + radius + 1, max(iu - radius, 0), iu + radius + 1
    patch = depth_z[y0:y1, x0:x1]
    ok = patch > 0
    if mask is not None:
        ok &= np.asarray(mask, bool)[y0:y1, x0:x1]
    vals = patch[ok]
    if vals.size == 0:
        return None
    near = float(np.percentile(vals, 10))
    cluster = vals[vals <= near + max_spread_m]
    return float(np.median(cluster))


def lift_keypoints(keypoints_px: Mapping[str, np.ndarray], depth_z: np.ndarray, camera: Camera, *,
                   visibility: Mapping[str, float] | None = None, min_visibility: float = 0.5,
                   mask: np.ndarray | None = None, radius: int = 4) -> Skeleton3D:
    """Lift named 2D keypoints (pixels) to 3D joints (see the module docstring)."""
    intr = camera.intrinsics
    world: dict[str, np.ndarray] = {}
    cam: dict[str, np.ndarray] = {}
    missing: dict[str, str] = {}
    for name, uv in keypoints_px.items():
        if visibility is not None and visibility.get(name, 1.0) < min_visibility:
            missing[name] = f"visibility {visibility.get(name, 0.0):.2f} < {min_visibility}"
            continue
        u, v = float(uv[0]), float(uv[1])
        if not (np.isfinite(u) and np.isfinite(v)):
            missing[name] = "no 2D position"
            continue
        z = keypoint_depth(depth_z, u, v, radius=radius, mask=mask)
        if z is None:
            missing[name] = "no valid depth at the keypoint"
            continue
        p = np.array([(u - intr.cx) / intr.fx * z, (v - intr.cy) / intr.fy * z, z])
        cam[name] = p
        world[name] = transform_points(p, camera.cam2world)
    return Skeleton3D(world, cam, missing)
