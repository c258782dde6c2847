"""Lifting 2D body keypoints to 3D with depth and the camera (the second system, eq. 1-3).

For each keypoint a robust depth is read from a small patch around it: invalid pixels are
ignored, and so is the background behind the body (pixels outside the person mask when one is
given, else pixels more than ``max_spread_m`` behind the nearest surface in the patch, which
also handles a wrist held in front of the torso: the nearest cluster wins). The point is then
back-projected and moved into the world frame with ``cam2world`` (REP 103, z up).

**Limbs on real depth.** A wrist or elbow keypoint often lands on the wall seen past a thin
forearm, or in a hole. Arm joints are therefore lifted down the chain shoulder -> elbow -> wrist
-> hand points: the patch's depth clusters are candidates, and the nearest candidate within
reach of the joint's parent (the limb's greatest length, :data:`LIMB_MAX_M`) wins. When no
candidate is within reach, the joint is placed on its pixel ray at the limb's typical length
from its parent (``depth_source`` ``"limb"``: the nearer of the two solutions, arms that point
mostly reach toward the camera, or the closest point of the ray when it passes beyond reach). A
keypoint that is missing, of low visibility or outside the image is marked missing, and so is a
joint without depth that has no lifted parent; nothing else is invented.

Example:
    >>> sk = lift_keypoints({"right_wrist": np.array([320.0, 240.0])}, depth_z, camera)  # doctest: +SKIP
    >>> sk.joints_world["right_wrist"], sk.missing  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from deixis.camera import Camera, backproject, pixel_rays, transform_points
from deixis.frame import Box

__all__ = ["LIMB_MAX_M", "Skeleton3D", "depth_candidates", "keypoint_depth", "lift_keypoints", "person_anchor"]

#: child joint -> (parent joint, typical length m, greatest length m) down each arm
_CHAIN: dict[str, tuple[str, float, float]] = {}
for _s in ("left", "right"):
    _CHAIN[f"{_s}_elbow"] = (f"{_s}_shoulder", 0.29, 0.40)
    _CHAIN[f"{_s}_wrist"] = (f"{_s}_elbow", 0.26, 0.36)
    for _h in ("index", "pinky", "thumb"):
        _CHAIN[f"{_s}_{_h}"] = (f"{_s}_wrist", 0.09, 0.22)
#: greatest distance (m) of each arm joint from its parent
LIMB_MAX_M = {k: v[2] for k, v in _CHAIN.items()}
_ORDER = {"shoulder": 0, "elbow": 1, "wrist": 2}


@dataclass(frozen=True, eq=False)
class Skeleton3D:
    """3D joints of one person: world and camera frame, and which keypoints are missing."""

    joints_world: dict[str, np.ndarray]
    joints_cam: dict[str, np.ndarray]
    missing: dict[str, str] = field(default_factory=dict)
    #: joint -> ``"depth"`` (read from the depth image) or ``"limb"`` (placed at limb length)
    depth_source: dict[str, str] = field(default_factory=dict)


def _patch(depth_z: np.ndarray, u: float, v: float, radius: int, mask: np.ndarray | None) -> np.ndarray | None:
    h, w = depth_z.shape
    iu, iv = int(round(u)), int(round(v))
    if not (0 <= iu < w and 0 <= iv < h):
        return None
    y0, y1, x0, x1 = max(iv - radius, 0), iv + radius + 1, max(iu - radius, 0), iu + radius + 1
    patch = depth_z[y0:y1, x0:x1]
    ok = patch > 0
    if mask is not None:
        ok &= np.asarray(mask, bool)[y0:y1, x0:x1]
    return patch[ok]


def depth_candidates(depth_z: np.ndarray, u: float, v: float, *, radius: int = 4, mask: np.ndarray | None = None,
                     band_m: float = 0.15, min_share: float = 0.05) -> list[float]:
    """Depth layers (median z, m, nearest first) in the patch around (u, v).

    The nearest layer is the median of the valid depths within ``band_m`` of the patch's 10th
    percentile (the 10th percentile, not the minimum, so a few flying pixels do not make a
    layer); the next layer is found the same way among the depths beyond it, and so on. Depth
    cameras smooth the step from a limb to the wall behind it, so layers are cut by this band
    rather than by gaps. Layers with fewer than ``min_share`` of the valid pixels (and fewer
    than 3) are dropped.
    """
    vals = _patch(depth_z, u, v, radius, mask)
    if vals is None or vals.size == 0:
        return []
    srt = np.sort(vals.astype(np.float64))
    n = srt.size
    least = max(3, int(np.ceil(min_share * n))) if n >= 3 else 1
    out: list[float] = []
    start = 0
    while n - start >= least:
        # the layers are runs of the sorted values: percentile and median read by index
        # (numpy's linear interpolation), with no re-sorting or copying per layer
        pos = 0.1 * (n - start - 1)
        k = start + int(pos)
        frac = pos - int(pos)
        lo = float(srt[k]) if frac == 0.0 else float(srt[k] + (srt[k + 1] - srt[k]) * frac)
        end = int(np.searchsorted(srt, lo + band_m, side="right"))
        m = end - start
        mid = start + m // 2
        out.append(float(srt[mid]) if m % 2 else float((srt[mid - 1] + srt[mid]) / 2.0))
        start = end
    return out


def keypoint_depth(depth_z: np.ndarray, u: float, v: float, *, radius: int = 4,
                   mask: np.ndarray | None = None, max_spread_m: float = 0.15) -> float | None:
    """Robust z (m) at pixel (u, v): the nearest depth layer of the patch (:func:`depth_candidates`)."""
    layers = depth_candidates(depth_z, u, v, radius=radius, mask=mask, band_m=max_spread_m, min_share=0.0)
    return layers[0] if layers else None


def _on_ray_at(ray: np.ndarray, parent: np.ndarray, length: float) -> float:
    """z of the point on the pixel ray ``ray * z`` (``ray[2] == 1``) at ``length`` from ``parent``:
    the nearer solution, or the ray's closest point to ``parent`` when none exists."""
    a = float(ray @ ray)
    b = -2.0 * float(ray @ parent)
    c = float(parent @ parent) - length * length
    disc = b * b - 4 * a * c
    if disc < 0:
        return max(-b / (2 * a), 0.05)
    return max(float((-b - np.sqrt(disc)) / (2 * a)), 0.05)


