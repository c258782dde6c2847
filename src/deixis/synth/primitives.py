"""Vectorised ray casting of analytic shapes for the synthetic depth camera.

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

__all__ = ["Box3", "Capsule", "Ellipsoid", "Hit", "Plane3", "Shape", "Sphere", "raycast"]


class Shape:
    """A shape: ``intersect(rays (M, 3) unit) -> t (M,)`` (inf for misses) and
    ``normals(points (K, 3)) -> (K, 3)`` unit outward normals at surface points."""

    def bounding_sphere(self) -> tuple[np.ndarray, float] | None:
        """(centre, radius) or None for unbounded shapes (planes)."""
        raise NotImplementedError

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def normals(self, points: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def pixel_window(self, intr: Intrinsics) -> tuple[int, int, int, int] | None:
        """Pixels the shape can cover (x0, y0, x1, y1), None when it cannot be seen."""
        bs = self.bounding_sphere()
        if bs is None:
            return (0, 0, intr.width, intr.height)
        return _pixel_window(bs[0], bs[1], intr)


def _sphere_t(rays: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """Nearest positive hit of unit rays from the origin with a sphere (inf when none)."""
    b = rays @ c
    disc = b * b - (float(c @ c) - r * r)
    t = np.full(len(rays), np.inf)
    ok = np.flatnonzero(disc >= 0)
    if ok.size:
        sq = np.sqrt(disc[ok])
        t1 = b[ok] - sq
        t2 = b[ok] + sq
        t[ok] = np.where(t1 > 1e-6, t1, np.where(t2 > 1e-6, t2, np.inf))
    return t


@dataclass(frozen=True, eq=False)
class Sphere(Shape):
    center: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(self.radius)

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        return _sphere_t(rays, np.asarray(self.center, float), float(self.radius))

    def normals(self, points: np.ndarray) -> np.ndarray:
        return (points - np.asarray(self.center, float)) / float(self.radius)


@dataclass(frozen=True, eq=False)
class Capsule(Shape):
    """A cylinder of radius ``radius`` from ``a`` to ``b`` with hemispherical caps."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        return (a + b) / 2, float(np.linalg.norm(b - a) / 2 + self.radius)

    def pixel_window(self, intr: Intrinsics) -> tuple[int, int, int, int] | None:
        # the capsule lies in the convex hull of its two end spheres: union of their windows
        wa = _sphere_window(np.asarray(self.a, float), float(self.radius), intr)
        wb = _sphere_window(np.asarray(self.b, float), float(self.radius), intr)
        if wa == "behind" and wb == "behind":
            return None
        if isinstance(wa, str) or isinstance(wb, str):  # near or crossing the camera plane
            return (0, 0, intr.width, intr.height)
        return _clip_window((min(wa[0], wb[0]), min(wa[1], wb[1]), max(wa[2], wb[2]),
                             max(wa[3], wb[3])), intr)

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        # the closed-form ray-capsule test: the cylinder body first, then the nearer cap
        a, b, r = np.asarray(self.a, float), np.asarray(self.b, float), float(self.radius)
        ba = b - a
        baba = float(ba @ ba)
        if baba < 1e-18:
            return _sphere_t(rays, a, r)
        t_out = np.full(len(rays), np.inf)
        oa = -a
        baoa = float(ba @ oa)
        oaoa = float(oa @ oa)
        bard = rays @ ba
        rdoa = rays @ oa
        qa = baba - bard * bard
        qb = baba * rdoa - baoa * bard
        h = qb * qb - qa * (baba * oaoa - baoa * baoa - r * r * baba)
        cand = np.flatnonzero(h >= 0)
        if cand.size == 0:
            return t_out
        bard_c = bard[cand]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-qb[cand] - np.sqrt(h[cand])) / qa[cand]
        y = baoa + t * bard_c
        body = (y > 0) & (y < baba) & np.isfinite(t) & (t > 1e-6)
        t_res = np.where(body, t, np.inf)
        ci = np.flatnonzero(~body)
        if ci.size:
            rd = rays[cand[ci]]
            use_a = ~(y[ci] > 0)
            oc = np.where(use_a[:, None], oa, -b)
            bc = np.einsum("ij,ij->i", rd, oc)
            hc = bc * bc - (np.einsum("ij,ij->i", oc, oc) - r * r)
            tc = np.where(hc > 0, -bc - np.sqrt(np.maximum(hc, 0.0)), np.inf)
            t_res[ci] = np.where(tc > 1e-6, tc, np.inf)
        t_out[cand] = t_res
        return t_out

    def normals(self, points: np.ndarray) -> np.ndarray:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        ba = b - a
        baba = max(float(ba @ ba), 1e-18)
        s = np.clip((points - a) @ ba / baba, 0.0, 1.0)
        return (points - (a + np.outer(s, ba))) / float(self.radius)


