"""Vectorised ray casting of analytic shapes (:mod:`deixis.synth.shapes`) for the synthetic
depth camera.

Every shape is given in the camera frame (OpenCV: x right, y down, z forward, metres). Rays leave
the camera centre through pixel centres. :func:`raycast` returns, per pixel, the z depth of the
first hit, the index of the shape hit (-1 for none) and the surface normal there. Each shape is
only tested against the pixels inside its projected bounding box, so small shapes (finger
phalanges) cost little.

Example:
    >>> from deixis.camera import Intrinsics
    >>> intr = Intrinsics(525, 525, 319.5, 239.5, 640, 480)
    >>> hit = raycast([Sphere(np.array([0, 0, 2.0]), 0.1)], intr)
    >>> round(float(hit.depth[240, 320]), 3)
    1.9
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from deixis.camera import Intrinsics
from deixis.synth.shapes import Box3, Capsule, Ellipsoid, Plane3, Shape, Sphere

__all__ = ["Box3", "Capsule", "Ellipsoid", "Hit", "Plane3", "Shape", "Sphere", "raycast"]


@dataclass(frozen=True, eq=False)
class Hit:
    """Per-pixel result of :func:`raycast`.

    Attributes:
        depth: (H, W) float32 z depth in metres, 0 where nothing was hit.
        shape_index: (H, W) int32 index of the shape hit, -1 for none.
        rays: (H, W, 3) float32 unit ray directions.

    ``normals`` ((H, W, 3) float32, unit, facing the camera, 0 where nothing) is computed on
    first use; :meth:`surface_terms` gives the two dot products rendering needs without it.
    """

    depth: np.ndarray
    shape_index: np.ndarray
    rays: np.ndarray
    _t: np.ndarray = field(repr=False)
    _rays64: np.ndarray = field(repr=False)
    _shapes: tuple[Shape, ...] = field(repr=False)
    _windows: tuple[tuple[int, tuple[int, int, int, int]], ...] = field(repr=False)

    def _visible(self) -> Iterator[tuple[Shape, tuple[int, int, int, int], np.ndarray]]:
        """(shape, window, flat pixel indices where it is the visible surface)."""
        h, w = self.shape_index.shape
        for i, (u0, v0, u1, v1) in self._windows:
            rr, cc = np.nonzero(self.shape_index[v0:v1, u0:u1] == i)
            if rr.size:
                yield self._shapes[i], (u0, v0, u1, v1), (rr + v0) * w + (cc + u0)

    @cached_property
    def normals(self) -> np.ndarray:
        h, w = self.shape_index.shape
        normals = np.zeros((h * w, 3), np.float32)
        flat_rays = self._rays64.reshape(-1, 3)
        flat_t = self._t.reshape(-1)
        for shape, _, flat in self._visible():
            normals[flat] = shape.normals(flat_rays[flat] * flat_t[flat, None])
        return normals.reshape(h, w, 3)

    def surface_terms(self, light: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per pixel ``|n . ray|`` (cosine of the incidence angle) and ``max(0, -n . light)``.

        Args:
            light: (3,) unit direction the light travels (camera frame).

        Returns:
            (cos_view, lambert), both (H, W) float32, 0 where nothing was hit.
        """
        h, w = self.shape_index.shape
        cos_view = np.zeros(h * w, np.float32)
        lambert = np.zeros(h * w, np.float32)
        flat_rays = self._rays64.reshape(-1, 3)
        flat_t = self._t.reshape(-1)
        light = np.asarray(light, np.float64)
        flat_rays32 = self.rays.reshape(-1, 3)
        for shape, _, flat in self._visible():
            if isinstance(shape, Plane3):  # one normal: a matrix-vector product, then gather
                n = shape.normals(np.zeros((1, 3)))[0]
                cos_view[flat] = np.abs(flat_rays32 @ n.astype(np.float32))[flat]
                lambert[flat] = max(0.0, float(-(n @ light)))
                continue
            n = shape.normals(flat_rays[flat] * flat_t[flat, None])
            cos_view[flat] = np.abs(np.einsum("ij,ij->i", n, flat_rays[flat]))
            lambert[flat] = np.clip(-(n @ light), 0.0, 1.0)
        return cos_view.reshape(h, w), lambert.reshape(h, w)


_RAY_CACHE: dict[tuple[float, float, float, float, int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _unit_rays(intr: Intrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H, W, 3) unit pixel rays as float64 (for intersections) and float32 (for results),
    and their z components (H, W)."""
    key = (intr.fx, intr.fy, intr.cx, intr.cy, intr.width, intr.height)
    rays = _RAY_CACHE.get(key)
    if rays is None:
        v, u = np.mgrid[0 : intr.height, 0 : intr.width]
        d = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], axis=-1)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        d32 = d.astype(np.float32)
        dz = np.ascontiguousarray(d[..., 2])
        for arr in (d, d32, dz):
            arr.setflags(write=False)
        if len(_RAY_CACHE) > 8:
            _RAY_CACHE.clear()
        rays = _RAY_CACHE[key] = (d, d32, dz)
    return rays



def raycast(shapes: list[Shape], intr: Intrinsics, max_depth_m: float = 50.0) -> Hit:
    """Cast one ray per pixel and keep the nearest hit.

    Args:
        shapes: shapes in the camera frame.
        intr: the camera intrinsics.
        max_depth_m: hits beyond this z are ignored.
    """
    h, w = intr.height, intr.width
    rays, rays32, rays_z = _unit_rays(intr)
    best_t = np.full((h, w), np.inf)
    index = np.full((h, w), -1, np.int32)
    windows: list[tuple[int, tuple[int, int, int, int]]] = []
    for i, shape in enumerate(shapes):
        win = shape.pixel_window(intr)
        if win is None:
            continue
        windows.append((i, win))
        u0, v0, u1, v1 = win
        # planes are exact in float32 and cover the whole image: half the memory traffic
        src = rays32 if isinstance(shape, Plane3) else rays
        t2 = shape.intersect(src[v0:v1, u0:u1].reshape(-1, 3)).reshape(v1 - v0, u1 - u0)
        bt = best_t[v0:v1, u0:u1]
        closer = t2 < bt
        if closer.all():
            bt[...] = t2
            index[v0:v1, u0:u1] = i
        elif closer.any():
            bt[closer] = t2[closer]
            index[v0:v1, u0:u1][closer] = i
    with np.errstate(invalid="ignore"):
        z = (best_t * rays_z).astype(np.float32)
    far = (index < 0) | (z > max_depth_m)
    z[far] = 0.0
    index[far] = -1
    return Hit(z, index, rays32, best_t, rays, tuple(shapes), tuple(windows))