def lift_keypoints(keypoints_px: Mapping[str, np.ndarray], depth_z: np.ndarray, camera: Camera, *,
                   visibility: Mapping[str, float] | None = None, min_visibility: float = 0.5,
                   mask: np.ndarray | None = None, radius: int = 4, limbs: bool = True) -> Skeleton3D:
    """Lift named 2D keypoints (pixels) to 3D joints (see the module docstring).

    ``limbs=False`` reads every joint's depth on its own (the nearest cluster), as the thesis.
    """
    intr = camera.intrinsics
    world: dict[str, np.ndarray] = {}
    cam: dict[str, np.ndarray] = {}
    missing: dict[str, str] = {}
    source: dict[str, str] = {}

    def order(name: str) -> int:
        part = name.split("_", 1)[-1]
        return _ORDER.get(part, 3 if name in _CHAIN else -1)

    for name in sorted(keypoints_px, key=order):
        uv = keypoints_px[name]
        if visibility is not None and visibility.get(name, 1.0) < min_visibility:
            missing[name] = f"visibility {visibility.get(name, 0.0):.2f} < {min_visibility}"
            continue
        u, v = float(uv[0]), float(uv[1])
        if not (np.isfinite(u) and np.isfinite(v)):
            missing[name] = "no 2D position"
            continue
        h, w = depth_z.shape
        if not (0 <= round(u) < w and 0 <= round(v) < h):
            missing[name] = "outside the image"
            continue
        ray = pixel_rays(np.array([u, v]), intr)
        link = _CHAIN.get(name) if limbs else None
        parent = cam.get(link[0]) if link is not None else None
        z: float | None
        if parent is None:
            z = keypoint_depth(depth_z, u, v, radius=radius, mask=mask)
            how = "depth"
        else:
            assert link is not None
            cands = depth_candidates(depth_z, u, v, radius=radius, mask=mask)
            reach = [c for c in cands if np.linalg.norm(ray * c - parent) <= link[2]]
            z, how = (reach[0], "depth") if reach else (_on_ray_at(ray, parent, link[1]), "limb")
        if z is None:
            missing[name] = "no valid depth at the keypoint"
            continue
        p = ray * z
        cam[name] = p
        world[name] = transform_points(p, camera.cam2world)
        source[name] = how
    return Skeleton3D(world, cam, missing, source)


def person_anchor(keypoints_px: Mapping[str, np.ndarray], box: Box, depth_z: np.ndarray, camera: Camera,
                  k: int = 0, skeleton: Skeleton3D | None = None) -> np.ndarray:
    """A stable 3D point of a person (world frame) for tracking: the shoulders' midpoint, else
    the nearest surface around the box centre; with no depth at all, a far-away placeholder
    (``1000 + k`` m) that becomes a track of its own. With the person's lifted ``skeleton``,
    its shoulders are used as they are (their depth is not read again)."""
    if skeleton is not None:
        lifted = [skeleton.joints_world[n] for n in ("left_shoulder", "right_shoulder")
                  if n in skeleton.joints_world]
        if lifted:
            return np.asarray(np.mean(np.array(lifted, float), axis=0))
    intr = camera.intrinsics
    pts = []
    for name in ("left_shoulder", "right_shoulder"):
        uv = keypoints_px.get(name)
        if uv is not None:
            z = keypoint_depth(depth_z, float(uv[0]), float(uv[1]))
            if z is not None:
                pts.append(backproject(np.asarray(uv, float), z, intr))
    if not pts:
        u, v = box.center
        z = keypoint_depth(depth_z, u, v, radius=max(int(min(box.width, box.height) / 6), 2))
        if z is None:
            return np.full(3, 1e3 + k)
        pts.append(backproject(np.array([u, v], float), z, intr))
    return transform_points(np.mean(np.array(pts, float), axis=0), camera.cam2world)