@dataclass(frozen=True, eq=False)
class Ellipsoid(Shape):
    """Centre, rotation (columns are the local axes in the camera frame) and semi-axes."""

    center: np.ndarray
    rotation: np.ndarray
    semi_axes: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.max(self.semi_axes))

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        c = np.asarray(self.center, float)
        r = np.asarray(self.rotation, float)
        s = np.asarray(self.semi_axes, float)
        o = (r.T @ (-c)) / s
        d = (rays @ r) / s
        qa = np.einsum("ij,ij->i", d, d)
        qb = d @ o
        disc = qb * qb - qa * (float(o @ o) - 1.0)
        t = np.full(len(rays), np.inf)
        ok = np.flatnonzero(disc >= 0)
        if ok.size:
            sq = np.sqrt(disc[ok])
            t1 = (-qb[ok] - sq) / qa[ok]
            t2 = (-qb[ok] + sq) / qa[ok]
            t[ok] = np.where(t1 > 1e-6, t1, np.where(t2 > 1e-6, t2, np.inf))
        return t

    def normals(self, points: np.ndarray) -> np.ndarray:
        r = np.asarray(self.rotation, float)
        s = np.asarray(self.semi_axes, float)
        local = (points - np.asarray(self.center, float)) @ r
        n = (local / (s * s)) @ r.T
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


@dataclass(frozen=True, eq=False)
class Box3(Shape):
    """An oriented box: centre, rotation (columns = local axes), half extents."""

    center: np.ndarray
    rotation: np.ndarray
    half_extents: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.linalg.norm(self.half_extents))

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        c = np.asarray(self.center, float)
        r = np.asarray(self.rotation, float)
        e = np.asarray(self.half_extents, float)
        o = r.T @ (-c)
        d = rays @ r
        m = len(rays)
        tmin = np.full(m, -np.inf)
        tmax = np.full(m, np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(3):  # slab by slab on 1-D arrays
                dk = d[:, k]
                inv = 1.0 / np.where(np.abs(dk) < 1e-12, 1e-12, dk)
                a = (-e[k] - o[k]) * inv
                b = (e[k] - o[k]) * inv
                np.maximum(tmin, np.minimum(a, b), out=tmin)
                np.minimum(tmax, np.maximum(a, b), out=tmax)
        hit = (tmax >= tmin) & (tmax > 1e-6)
        return np.where(hit, np.where(tmin > 1e-6, tmin, tmax), np.inf)

    def normals(self, points: np.ndarray) -> np.ndarray:
        r = np.asarray(self.rotation, float)
        e = np.asarray(self.half_extents, float)
        local = (points - np.asarray(self.center, float)) @ r
        score = np.abs(local) / e
        # at an edge two faces tie; keep the one that faces the camera (rays leave the origin)
        facing = (np.sign(local) * (points @ r)) < 0
        k = np.argmax(score - 10.0 * ~facing, axis=1)
        n_local = np.zeros_like(local)
        rows = np.arange(len(local))
        n_local[rows, k] = np.sign(local[rows, k])
        return n_local @ r.T


@dataclass(frozen=True, eq=False)
class Plane3(Shape):
    """An infinite plane through ``point`` with ``normal`` (either side may face the camera)."""

    point: np.ndarray
    normal: np.ndarray

    def bounding_sphere(self) -> None:
        return None

    def _facing_normal(self) -> np.ndarray:
        n = np.asarray(self.normal, float)
        n = n / np.linalg.norm(n)
        return -n if float(np.asarray(self.point, float) @ n) > 0 else n

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        n = self._facing_normal()
        denom = rays @ n.astype(rays.dtype)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.float64(np.asarray(self.point, float) @ n) / denom
        return np.where((np.abs(denom) > 1e-9) & (t > 1e-6), t, np.inf)

    def normals(self, points: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self._facing_normal(), points.shape)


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


def _sphere_window(center: np.ndarray, radius: float, intr: Intrinsics) -> tuple[int, int, int, int] | str:
    """Unclipped conservative pixel window of a sphere, ``"behind"`` or ``"full"``."""
    cz = float(center[2])
    if cz + radius <= 1e-3:
        return "behind"
    if cz - radius <= 0.05:
        return "full"
    zs = np.array([cz - radius, cz + radius])
    # x/z and y/z are monotonic in each variable, so the box corners bound the projection
    xs = np.array([center[0] - radius, center[0] + radius])
    ys = np.array([center[1] - radius, center[1] + radius])
    us = intr.fx * (xs[:, None] / zs[None, :]) + intr.cx
    vs = intr.fy * (ys[:, None] / zs[None, :]) + intr.cy
    return (int(np.floor(us.min())) - 1, int(np.floor(vs.min())) - 1,
            int(np.ceil(us.max())) + 2, int(np.ceil(vs.max())) + 2)


def _clip_window(win: tuple[int, int, int, int] | str, intr: Intrinsics) -> tuple[int, int, int, int] | None:
    if win == "behind":
        return None
    if win == "full":
        return (0, 0, intr.width, intr.height)
    u0, v0, u1, v1 = win  # type: ignore[misc]
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, intr.width), min(v1, intr.height)
    if u1 <= u0 or v1 <= v0:
        return None
    return (u0, v0, u1, v1)


def _pixel_window(center: np.ndarray, radius: float, intr: Intrinsics) -> tuple[int, int, int, int] | None:
    """Conservative clipped pixel window of a bounding sphere; None when it cannot be seen."""
    return _clip_window(_sphere_window(center, radius, intr), intr)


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
